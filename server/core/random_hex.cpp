#include "core/random_hex.h"

#include <random>

namespace flatland {

std::string randomHex(int digits) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::random_device entropy;
  std::string out;
  out.reserve(static_cast<size_t>(digits));
  while (static_cast<int>(out.size()) < digits) {
    // Each draw of random_device gives 32 bits: eight digits.
    for (unsigned bits = entropy(), k = 0; k < 8 && static_cast<int>(out.size()) < digits;
         ++k, bits >>= 4)
      out.push_back(kHex[bits & 0xf]);
  }
  return out;
}

}  // namespace flatland
