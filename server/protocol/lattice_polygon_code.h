// The lattice polygon code of KIND_POLYGON_LATTICE chunks: a block's polygons coded relative
// to their cells on the global lattice of `step_m` metres, about 4x smaller than the same
// polygons as a Draco mesh (bench_streaming measures both). All symbols go through one adaptive
// binary range coder (range_coder.h); the browser's decoder is web/src/lattice_decode.js. In
// order:
//   - which cells of the block the chunk names: one bit per cell in cell-mask order, its
//     context the bits of the cells before it along x, y and z;
//   - the bit width of the chunk's largest polygon id;
//   - per named cell, in Z-order of the cells (zOrder), its polygon count; per polygon: the
//     axis a closest to its normal (u, v: the two after it, cyclically); its label (context:
//     whether a is z, and the label of its reference, the first polygon of axis a in the cell
//     before it along x, y or z, else of the previous polygon); its id (as the continuation of
//     one of the 16 most recent runs of ids, give or take a few, else whole: the map numbers a
//     keyframe's new polygons in Z-order of their cells); vertex count - 1; then its vertices
//     on the lattice, starting with the one nearest the cell's low corner (cell key *
//     cell_steps), consecutive duplicates dropped: along u and v each vertex is "as before" or
//     a position relative to the corner (5-bit symbols, -4 .. 26 steps, else an escape and the
//     number); along a the first vertex's residual against the reference's plane (the plane of
//     its widest triangle), else its offset from the corner (as along u and v), the others'
//     residuals against the plane of the widest triangle (vertex 0 and two others, by area
//     along a) of the vertices before them, or while there is none their differences to the
//     one before.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/cell_key.h"
#include "core/status.h"
#include "protocol/geometry_codec.h"
#include "protocol/lattice_cells.h"

namespace flatland::protocol {

// `cells` lie in the block whose first cell is `block_origin`. InvalidArgument for a vertex off
// the int32 lattice or more polygons or vertices than a cell can hold.
StatusOr<std::string> encodeLatticePolygons(const CellKey& block_origin, int block_cells,
                                            std::span<const CellContent> cells, double step_m,
                                            uint32_t cell_steps);

// DataLoss naming what is wrong when the code is truncated, out of range, or holds another
// number of polygons than `polygon_count`.
StatusOr<LatticeDecoded> decodeLatticePolygons(std::string_view code, const CellKey& block_origin,
                                               int block_cells, double step_m, uint32_t cell_steps,
                                               uint32_t polygon_count);

}  // namespace flatland::protocol
