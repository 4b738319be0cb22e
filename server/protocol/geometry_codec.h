// Geometry chunks of the wire protocol (flatland.v1.GeometryChunk): the polygons of a set of
// map cells in the lattice polygon code (lattice_polygon_code.h) or as one Draco triangle
// mesh, their sampled points in the lattice point code (lattice_point_code.h) or as one Draco
// point cloud. Vertices and points are quantised to a global
// lattice of `position_quantisation_m`, so a decoded vertex lies within half a step of the
// original on each axis. Draco attribute unique ids, for every decoder (C++ here, draco3d in
// the browser):
//   mesh:        0 POSITION float32 x3, 1 label uint8 (flatland.v1.Label), 2 polygon id uint32
//   point cloud: 0 POSITION float32 x3, 1 COLOR uint8 x3 (RGB), 2 label uint8
// Both attributes after POSITION are constant over a polygon's triangles (triangle fans).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "core/cell_key.h"
#include "core/image.h"
#include "core/label.h"
#include "core/status.h"
#include "flatland/v1/flatland.pb.h"

namespace flatland::protocol {

// Geometry chunks cover blocks of `block_cells`^3 cells, 1 to 8 (a mask of up to 512 bits names
// the cells a chunk carries).
inline constexpr int kMaxBlockCells = 8;
// The block containing `cell`: its key divided by `block_cells`, rounding down.
CellKey blockOf(const CellKey& cell, int block_cells);

// Frame W, metres.
struct WirePolygon {
  uint32_t id = 0;  // the map's stable polygon id
  Label label = Label::kUnknown;
  std::vector<Eigen::Vector3f> vertices_W;  // convex, in order around the polygon
};

struct WirePoint {
  Eigen::Vector3f position_W = Eigen::Vector3f::Zero();
  Rgb8 color;
  Label label = Label::kUnknown;
};

// What one map cell shows on the wire in one view mode.
struct CellContent {
  CellKey key;
  std::vector<WirePolygon> polygons;
  std::vector<WirePoint> points;
};

enum class PolygonCodec { kLattice, kDraco };
enum class PointCodec { kLattice, kDraco };

struct CodecOptions {
  double position_quantisation_m = 0.01;
  int compression_level = 7;  // Draco: 0 (fastest) .. 10 (smallest), speed 10 - level
  PolygonCodec polygon_codec = PolygonCodec::kLattice;
  PointCodec point_codec = PointCodec::kLattice;
  double cell_size_m = 0.1;  // the map's cells: the lattice code's reference corners
};

// The polygons of `cells`, all inside `block`, as one KIND_POLYGON_LATTICE (or, with
// PolygonCodec::kDraco, KIND_POLYGON_MESH) chunk naming every one of them (also those with no
// polygons). InvalidArgument for a cell outside the block, a non-finite vertex or a polygon of
// fewer than 3 vertices; Internal when Draco fails.
StatusOr<v1::GeometryChunk> encodePolygonChunk(const CellKey& block, int block_cells,
                                               std::span<const CellContent> cells,
                                               const CodecOptions& options);
// The points of `cells` as one KIND_POINT_LATTICE (or, with PointCodec::kDraco,
// KIND_POINT_CLOUD) chunk naming every cell. InvalidArgument as above, and for the lattice code
// with more than kMaxPointCellSteps lattice steps per cell edge.
StatusOr<v1::GeometryChunk> encodePointChunk(const CellKey& block, int block_cells,
                                             std::span<const CellContent> cells,
                                             const CodecOptions& options);

struct DecodedChunk {
  v1::GeometryChunk::Kind kind = v1::GeometryChunk::KIND_UNSPECIFIED;
  std::vector<CellKey> cells;
  std::vector<WirePolygon> polygons;  // one per polygon id, vertices in convex order
  std::vector<WirePoint> points;
};

// DataLoss naming what is wrong when the block or mask is invalid, the chunk's data does not
// decode as its kind (Draco with the attributes above, or the lattice code), or its counts
// disagree with the header.
StatusOr<DecodedChunk> decodeChunk(const v1::GeometryChunk& chunk);

}  // namespace flatland::protocol
