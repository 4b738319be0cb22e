#include "core/random_hex.h"

#include <gtest/gtest.h>

#include <set>

namespace flatland {
namespace {

// As many hex digits as asked, lengths that are no multiple of a draw's eight included, and
// no two of a hundred 16-digit names alike.
TEST(RandomHexTest, GivesTheDigitsAskedAndDoesNotRepeat) {
  for (const int digits : {0, 1, 7, 8, 9, 16, 32}) {
    const std::string hex = randomHex(digits);
    EXPECT_EQ(static_cast<int>(hex.size()), digits);
    EXPECT_EQ(hex.find_first_not_of("0123456789abcdef"), std::string::npos) << hex;
  }
  std::set<std::string> names;
  for (int i = 0; i < 100; ++i) names.insert(randomHex(16));
  EXPECT_EQ(names.size(), 100u);
}

}  // namespace
}  // namespace flatland
