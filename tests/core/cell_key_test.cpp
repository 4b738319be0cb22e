#include "core/cell_key.h"

#include <gtest/gtest.h>

#include <limits>
#include <set>
#include <unordered_set>

namespace flatland {
namespace {

TEST(CellKeyTest, SnapsToTheGlobalGrid) {
  EXPECT_EQ(CellKey::fromPoint({0.05, 0.15, -0.05}, 0.1), (CellKey{0, 1, -1}));
  EXPECT_EQ(CellKey::fromPoint({-0.0001, 0, 0.2999}, 0.1), (CellKey{-1, 0, 2}));
  const CellKey k{3, -4, 5};
  EXPECT_EQ(CellKey::fromPoint(k.center(0.25), 0.25), k);
  EXPECT_TRUE(k.minCorner(0.5).isApprox(Eigen::Vector3d(1.5, -2, 2.5)));
  // Cell boundaries belong to the cell above them, negative ones too.
  EXPECT_EQ(CellKey::fromPoint({-0.2, 0.2, -1.0}, 0.1), (CellKey{-2, 2, -10}));
  EXPECT_EQ(CellKey::fromPoint({-0.25, -0.75, 0.5}, 0.25), (CellKey{-1, -3, 2}));
  // Far beyond the packable range stays beyond it rather than wrapping into it.
  EXPECT_FALSE(CellKey::fromPoint({1e12, -1e15, 0}, 0.1).inPackableRange());
}

// The many-point keying agrees with fromPoint + packed() inside the range, including negative
// cell boundaries and the range's edges, and names every other point kNoCell.
TEST(CellKeyTest, PackedOfScaledMatchesFromPointAndRejectsTheRest) {
  const double max = CellKey::kMaxAbsCoordinate;
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.5, 1.5, -0.5), Eigen::Vector3d(-2, 2, -10),
        Eigen::Vector3d(-0.001, 0, 2.999), Eigen::Vector3d(-max, max + 0.999, -max + 0.5)}) {
    EXPECT_EQ(CellKey::packedOfScaled(p), CellKey::fromPoint(p, 1.0).packed()) << p.transpose();
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(max + 1, 0, 0), Eigen::Vector3d(0, -max - 0.001, 0),
        Eigen::Vector3d(0, 0, 1e15), Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d(0, 0, -inf)}) {
    EXPECT_EQ(CellKey::packedOfScaled(p), kNoCell) << p.transpose();
  }
}

// Adding a packed offset moves the key across its fields' boundaries: negative offsets borrow
// from no field, neighbours at the range's edges are reached, and a neighbour beyond the range
// is some other key (the searches check the cell they find).
TEST(CellKeyTest, PackedOffsetAddsToThePackedKey) {
  const int32_t max = CellKey::kMaxAbsCoordinate;
  for (const CellKey k : {CellKey{0, 0, 0}, CellKey{-1, 0, 1}, CellKey{5, -7, -3},
                          CellKey{max - 2, -max + 2, max - 1}}) {
    for (const auto& [dx, dy, dz] :
         {std::array<int32_t, 3>{1, 0, 0}, {-1, -1, -1}, {2, -2, 1}, {-5, 5, -1}, {0, 0, 0}}) {
      const CellKey neighbour = k.offset(dx, dy, dz);
      if (!neighbour.inPackableRange()) continue;
      EXPECT_EQ(k.packed() + CellKey::packedOffset(dx, dy, dz), neighbour.packed())
          << k.x << " " << k.y << " " << k.z << " + " << dx << " " << dy << " " << dz;
    }
  }
  const CellKey edge{max, 0, 0};
  EXPECT_NE(CellKey::unpack(edge.packed() + CellKey::packedOffset(1, 0, 0)), edge.offset(1, 0, 0));
}

TEST(CellKeyTest, PackRoundTripsAndOrders) {
  for (const CellKey k : {CellKey{0, 0, 0}, CellKey{-1, 2, -3},
                          CellKey{CellKey::kMaxAbsCoordinate, -CellKey::kMaxAbsCoordinate, 7}}) {
    EXPECT_TRUE(k.inPackableRange());
    EXPECT_EQ(CellKey::unpack(k.packed()), k);
  }
  EXPECT_LT((CellKey{5, 5, 0}).packed(), (CellKey{0, 0, 1}).packed());  // z-major
  EXPECT_FALSE((CellKey{1 << 21, 0, 0}).inPackableRange());
}

// Z-order visits every aligned block of 2^k cells a side in one run, and interleaves x, y, z
// (x lowest): the wire codes rely on the first to number a block's polygons consecutively.
TEST(CellKeyTest, MortonCodeRunsThroughAlignedBlocks) {
  EXPECT_EQ((CellKey{1, 0, 0}).mortonCode() - (CellKey{0, 0, 0}).mortonCode(), 1u);
  EXPECT_EQ((CellKey{0, 1, 0}).mortonCode() - (CellKey{0, 0, 0}).mortonCode(), 2u);
  EXPECT_EQ((CellKey{0, 0, 1}).mortonCode() - (CellKey{0, 0, 0}).mortonCode(), 4u);
  for (const CellKey origin : {CellKey{0, 0, 0}, CellKey{-8, 16, -24}, CellKey{-1048576, 0, 8}}) {
    std::set<uint64_t> codes;
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) codes.insert(origin.offset(x, y, z).mortonCode());
    ASSERT_EQ(codes.size(), 512u);
    EXPECT_EQ(*codes.rbegin() - *codes.begin(), 511u);  // one run of 512 codes
  }
}

TEST(CellKeyTest, Neighbours) {
  const CellKey k{1, 2, 3};
  const auto faces = faceNeighbours(k);
  const auto all = allNeighbours(k);
  std::set<CellKey> unique(all.begin(), all.end());
  EXPECT_EQ(unique.size(), 26u);
  EXPECT_EQ(unique.count(k), 0u);
  for (const auto& f : faces) {
    EXPECT_EQ(unique.count(f), 1u);
    EXPECT_EQ(std::abs(f.x - k.x) + std::abs(f.y - k.y) + std::abs(f.z - k.z), 1);
  }
}

TEST(CellKeyTest, HashSpreadsNeighbouringKeys) {
  std::unordered_set<size_t> buckets;
  for (int x = -10; x < 10; ++x) {
    for (int y = -10; y < 10; ++y) {
      for (int z = -5; z < 5; ++z) buckets.insert(CellKeyHash{}(CellKey{x, y, z}) % 4096);
    }
  }
  // 4000 keys into 4096 buckets: a good hash fills about 63% of them.
  EXPECT_GT(buckets.size(), 2300u);
}

}  // namespace
}  // namespace flatland
