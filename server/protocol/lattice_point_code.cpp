#include "protocol/lattice_point_code.h"

#include <algorithm>
#include <array>

#include "protocol/lattice_chunk_reader.h"
#include "protocol/range_coder.h"

namespace flatland::protocol {
namespace {

constexpr int64_t kVoxelSteps = 2;
constexpr uint8_t kNoNeighbour = 2;
// Bounds what a corrupt code can make the decoder allocate.
constexpr uint32_t kMaxPointsPerCell = 1u << 16;

static_assert(kLabelCount <= 8, "labels are coded as 3-bit symbols");

struct Models {
  NamedCellModels named_cell{};
  UnsignedModel point_count, off_grid_count, more_in_voxel;
  std::array<SymbolModel<6>, 3> box_low{}, box_size{};
  // By the voxels before along x, y, z: 0 empty, 1 holding points, 2 outside the box.
  std::array<BitModel, 27> occupied{};
  BitModel several;
  std::array<std::array<BitModel, 3>, 3> in_voxel{};  // by axis, the neighbour's bit (or none)
  std::array<SignedModel, 3> color;                   // green, red - green, blue - green
  std::array<SymbolModel<3>, 8> label{};              // by the previous point's label
  std::array<SignedModel, 3> off_grid;                // offsets from the cell corner by axis
};

// A point relative to its cell's corner, in lattice steps.
struct LocalPoint {
  Lattice3 offset{};
  Rgb8 color;
  uint32_t label = 0;
};

struct Voxel {
  uint32_t count = 0;
  std::array<uint8_t, 3> in_voxel{};  // its first point's position in it
  Rgb8 color;                         // its first point's colour
};

// What the coding carries from point to point across the chunk.
struct Previous {
  Rgb8 color{128, 128, 128};
  uint32_t label = 0;
};

template <typename IO>
bool codeColorAndLabel(IO& io, Models& m, const std::array<int64_t, 3>& predicted_rgb,
                       Previous& previous, LocalPoint& p) {
  int64_t dg = int64_t{p.color.g} - predicted_rgb[1];
  if (!io.value(m.color[0], dg)) return false;
  int64_t dr = int64_t{p.color.r} - predicted_rgb[0] - dg;
  if (!io.value(m.color[1], dr)) return false;
  int64_t db = int64_t{p.color.b} - predicted_rgb[2] - dg;
  if (!io.value(m.color[2], db)) return false;
  const int64_t r = predicted_rgb[0] + dr + dg, g = predicted_rgb[1] + dg,
                b = predicted_rgb[2] + db + dg;
  const auto in_range = [](int64_t c) { return c >= 0 && c <= 255; };
  if (!in_range(r) || !in_range(g) || !in_range(b)) return false;
  p.color = {static_cast<uint8_t>(r), static_cast<uint8_t>(g), static_cast<uint8_t>(b)};
  if (!io.symbol(m.label[previous.label], p.label) || p.label >= kLabelCount) return false;
  previous = {p.color, p.label};
  return true;
}

std::array<int64_t, 3> rgb(const Rgb8& c) { return {c.r, c.g, c.b}; }

// The points of one cell's voxel grid; the encoder's `points` are sorted by voxel and
// `voxels` counted over the box, the decoder's are filled in (points sized to their count).
struct GridBox {
  std::array<uint32_t, 3> low{}, size_minus_one{};
};

template <typename IO>
bool codeGrid(IO& io, Models& m, uint32_t voxels_per_edge, GridBox& box, std::vector<Voxel>& voxels,
              std::span<LocalPoint> points, Previous& previous) {
  for (int k = 0; k < 3; ++k) {
    if (!io.symbol(m.box_low[k], box.low[k]) || !io.symbol(m.box_size[k], box.size_minus_one[k]) ||
        box.low[k] + box.size_minus_one[k] >= voxels_per_edge)
      return false;
  }
  const int64_t nx = box.size_minus_one[0] + 1, ny = box.size_minus_one[1] + 1,
                nz = box.size_minus_one[2] + 1;
  voxels.resize(static_cast<size_t>(nx * ny * nz));
  size_t next = 0;
  for (int64_t z = 0, i = 0; z < nz; ++z) {
    for (int64_t y = 0; y < ny; ++y) {
      for (int64_t x = 0; x < nx; ++x, ++i) {
        const std::array<const Voxel*, 3> before = {x > 0 ? &voxels[i - 1] : nullptr,
                                                    y > 0 ? &voxels[i - nx] : nullptr,
                                                    z > 0 ? &voxels[i - nx * ny] : nullptr};
        size_t context = 0;
        for (int k = 2; k >= 0; --k)
          context = 3 * context + (before[k] ? (before[k]->count > 0 ? 1 : 0) : kNoNeighbour);
        Voxel& voxel = voxels[i];
        int occupied = voxel.count > 0;
        if (!io.bit(m.occupied[context], occupied)) return false;
        if (!occupied) continue;
        int several = voxel.count > 1;
        if (!io.bit(m.several, several)) return false;
        uint32_t more = several ? voxel.count - 2 : 0;
        if (several && !io.value(m.more_in_voxel, more)) return false;
        const uint64_t count = several ? uint64_t{more} + 2 : 1;
        if (next + count > points.size()) return false;
        voxel.count = static_cast<uint32_t>(count);

        const Voxel* reference = nullptr;
        std::array<int64_t, 3> predicted{}, sum{};
        int64_t neighbours = 0;
        for (const Voxel* n : before) {
          if (n == nullptr || n->count == 0) continue;
          if (reference == nullptr) reference = n;
          for (int k = 0; k < 3; ++k) sum[k] += rgb(n->color)[k];
          ++neighbours;
        }
        const std::array<int64_t, 3> corner_steps = {kVoxelSteps * (box.low[0] + x),
                                                     kVoxelSteps * (box.low[1] + y),
                                                     kVoxelSteps * (box.low[2] + z)};
        for (uint64_t j = 0; j < count; ++j) {
          LocalPoint& p = points[next + j];
          for (int k = 0; k < 3; ++k) {
            int bit = static_cast<int>(p.offset[k] - corner_steps[k]);
            const uint8_t context_bit = reference ? reference->in_voxel[k] : kNoNeighbour;
            if (!io.bit(m.in_voxel[k][context_bit], bit)) return false;
            p.offset[k] = corner_steps[k] + bit;
            if (j == 0) voxel.in_voxel[k] = static_cast<uint8_t>(bit);
          }
          for (int k = 0; k < 3; ++k)
            predicted[k] =
                neighbours > 0 ? (sum[k] + neighbours / 2) / neighbours : rgb(previous.color)[k];
          if (!codeColorAndLabel(io, m, predicted, previous, p)) return false;
          if (j == 0) voxel.color = p.color;
        }
        next += count;
      }
    }
  }
  return next == points.size();
}

template <typename IO>
bool codeOffGrid(IO& io, Models& m, std::span<LocalPoint> points, Previous& previous) {
  for (LocalPoint& p : points) {
    for (int k = 0; k < 3; ++k)
      if (!io.value(m.off_grid[k], p.offset[k])) return false;
    if (!codeColorAndLabel(io, m, rgb(previous.color), previous, p)) return false;
  }
  return true;
}

uint32_t voxelsPerEdge(uint32_t cell_steps) {
  return cell_steps / static_cast<uint32_t>(kVoxelSteps) + 1;
}

}  // namespace

StatusOr<std::string> encodeLatticePoints(const CellKey& block_origin, int block_cells,
                                          std::span<const CellContent> cells, double step_m,
                                          uint32_t cell_steps) {
  if (cell_steps < 1 || cell_steps > kMaxPointCellSteps)
    return invalidArgument("cell_steps must be in [1, " + std::to_string(kMaxPointCellSteps) +
                           "] for the lattice point code");
  auto by_index = cellsByMaskIndex(block_origin, block_cells, cells);
  if (!by_index.ok()) return by_index.status();
  std::vector<int> named(by_index->size(), 0);
  for (size_t i = 0; i < named.size(); ++i) named[i] = (*by_index)[i] != nullptr;
  RangeEncoder encoder;
  RangeWriter io{encoder};
  Models m;
  codeNamedCells(io, m.named_cell, block_cells, named);
  const auto edge = static_cast<int64_t>(voxelsPerEdge(cell_steps));
  Previous previous;
  std::vector<LocalPoint> grid, off_grid, sorted;
  std::vector<size_t> voxel_of, first_of;
  std::vector<Voxel> voxels;
  for (const CellContent* cell : *by_index) {
    if (cell == nullptr) continue;
    const Lattice3 corner = cellCorner(cell->key, cell_steps);
    grid.clear();
    off_grid.clear();
    for (const WirePoint& point : cell->points) {
      const std::optional<Lattice3> q = latticePoint(point.position_W, step_m);
      if (!q) return invalidArgument("a point is off the lattice");
      LocalPoint p{{(*q)[0] - corner[0], (*q)[1] - corner[1], (*q)[2] - corner[2]},
                   point.color,
                   static_cast<uint32_t>(point.label)};
      const bool on_grid = std::all_of(p.offset.begin(), p.offset.end(),
                                       [&](int64_t o) { return o >= 0 && o < kVoxelSteps * edge; });
      (on_grid ? grid : off_grid).push_back(p);
    }
    if (cell->points.size() > kMaxPointsPerCell)
      return invalidArgument("a cell holds more than " + std::to_string(kMaxPointsPerCell) +
                             " points");
    auto count = static_cast<uint32_t>(cell->points.size());
    io.value(m.point_count, count);
    auto off_grid_count = static_cast<uint32_t>(off_grid.size());
    io.value(m.off_grid_count, off_grid_count);
    if (!grid.empty()) {
      GridBox box;
      std::array<int64_t, 3> low{edge, edge, edge}, high{0, 0, 0};
      for (const LocalPoint& p : grid) {
        for (int k = 0; k < 3; ++k) {
          low[k] = std::min(low[k], p.offset[k] / kVoxelSteps);
          high[k] = std::max(high[k], p.offset[k] / kVoxelSteps);
        }
      }
      for (int k = 0; k < 3; ++k) {
        box.low[k] = static_cast<uint32_t>(low[k]);
        box.size_minus_one[k] = static_cast<uint32_t>(high[k] - low[k]);
      }
      const int64_t nx = high[0] - low[0] + 1, ny = high[1] - low[1] + 1;
      voxels.assign(static_cast<size_t>(nx * ny * (high[2] - low[2] + 1)), Voxel{});
      voxel_of.clear();
      for (const LocalPoint& p : grid) {
        const Lattice3& o = p.offset;
        const auto v = static_cast<size_t>(
            (o[0] / kVoxelSteps - low[0]) +
            nx * ((o[1] / kVoxelSteps - low[1]) + ny * (o[2] / kVoxelSteps - low[2])));
        ++voxels[v].count;
        voxel_of.push_back(v);
      }
      // Counting sort into voxel order, stable within a voxel.
      first_of.assign(voxels.size() + 1, 0);
      for (size_t v = 0; v < voxels.size(); ++v) first_of[v + 1] = first_of[v] + voxels[v].count;
      sorted.resize(grid.size());
      for (size_t i = 0; i < grid.size(); ++i) sorted[first_of[voxel_of[i]]++] = grid[i];
      codeGrid(io, m, static_cast<uint32_t>(edge), box, voxels, sorted, previous);
    }
    codeOffGrid(io, m, std::span<LocalPoint>(off_grid), previous);
  }
  return encoder.finish();
}

StatusOr<LatticeDecoded> decodeLatticePoints(std::string_view code, const CellKey& block_origin,
                                             int block_cells, double step_m, uint32_t cell_steps,
                                             uint32_t point_count) {
  LatticeChunkReader chunk("lattice point chunk", code);
  RETURN_IF_ERROR(chunk.check(step_m, cell_steps, kMaxPointCellSteps, block_cells));
  RangeReader& io = chunk.io();
  Models m;
  const int n = block_cells;
  const std::vector<int> named = chunk.namedCells(m.named_cell, n);
  const uint32_t edge = voxelsPerEdge(cell_steps);
  LatticeDecoded out;
  Previous previous;
  std::vector<LocalPoint> points;
  std::vector<Voxel> voxels;
  for (int i = 0; i < n * n * n; ++i) {
    if (!named[i]) continue;
    const CellKey key = cellAtMaskIndex(block_origin, n, i);
    out.cells.push_back(key);
    uint32_t count = 0, off_grid_count = 0;
    if (!io.value(m.point_count, count) || count > kMaxPointsPerCell ||
        out.points.size() + count > point_count)
      return chunk.corrupt("holds more than the " + std::to_string(point_count) +
                           " points it declares");
    if (!io.value(m.off_grid_count, off_grid_count) || off_grid_count > count)
      return chunk.corrupt("a cell's count of points off its grid is out of range");
    points.assign(count, LocalPoint{});
    if (count > off_grid_count) {
      GridBox box;
      voxels.clear();
      if (!codeGrid(io, m, edge, box, voxels,
                    std::span<LocalPoint>(points).first(count - off_grid_count), previous))
        return chunk.corrupt("a cell's voxel grid is out of range");
    }
    if (!codeOffGrid(io, m, std::span<LocalPoint>(points).last(off_grid_count), previous))
      return chunk.corrupt("a point off its cell's grid is out of range");
    const Lattice3 corner = cellCorner(key, cell_steps);
    for (const LocalPoint& p : points) {
      Lattice3 q;
      for (int k = 0; k < 3; ++k) {
        q[k] = corner[k] + p.offset[k];
        if (q[k] <= -kMaxLattice || q[k] >= kMaxLattice)
          return chunk.corrupt("a point is off the lattice");
      }
      out.points.push_back({latticePosition(q, step_m), p.color, static_cast<Label>(p.label)});
    }
    if (chunk.overrun()) return chunk.corrupt("the code is truncated");
  }
  if (chunk.overrun()) return chunk.corrupt("the code is truncated");
  if (out.points.size() != point_count)
    return chunk.corrupt("declares " + std::to_string(point_count) + " points but holds " +
                         std::to_string(out.points.size()));
  return out;
}

}  // namespace flatland::protocol
