#include "protocol/lattice_cells.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace flatland::protocol {

std::optional<Lattice3> latticePoint(const Eigen::Vector3f& p_W, double step_m) {
  Lattice3 q;
  for (int k = 0; k < 3; ++k) {
    const double steps = std::round(static_cast<double>(p_W[k]) / step_m);
    if (!(std::abs(steps) < static_cast<double>(kMaxLattice))) return std::nullopt;
    q[k] = static_cast<int64_t>(steps);
  }
  return q;
}

Eigen::Vector3f latticePosition(const Lattice3& q, double step_m) {
  return {static_cast<float>(static_cast<double>(q[0]) * step_m),
          static_cast<float>(static_cast<double>(q[1]) * step_m),
          static_cast<float>(static_cast<double>(q[2]) * step_m)};
}

Status checkLatticeChunk(const std::string& code, double step_m, uint32_t cell_steps,
                         uint32_t max_cell_steps, int block_cells) {
  if (!(step_m > 0) || !std::isfinite(step_m))
    return dataLoss(code + " has no positive quantisation step");
  // No map is quantised coarser than a metre; coarser steps times lattice coordinates of up
  // to 2^31 would leave the range of float.
  if (step_m > kMaxLatticeStep_m)
    return dataLoss(code + " has a quantisation step of " + std::to_string(step_m) + " m, over " +
                    std::to_string(kMaxLatticeStep_m) + " m");
  if (cell_steps < 1 || cell_steps > max_cell_steps)
    return dataLoss(code + " has cell_steps " + std::to_string(cell_steps) + ", outside [1, " +
                    std::to_string(max_cell_steps) + "]");
  if (block_cells < 1 || block_cells > kMaxBlockCells)
    return dataLoss(code + " has block_cells " + std::to_string(block_cells));
  return okStatus();
}

StatusOr<std::vector<const CellContent*>> cellsByMaskIndex(const CellKey& origin, int block_cells,
                                                           std::span<const CellContent> cells) {
  if (block_cells < 1 || block_cells > kMaxBlockCells)
    return invalidArgument("block_cells must be in [1, " + std::to_string(kMaxBlockCells) + "]");
  const int n = block_cells;
  std::vector<const CellContent*> by_index(static_cast<size_t>(n * n * n), nullptr);
  for (const CellContent& cell : cells) {
    const CellKey offset{cell.key.x - origin.x, cell.key.y - origin.y, cell.key.z - origin.z};
    if (std::min({offset.x, offset.y, offset.z}) < 0 ||
        std::max({offset.x, offset.y, offset.z}) >= n)
      return invalidArgument("a cell lies outside the chunk's block");
    const CellContent*& slot = by_index[offset.x + n * (offset.y + n * offset.z)];
    if (slot != nullptr) return invalidArgument("a cell is named twice");
    slot = &cell;
  }
  return by_index;
}

const std::vector<int>& zOrder(int block_cells) {
  static const auto orders = [] {
    std::array<std::vector<int>, kMaxBlockCells + 1> out;
    for (int n = 1; n <= kMaxBlockCells; ++n) {
      std::vector<int>& order = out[static_cast<size_t>(n)];
      order.resize(static_cast<size_t>(n * n * n));
      std::iota(order.begin(), order.end(), 0);
      const auto code = [n](int i) { return cellAtMaskIndex({}, n, i).mortonCode(); };
      std::sort(order.begin(), order.end(), [&](int a, int b) { return code(a) < code(b); });
    }
    return out;
  }();
  return orders.at(static_cast<size_t>(std::clamp(block_cells, 0, kMaxBlockCells)));
}

}  // namespace flatland::protocol
