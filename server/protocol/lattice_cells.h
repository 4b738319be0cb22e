// What the lattice codes (lattice_polygon_code.h, lattice_point_code.h) share: coordinates on
// the global lattice, cells' corners on it, and the code naming a chunk's cells inside its
// block (one bit per cell in cell-mask order, its context the bits of the cells before it
// along x, y and z).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/cell_key.h"
#include "core/status.h"
#include "protocol/geometry_codec.h"
#include "protocol/range_coder.h"

namespace flatland::protocol {

// Lattice coordinates stay within +-2^31 so the browser's doubles hold them and their products
// exactly.
inline constexpr int64_t kMaxLattice = int64_t{1} << 31;
inline constexpr double kMaxLatticeStep_m = 1.0;
// Lattice steps per cell edge the codes accept.
inline constexpr uint32_t kMaxCellSteps = 1024;

using Lattice3 = std::array<int64_t, 3>;

inline int64_t floorDiv(int64_t a, int64_t b) {  // b > 0
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

inline Lattice3 cellCorner(const CellKey& key, uint32_t cell_steps) {
  return {int64_t{key.x} * cell_steps, int64_t{key.y} * cell_steps, int64_t{key.z} * cell_steps};
}

// The lattice point nearest `p_W`; nullopt off the lattice (or not finite).
std::optional<Lattice3> latticePoint(const Eigen::Vector3f& p_W, double step_m);

Eigen::Vector3f latticePosition(const Lattice3& q, double step_m);

// The cells in cell-mask order of the block whose first cell is `origin` (null where `cells`
// has none). InvalidArgument for a cell outside the block or named twice.
StatusOr<std::vector<const CellContent*>> cellsByMaskIndex(const CellKey& origin, int block_cells,
                                                           std::span<const CellContent> cells);

// DataLoss naming `code` ("lattice polygon chunk", ...) when a chunk's lattice step is not
// positive, its cell_steps outside [1, max_cell_steps] or its block_cells out of range.
Status checkLatticeChunk(const std::string& code, double step_m, uint32_t cell_steps,
                         uint32_t max_cell_steps, int block_cells);

inline CellKey cellAtMaskIndex(const CellKey& origin, int block_cells, int i) {
  const int n = block_cells;
  return origin.offset(i % n, (i / n) % n, i / (n * n));
}

// The cell-mask indices of a block of n^3 cells in Z-order of the cells (CellKey::mortonCode):
// the order in which the polygon code visits them.
const std::vector<int>& zOrder(int block_cells);

// What a lattice code holds.
struct LatticeDecoded {
  std::vector<CellKey> cells;  // named, in cell-mask order
  std::vector<WirePolygon> polygons;
  std::vector<WirePoint> points;
};

using NamedCellModels = std::array<BitModel, 8>;

// `named` holds one 0/1 per cell of the block (the decoder's are filled in).
template <typename IO>
bool codeNamedCells(IO& io, NamedCellModels& models, int block_cells, std::vector<int>& named) {
  const int n = block_cells;
  for (int i = 0; i < n * n * n; ++i) {
    const int x = i % n, y = (i / n) % n, z = i / (n * n);
    const int context =
        (x > 0 && named[i - 1]) | (y > 0 && named[i - n]) << 1 | (z > 0 && named[i - n * n]) << 2;
    if (!io.bit(models[context], named[i])) return false;
  }
  return true;
}

}  // namespace flatland::protocol
