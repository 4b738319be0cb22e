// An adaptive binary range coder (the scheme of LZMA: 32-bit range, 11-bit probabilities)
// and the integer binarisations the lattice polygon code uses. A model adapts by 1/2, 1/4,
// 1/4, 1/8 ... of the error for its first bits, down to 1/32 from its 16th: a chunk holds a
// few hundred symbols, too few for LZMA's fixed 1/32 to learn from. The browser implements the same
// decoder in web/src/lattice_decode.js; both must stay bit-exact, so every model is spelled out
// here rather than tuned per call site.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <string>
#include <string_view>

namespace flatland::protocol {

// Probability of a 0 bit, in 1/2048, and how many bits the model has seen (saturating).
struct BitModel {
  uint16_t probability = 1024;
  uint8_t seen = 0;
};

namespace range_coding {
inline constexpr int kProbabilityBits = 11;
inline constexpr uint32_t kProbabilityOne = 1u << kProbabilityBits;
inline constexpr int kSlowestShift = 5;
inline constexpr uint32_t kTopOfRange = 1u << 24;

inline void adapt(BitModel& model, int bit) {
  const int shift = std::min(kSlowestShift, static_cast<int>(std::bit_width(model.seen + 1u)));
  if (bit == 0)
    model.probability =
        static_cast<uint16_t>(model.probability + ((kProbabilityOne - model.probability) >> shift));
  else
    model.probability = static_cast<uint16_t>(model.probability - (model.probability >> shift));
  if (model.seen < 15) ++model.seen;
}
}  // namespace range_coding

// encode() and decode() are inline: the codes call them for every binary decision.
class RangeEncoder {
 public:
  void encode(BitModel& model, int bit) {
    using namespace range_coding;
    const uint32_t bound = (range_ >> kProbabilityBits) * model.probability;
    if (bit == 0) {
      range_ = bound;
    } else {
      low_ += bound;
      range_ -= bound;
    }
    adapt(model, bit);
    while (range_ < kTopOfRange) {
      range_ <<= 8;
      shiftLow();
    }
  }
  // Flushes and returns the code; the encoder is spent afterwards.
  std::string finish();

 private:
  void shiftLow();

  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  std::string out_;
};

class RangeDecoder {
 public:
  explicit RangeDecoder(std::string_view code);
  int decode(BitModel& model) {
    using namespace range_coding;
    const uint32_t bound = (range_ >> kProbabilityBits) * model.probability;
    int bit;
    if (code_value_ < bound) {
      range_ = bound;
      bit = 0;
    } else {
      code_value_ -= bound;
      range_ -= bound;
      bit = 1;
    }
    adapt(model, bit);
    while (range_ < kTopOfRange) {
      range_ <<= 8;
      code_value_ = (code_value_ << 8) | nextByte();
    }
    return bit;
  }
  // True once the decoder needed bytes past the end of the code (corrupt or truncated input).
  bool overrun() const { return overrun_; }

 private:
  uint8_t nextByte();

  std::string_view code_;
  size_t next_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t code_value_ = 0;
  bool overrun_ = false;
};

// Unsigned integers as adaptive Exp-Golomb: the bit length of (value + 1) in unary, one model
// per unary position, then its bits below the leading one, one model per (length, position).
class UnsignedModel {
 public:
  static constexpr int kMaxBits = 32;
  void encode(RangeEncoder& encoder, uint32_t value);
  // Values of more than kMaxBits bits never come from the encoder: returns false for them.
  bool decode(RangeDecoder& decoder, uint32_t& value);

 private:
  std::array<BitModel, kMaxBits + 1> length_{};
  std::array<std::array<BitModel, kMaxBits>, kMaxBits + 1> mantissa_{};
};

// Signed integers: a zero flag, a sign and the magnitude - 1 as above.
class SignedModel {
 public:
  void encode(RangeEncoder& encoder, int64_t value);  // |value| <= 2^32
  bool decode(RangeDecoder& decoder, int64_t& value);

 private:
  BitModel zero_, negative_;
  UnsignedModel magnitude_;
};

// Symbols of `Bits` bits as a binary tree of models (most significant bit first).
template <int Bits>
class SymbolModel {
 public:
  void encode(RangeEncoder& encoder, uint32_t symbol) {
    uint32_t node = 1;
    for (int i = Bits - 1; i >= 0; --i) {
      const int bit = (symbol >> i) & 1;
      encoder.encode(tree_[node], bit);
      node = 2 * node + bit;
    }
  }
  uint32_t decode(RangeDecoder& decoder) {
    uint32_t node = 1;
    for (int i = 0; i < Bits; ++i) node = 2 * node + decoder.decode(tree_[node]);
    return node - (1u << Bits);
  }

 private:
  std::array<BitModel, (1 << Bits)> tree_{};
};

// RangeWriter and RangeReader let one coding routine, templated on either, serve the encoder
// (its values go out) and the decoder (they come in), so both share every prediction and
// context. Each call returns false only when a decoded value is out of the model's range.
struct RangeWriter {
  RangeEncoder& encoder;
  bool bit(BitModel& model, int& bit) {
    encoder.encode(model, bit);
    return true;
  }
  bool value(UnsignedModel& model, uint32_t& value) {
    model.encode(encoder, value);
    return true;
  }
  bool value(SignedModel& model, int64_t& value) {
    model.encode(encoder, value);
    return true;
  }
  template <int Bits>
  bool symbol(SymbolModel<Bits>& model, uint32_t& symbol) {
    model.encode(encoder, symbol);
    return true;
  }
};

struct RangeReader {
  RangeDecoder& decoder;
  bool bit(BitModel& model, int& bit) {
    bit = decoder.decode(model);
    return true;
  }
  bool value(UnsignedModel& model, uint32_t& value) { return model.decode(decoder, value); }
  bool value(SignedModel& model, int64_t& value) { return model.decode(decoder, value); }
  template <int Bits>
  bool symbol(SymbolModel<Bits>& model, uint32_t& symbol) {
    symbol = model.decode(decoder);
    return true;
  }
};

}  // namespace flatland::protocol
