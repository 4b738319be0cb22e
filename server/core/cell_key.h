// CellKey: integer coordinates of a cube of edge `cell_size_m` on the one global grid of
// the world frame W. Cell (i, j, k) spans [i, i+1) x [j, j+1) x [k, k+1) times the size, so
// local and global cells correspond one to one.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>

namespace flatland {

constexpr uint64_t kNoCell = ~uint64_t{0};  // never a packed key (those have 63 bits)

struct CellKey {
  int32_t x = 0, y = 0, z = 0;

  // Keys stay within +-2^20 cells on each axis (about +-100 km at 0.1 m) so that they pack.
  static constexpr int32_t kMaxAbsCoordinate = (1 << 20) - 1;

  // The cell containing `point_W`. The point must be finite. One division, not three, and
  // hoisted out of loops once inlined (1 / 0.1 is exactly 10, and a float coordinate times 10
  // is exact in double).
  static CellKey fromPoint(const Eigen::Vector3d& point_W, double cell_size_m) {
    const double inverse_size = 1.0 / cell_size_m;
    return {floorToInt(point_W.x() * inverse_size), floorToInt(point_W.y() * inverse_size),
            floorToInt(point_W.z() * inverse_size)};
  }

  Eigen::Vector3d minCorner(double cell_size_m) const {
    return Eigen::Vector3d(x, y, z) * cell_size_m;
  }
  Eigen::Vector3d center(double cell_size_m) const {
    return (Eigen::Vector3d(x, y, z) + Eigen::Vector3d::Constant(0.5)) * cell_size_m;
  }

  // packed() of the cell holding a point given in cells (its coordinates in W times 1 / cell
  // size), or kNoCell when that cell is out of packable range or the point is not finite. For
  // keying many points: the range test comes before the floor, so no clamp, and fails a NaN.
  static uint64_t packedOfScaled(const Eigen::Vector3d& point_in_cells) {
    constexpr double kLow = -kMaxAbsCoordinate, kHigh = kMaxAbsCoordinate + 1.0;
    const double x = point_in_cells.x(), y = point_in_cells.y(), z = point_in_cells.z();
    // One branch for the six tests.
    const bool in_range = static_cast<int>(x >= kLow) & static_cast<int>(x < kHigh) &
                          static_cast<int>(y >= kLow) & static_cast<int>(y < kHigh) &
                          static_cast<int>(z >= kLow) & static_cast<int>(z < kHigh);
    if (!in_range) return kNoCell;
    return packedOfScaledInRange(point_in_cells);
  }
  // packedOfScaled() of a point known to be finite and in packable range: no tests.
  static uint64_t packedOfScaledInRange(const Eigen::Vector3d& point_in_cells) {
    return CellKey{floorInIntRange(point_in_cells.x()), floorInIntRange(point_in_cells.y()),
                   floorInIntRange(point_in_cells.z())}
        .packed();
  }

  // 21 bits per axis, offset to be non-negative; ordering is z-major, then y, then x.
  uint64_t packed() const {
    auto field = [](int32_t v) { return static_cast<uint64_t>(v + (1 << 20)) & 0x1FFFFF; };
    return (field(z) << 42) | (field(y) << 21) | field(x);
  }
  // The three fields of packed() interleaved, x lowest: every aligned block of 2^k cells a
  // side is one run of this order.
  uint64_t mortonCode() const {
    const auto spread = [](uint64_t v) {  // 21 bits to every third of 63
      v &= 0x1FFFFF;
      v = (v | v << 32) & 0x1F00000000FFFFull;
      v = (v | v << 16) & 0x1F0000FF0000FFull;
      v = (v | v << 8) & 0x100F00F00F00F00Full;
      v = (v | v << 4) & 0x10C30C30C30C30C3ull;
      return (v | v << 2) & 0x1249249249249249ull;
    };
    const uint64_t bits = packed();
    return spread(bits) | spread(bits >> 21) << 1 | spread(bits >> 42) << 2;
  }
  static CellKey unpack(uint64_t bits) {
    auto coord = [](uint64_t v) { return static_cast<int32_t>(v & 0x1FFFFF) - (1 << 20); };
    return {coord(bits), coord(bits >> 21), coord(bits >> 42)};
  }
  bool inPackableRange() const {
    return std::abs(x) <= kMaxAbsCoordinate && std::abs(y) <= kMaxAbsCoordinate &&
           std::abs(z) <= kMaxAbsCoordinate;
  }

  CellKey offset(int32_t dx, int32_t dy, int32_t dz) const { return {x + dx, y + dy, z + dz}; }
  // What offset(dx, dy, dz) adds to packed(), for searches over many neighbours: when a key
  // and its neighbour are both in packable range, the neighbour's packed() is the key's plus
  // this (modulo 2^64; the fields neither borrow nor carry). Otherwise the sum is some other
  // cell's key, or none.
  static uint64_t packedOffset(int32_t dx, int32_t dy, int32_t dz) {
    auto bits = [](int32_t d) { return static_cast<uint64_t>(static_cast<int64_t>(d)); };
    return bits(dx) + (bits(dy) << 21) + (bits(dz) << 42);
  }

  friend bool operator==(const CellKey&, const CellKey&) = default;
  friend auto operator<=>(const CellKey&, const CellKey&) = default;

 private:
  // floor() of a finite value as an integer: truncate, then step down below zero. Generic
  // x86-64 has no rounding instruction, and std::floor's emulation was most of keying a
  // point. The clamp keeps the cast defined; anything clamped is out of packable range.
  static int32_t floorToInt(double v) {
    constexpr double kLimit = 1 << 30;
    return floorInIntRange(std::clamp(v, -kLimit, kLimit));
  }
  static int32_t floorInIntRange(double v) {  // v within int32_t's range
    const auto truncated = static_cast<int32_t>(v);
    return truncated - (v < truncated ? 1 : 0);
  }
};

// The 6 face neighbours or all 26 face, edge and corner neighbours (the cell itself excluded).
std::array<CellKey, 6> faceNeighbours(const CellKey& key);
std::array<CellKey, 26> allNeighbours(const CellKey& key);

struct CellKeyHash {
  size_t operator()(const CellKey& key) const {
    // splitmix64 finaliser over the packed key: well mixed for open addressing.
    uint64_t h = key.packed() + 0x9E3779B97F4A7C15ull;
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
    return static_cast<size_t>(h ^ (h >> 31));
  }
};

}  // namespace flatland

template <>
struct std::hash<flatland::CellKey> : flatland::CellKeyHash {};
