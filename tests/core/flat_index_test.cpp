#include "core/flat_index.h"

#include <gtest/gtest.h>

#include <random>
#include <unordered_map>

namespace flatland {
namespace {

// Against std::unordered_map on random keys, through growth and clearing; zero and the
// largest usable key included.
TEST(FlatIndexTest, AgreesWithAnUnorderedMapThroughGrowthAndClear) {
  std::mt19937_64 rng(3);
  FlatIndex index;
  EXPECT_EQ(index.find(42), -1);
  std::unordered_map<uint64_t, int32_t> reference;
  for (int round = 0; round < 2; ++round) {
    for (int i = 0; i < 100000; ++i) {
      const uint64_t key = i == 0 ? 0 : (i == 1 ? ~uint64_t{1} : rng() % 150000);
      const auto [value, inserted] = index.insert(key, i);
      const auto [it, fresh] = reference.try_emplace(key, i);
      ASSERT_EQ(inserted, fresh) << key;
      ASSERT_EQ(value, it->second) << key;
    }
    EXPECT_EQ(index.size(), reference.size());
    for (uint64_t key = 0; key < 160000; ++key) {
      const auto it = reference.find(key);
      ASSERT_EQ(index.find(key, -7), it == reference.end() ? -7 : it->second) << key;
    }
    index.clear(1000);
    reference.clear();
    EXPECT_EQ(index.size(), 0u);
    EXPECT_EQ(index.find(0), -1);
  }
}

}  // namespace
}  // namespace flatland
