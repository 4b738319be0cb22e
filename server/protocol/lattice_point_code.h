// The lattice point code of KIND_POINT_LATTICE chunks: a block's sampled points on the global
// lattice of `step_m` metres, relative to their cells, smaller than the same points as a Draco
// point cloud and faster to encode (bench_streaming measures both). Each cell is covered by a
// grid of voxels of 2x2x2 lattice steps (one of the map's 2 cm surfels per voxel, mostly). All
// symbols go through one adaptive binary range coder (range_coder.h); the browser's decoder is
// web/src/lattice_decode.js. In order:
//   - which cells of the block the chunk names (lattice_cells.h);
//   - per named cell: its point count, and how many of them lie outside its voxel grid;
//   - the grid's points: the box of voxels they occupy (low corner and size - 1 per axis, 6-bit
//     symbols), then voxel by voxel (x fastest, then y, then z) whether it holds points, its
//     context the voxels before it along x, y and z (empty, holding points, outside the box),
//     whether it holds more than one and how many more; per point its position in the voxel
//     (one bit per axis, its context the same bit of the first of those neighbours holding
//     points), its colour and its label;
//   - the other points: their offsets from the cell corner, colour and label.
// Colours are predicted as the mean of those neighbours' first points (else the previous
// point's colour); green's residual goes first, then red's and blue's minus green's. Labels are
// 3-bit symbols in the context of the previous point's label.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "core/cell_key.h"
#include "core/status.h"
#include "protocol/geometry_codec.h"
#include "protocol/lattice_cells.h"

namespace flatland::protocol {

// Lattice steps per cell edge the point code accepts (its voxel grid's edge is at most 33).
inline constexpr uint32_t kMaxPointCellSteps = 64;

// `cells` lie in the block whose first cell is `block_origin`. InvalidArgument for a point off
// the int32 lattice, not finite, or cell_steps outside [1, kMaxPointCellSteps].
StatusOr<std::string> encodeLatticePoints(const CellKey& block_origin, int block_cells,
                                          std::span<const CellContent> cells, double step_m,
                                          uint32_t cell_steps);

// DataLoss naming what is wrong when the code is truncated, out of range, or holds another
// number of points than `point_count`. Points come in cell-mask order, each cell's in voxel
// order.
StatusOr<LatticeDecoded> decodeLatticePoints(std::string_view code, const CellKey& block_origin,
                                             int block_cells, double step_m, uint32_t cell_steps,
                                             uint32_t point_count);

}  // namespace flatland::protocol
