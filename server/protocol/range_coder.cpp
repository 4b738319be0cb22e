#include "protocol/range_coder.h"

#include <bit>

namespace flatland::protocol {

// Emits the byte above the 24 bits in flight once no carry can reach it; runs of 0xFF wait in
// cache_size_ for the carry to settle.
void RangeEncoder::shiftLow() {
  if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
    const auto carry = static_cast<uint8_t>(low_ >> 32);
    uint8_t byte = cache_;
    do {
      out_.push_back(static_cast<char>(static_cast<uint8_t>(byte + carry)));
      byte = 0xFF;
    } while (--cache_size_ != 0);
    cache_ = static_cast<uint8_t>(low_ >> 24);
  }
  ++cache_size_;
  low_ = (low_ & 0x00FFFFFFu) << 8;
}

std::string RangeEncoder::finish() {
  for (int i = 0; i < 5; ++i) shiftLow();
  return std::move(out_);
}

RangeDecoder::RangeDecoder(std::string_view code) : code_(code) {
  for (int i = 0; i < 5; ++i) code_value_ = (code_value_ << 8) | nextByte();
}

uint8_t RangeDecoder::nextByte() {
  if (next_ < code_.size()) return static_cast<uint8_t>(code_[next_++]);
  overrun_ = true;
  return 0;
}

void UnsignedModel::encode(RangeEncoder& encoder, uint32_t value) {
  const uint64_t shifted = uint64_t{value} + 1;
  const int length = std::bit_width(shifted) - 1;  // bits below the leading one
  for (int i = 0; i < length; ++i) encoder.encode(length_[i], 1);
  if (length < kMaxBits) encoder.encode(length_[length], 0);
  for (int i = length - 1; i >= 0; --i) encoder.encode(mantissa_[length][i], (shifted >> i) & 1);
}

bool UnsignedModel::decode(RangeDecoder& decoder, uint32_t& value) {
  int length = 0;
  while (length < kMaxBits && decoder.decode(length_[length]) == 1) ++length;
  uint64_t shifted = 1;
  for (int i = length - 1; i >= 0; --i)
    shifted = (shifted << 1) | static_cast<uint64_t>(decoder.decode(mantissa_[length][i]));
  if (shifted - 1 > 0xFFFFFFFFu) return false;
  value = static_cast<uint32_t>(shifted - 1);
  return true;
}

void SignedModel::encode(RangeEncoder& encoder, int64_t value) {
  encoder.encode(zero_, value != 0);
  if (value == 0) return;
  encoder.encode(negative_, value < 0);
  magnitude_.encode(encoder, static_cast<uint32_t>((value < 0 ? -value : value) - 1));
}

bool SignedModel::decode(RangeDecoder& decoder, int64_t& value) {
  if (decoder.decode(zero_) == 0) {
    value = 0;
    return true;
  }
  const bool negative = decoder.decode(negative_) == 1;
  uint32_t magnitude = 0;
  if (!magnitude_.decode(decoder, magnitude)) return false;
  value = (negative ? -1 : 1) * (int64_t{magnitude} + 1);
  return true;
}

}  // namespace flatland::protocol
