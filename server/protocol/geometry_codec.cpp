#include "protocol/geometry_codec.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>

#include "protocol/lattice_point_code.h"
#include "protocol/lattice_polygon_code.h"

namespace flatland::protocol {
namespace {

constexpr uint32_t kPositionId = 0;
constexpr uint32_t kMeshLabelId = 1, kMeshPolygonId = 2;
constexpr uint32_t kPointColorId = 1, kPointLabelId = 2;

// The quantisation box of a chunk: its origin on the global lattice of `step`, so that every
// chunk rounds a vertex to the same lattice point, and enough bits to cover the extent.
struct Lattice {
  Eigen::Vector3f origin;
  int bits = 1;
  float range = 0;
};

Lattice latticeOf(const Eigen::Vector3f& min_W, const Eigen::Vector3f& max_W, double step) {
  Lattice lattice;
  Eigen::Vector3d origin;
  double extent_steps = 1;
  for (int i = 0; i < 3; ++i) {
    origin[i] = std::floor(min_W[i] / step) * step;
    extent_steps = std::max(extent_steps, std::ceil((max_W[i] - origin[i]) / step) + 1);
  }
  lattice.origin = origin.cast<float>();
  while ((1 << lattice.bits) - 1 < extent_steps) ++lattice.bits;
  lattice.range = static_cast<float>(step * ((1 << lattice.bits) - 1));
  return lattice;
}

Status checkOptions(const CodecOptions& options) {
  if (!(options.position_quantisation_m > 0) || !std::isfinite(options.position_quantisation_m))
    return invalidArgument("position quantisation must be a positive number of metres");
  if (options.compression_level < 0 || options.compression_level > 10)
    return invalidArgument("compression level must be in [0, 10]");
  if (!(options.cell_size_m >= options.position_quantisation_m) ||
      !std::isfinite(options.cell_size_m))
    return invalidArgument(
        "cell size must be a number of metres of at least one quantisation step");
  return okStatus();
}

StatusOr<std::string> encodeWith(const draco::PointCloud* cloud, const draco::Mesh* mesh,
                                 const Lattice& lattice, const CodecOptions& options) {
  draco::Encoder encoder;
  const int speed = 10 - options.compression_level;
  encoder.SetSpeedOptions(speed, speed);
  const float origin[3] = {lattice.origin.x(), lattice.origin.y(), lattice.origin.z()};
  encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, lattice.bits, 3,
                                           origin, lattice.range);
  draco::EncoderBuffer buffer;
  const draco::Status status = mesh ? encoder.EncodeMeshToBuffer(*mesh, &buffer)
                                    : encoder.EncodePointCloudToBuffer(*cloud, &buffer);
  if (!status.ok())
    return internalError(std::string("Draco encoding failed: ") + status.error_msg());
  return std::string(buffer.data(), buffer.size());
}

// The bit naming `cell` in the mask of `block`.
int maskBit(const CellKey& block, int block_cells, const CellKey& cell) {
  const int x = cell.x - block.x * block_cells, y = cell.y - block.y * block_cells,
            z = cell.z - block.z * block_cells;
  return x + block_cells * (y + block_cells * z);
}

// Sets the chunk's block after checking every cell lies in it, and, unless the chunk's code
// names its cells itself (the lattice code), the cell mask.
Status nameCells(const CellKey& block, int block_cells, std::span<const CellContent> cells,
                 bool with_mask, v1::GeometryChunk& chunk) {
  if (block_cells < 1 || block_cells > kMaxBlockCells)
    return invalidArgument("block_cells must be in [1, " + std::to_string(kMaxBlockCells) + "]");
  std::string mask((block_cells * block_cells * block_cells + 7) / 8, '\0');
  for (const CellContent& cell : cells) {
    if (blockOf(cell.key, block_cells) != block)
      return invalidArgument("cell (" + std::to_string(cell.key.x) + ", " +
                             std::to_string(cell.key.y) + ", " + std::to_string(cell.key.z) +
                             ") is outside the chunk's block");
    const int bit = maskBit(block, block_cells, cell.key);
    mask[bit / 8] = static_cast<char>(mask[bit / 8] | (1 << (bit % 8)));
  }
  chunk.mutable_block()->set_x(block.x);
  chunk.mutable_block()->set_y(block.y);
  chunk.mutable_block()->set_z(block.z);
  chunk.set_block_cells(static_cast<uint32_t>(block_cells));
  if (with_mask) chunk.set_cell_mask(std::move(mask));
  return okStatus();
}

// The first cell of the chunk's block, after checking its size and range.
StatusOr<CellKey> blockOrigin(const v1::GeometryChunk& chunk) {
  const int n = static_cast<int>(chunk.block_cells());
  if (n < 1 || n > kMaxBlockCells)
    return dataLoss("geometry chunk has block_cells " + std::to_string(chunk.block_cells()) +
                    ", outside [1, " + std::to_string(kMaxBlockCells) + "]");
  // In 64 bits: a hostile block coordinate times n overflows 32. Every cell of the block,
  // not only its first, must be in range.
  const auto inRange = [n](int64_t block) {
    return std::abs(block * n) <= CellKey::kMaxAbsCoordinate &&
           std::abs(block * n + n - 1) <= CellKey::kMaxAbsCoordinate;
  };
  const v1::CellId& block = chunk.block();
  if (!inRange(block.x()) || !inRange(block.y()) || !inRange(block.z()))
    return dataLoss("geometry chunk's block is out of range");
  return CellKey{block.x() * n, block.y() * n, block.z() * n};
}

StatusOr<std::vector<CellKey>> maskedCells(const v1::GeometryChunk& chunk, const CellKey& origin) {
  const int n = static_cast<int>(chunk.block_cells());
  const int cells_in_block = n * n * n;
  const std::string& mask = chunk.cell_mask();
  if (mask.size() != static_cast<size_t>((cells_in_block + 7) / 8))
    return dataLoss("geometry chunk's cell mask has " + std::to_string(mask.size()) +
                    " bytes, not " + std::to_string((cells_in_block + 7) / 8));
  const auto bit = [&](int i) { return (static_cast<uint8_t>(mask[i / 8]) >> (i % 8)) & 1; };
  for (int i = cells_in_block; i < 8 * static_cast<int>(mask.size()); ++i)
    if (bit(i)) return dataLoss("geometry chunk's cell mask names cells outside its block");
  std::vector<CellKey> cells;
  for (int i = 0; i < cells_in_block; ++i)
    if (bit(i)) cells.push_back(origin.offset(i % n, (i / n) % n, i / (n * n)));
  return cells;
}

Status checkFinite(const Eigen::Vector3f& p, const CellKey& key) {
  if (p.allFinite()) return okStatus();
  return invalidArgument("cell (" + std::to_string(key.x) + ", " + std::to_string(key.y) + ", " +
                         std::to_string(key.z) + ") has a non-finite vertex");
}

// Orders the distinct vertices of one decoded polygon around its centroid, in the plane of
// its first triangle (Draco may reorder and deduplicate corners).
std::vector<Eigen::Vector3f> convexOrder(std::vector<Eigen::Vector3f> vertices,
                                         const Eigen::Vector3f& normal) {
  std::sort(vertices.begin(), vertices.end(), [](const auto& a, const auto& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  for (const auto& v : vertices) centroid += v;
  centroid /= static_cast<float>(vertices.size());
  const Eigen::Vector3f u = normal.unitOrthogonal();
  const Eigen::Vector3f w = normal.cross(u);
  auto angle = [&](const Eigen::Vector3f& v) {
    return std::atan2((v - centroid).dot(w), (v - centroid).dot(u));
  };
  std::sort(vertices.begin(), vertices.end(),
            [&](const auto& a, const auto& b) { return angle(a) < angle(b); });
  return vertices;
}

const draco::PointAttribute* attribute(const draco::PointCloud& cloud, uint32_t unique_id,
                                       draco::GeometryAttribute::Type type, int components) {
  const draco::PointAttribute* att = cloud.GetAttributeByUniqueId(unique_id);
  if (att == nullptr || att->attribute_type() != type || att->num_components() != components)
    return nullptr;
  return att;
}

// The chunk's lattice fields and code, `encode` one of the lattice codes.
template <typename Encode>
StatusOr<v1::GeometryChunk> encodeLatticeChunk(const CellKey& block, int block_cells,
                                               std::span<const CellContent> cells,
                                               const CodecOptions& options,
                                               v1::GeometryChunk::Kind kind, Encode encode,
                                               v1::GeometryChunk chunk) {
  const auto cell_steps =
      static_cast<uint32_t>(std::lround(options.cell_size_m / options.position_quantisation_m));
  const CellKey origin{block.x * block_cells, block.y * block_cells, block.z * block_cells};
  auto code = encode(origin, block_cells, cells, options.position_quantisation_m, cell_steps);
  if (!code.ok()) return code.status();
  chunk.set_kind(kind);
  chunk.set_data(std::move(*code));
  chunk.set_quantisation_m(static_cast<float>(options.position_quantisation_m));
  chunk.set_cell_steps(cell_steps);
  return chunk;
}

}  // namespace

CellKey blockOf(const CellKey& cell, int block_cells) {
  return {static_cast<int32_t>(floorDiv(cell.x, block_cells)),
          static_cast<int32_t>(floorDiv(cell.y, block_cells)),
          static_cast<int32_t>(floorDiv(cell.z, block_cells))};
}

StatusOr<v1::GeometryChunk> encodePolygonChunk(const CellKey& block, int block_cells,
                                               std::span<const CellContent> cells,
                                               const CodecOptions& options) {
  if (Status status = checkOptions(options); !status.ok()) return status;
  int faces = 0;
  Eigen::Vector3f min_W = Eigen::Vector3f::Constant(INFINITY), max_W = -min_W;
  for (const CellContent& cell : cells) {
    for (const WirePolygon& polygon : cell.polygons) {
      if (polygon.vertices_W.size() < 3)
        return invalidArgument("polygon " + std::to_string(polygon.id) +
                               " has fewer than 3 vertices");
      faces += static_cast<int>(polygon.vertices_W.size()) - 2;
      for (const auto& v : polygon.vertices_W) {
        if (Status status = checkFinite(v, cell.key); !status.ok()) return status;
        min_W = min_W.cwiseMin(v);
        max_W = max_W.cwiseMax(v);
      }
    }
  }
  v1::GeometryChunk chunk;
  const bool lattice = options.polygon_codec == PolygonCodec::kLattice;
  if (Status status = nameCells(block, block_cells, cells, !lattice, chunk); !status.ok())
    return status;
  if (lattice) {
    uint32_t polygons = 0;
    for (const CellContent& cell : cells) polygons += static_cast<uint32_t>(cell.polygons.size());
    chunk.set_polygon_count(polygons);
    return encodeLatticeChunk(block, block_cells, cells, options,
                              v1::GeometryChunk::KIND_POLYGON_LATTICE, encodeLatticePolygons,
                              std::move(chunk));
  }
  chunk.set_kind(v1::GeometryChunk::KIND_POLYGON_MESH);
  if (faces == 0) return chunk;

  draco::TriangleSoupMeshBuilder builder;
  builder.Start(faces);
  const int position =
      builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int label = builder.AddAttribute(draco::GeometryAttribute::GENERIC, 1, draco::DT_UINT8);
  const int polygon_id =
      builder.AddAttribute(draco::GeometryAttribute::GENERIC, 1, draco::DT_UINT32);
  int face = 0, polygons = 0;
  for (const CellContent& cell : cells) {
    for (const WirePolygon& polygon : cell.polygons) {
      ++polygons;
      const auto& v = polygon.vertices_W;
      const uint8_t label_value = static_cast<uint8_t>(polygon.label);
      for (size_t i = 1; i + 1 < v.size(); ++i, ++face) {
        const draco::FaceIndex f(face);
        builder.SetAttributeValuesForFace(position, f, v[0].data(), v[i].data(), v[i + 1].data());
        builder.SetPerFaceAttributeValueForFace(label, f, &label_value);
        builder.SetPerFaceAttributeValueForFace(polygon_id, f, &polygon.id);
      }
    }
  }
  std::unique_ptr<draco::Mesh> mesh = builder.Finalize();
  if (!mesh) return internalError("Draco could not build the polygon mesh");
  auto encoded = encodeWith(nullptr, mesh.get(),
                            latticeOf(min_W, max_W, options.position_quantisation_m), options);
  if (!encoded.ok()) return encoded.status();
  chunk.set_data(std::move(*encoded));
  chunk.set_polygon_count(static_cast<uint32_t>(polygons));
  return chunk;
}

StatusOr<v1::GeometryChunk> encodePointChunk(const CellKey& block, int block_cells,
                                             std::span<const CellContent> cells,
                                             const CodecOptions& options) {
  if (Status status = checkOptions(options); !status.ok()) return status;
  size_t count = 0;
  Eigen::Vector3f min_W = Eigen::Vector3f::Constant(INFINITY), max_W = -min_W;
  for (const CellContent& cell : cells) {
    count += cell.points.size();
    for (const WirePoint& point : cell.points) {
      if (Status status = checkFinite(point.position_W, cell.key); !status.ok()) return status;
      min_W = min_W.cwiseMin(point.position_W);
      max_W = max_W.cwiseMax(point.position_W);
    }
  }
  v1::GeometryChunk chunk;
  const bool lattice = options.point_codec == PointCodec::kLattice;
  if (Status status = nameCells(block, block_cells, cells, !lattice, chunk); !status.ok())
    return status;
  chunk.set_point_count(static_cast<uint32_t>(count));
  if (lattice)
    return encodeLatticeChunk(block, block_cells, cells, options,
                              v1::GeometryChunk::KIND_POINT_LATTICE, encodeLatticePoints,
                              std::move(chunk));
  chunk.set_kind(v1::GeometryChunk::KIND_POINT_CLOUD);
  if (count == 0) return chunk;

  draco::PointCloudBuilder builder;
  builder.Start(static_cast<draco::PointIndex::ValueType>(count));
  const int position =
      builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int color = builder.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT8);
  const int label = builder.AddAttribute(draco::GeometryAttribute::GENERIC, 1, draco::DT_UINT8);
  draco::PointIndex index(0);
  for (const CellContent& cell : cells) {
    for (const WirePoint& point : cell.points) {
      const uint8_t rgb[3] = {point.color.r, point.color.g, point.color.b};
      const uint8_t label_value = static_cast<uint8_t>(point.label);
      builder.SetAttributeValueForPoint(position, index, point.position_W.data());
      builder.SetAttributeValueForPoint(color, index, rgb);
      builder.SetAttributeValueForPoint(label, index, &label_value);
      ++index;
    }
  }
  std::unique_ptr<draco::PointCloud> cloud = builder.Finalize(/*deduplicate_points=*/false);
  if (!cloud) return internalError("Draco could not build the point cloud");
  auto encoded = encodeWith(cloud.get(), nullptr,
                            latticeOf(min_W, max_W, options.position_quantisation_m), options);
  if (!encoded.ok()) return encoded.status();
  chunk.set_data(std::move(*encoded));
  return chunk;
}

StatusOr<DecodedChunk> decodeChunk(const v1::GeometryChunk& chunk) {
  DecodedChunk decoded;
  decoded.kind = chunk.kind();
  if (!v1::GeometryChunk::Kind_IsValid(chunk.kind()) ||
      chunk.kind() == v1::GeometryChunk::KIND_UNSPECIFIED)
    return dataLoss("geometry chunk has an unknown kind " + std::to_string(chunk.kind()));
  auto origin = blockOrigin(chunk);
  if (!origin.ok()) return origin.status();
  if (chunk.kind() == v1::GeometryChunk::KIND_POLYGON_LATTICE ||
      chunk.kind() == v1::GeometryChunk::KIND_POINT_LATTICE) {
    const bool polygons = chunk.kind() == v1::GeometryChunk::KIND_POLYGON_LATTICE;
    if (!chunk.cell_mask().empty() || (polygons ? chunk.point_count() : chunk.polygon_count()) != 0)
      return dataLoss(polygons ? "lattice polygon chunk carries a cell mask or points"
                               : "lattice point chunk carries a cell mask or polygons");
    const int n = static_cast<int>(chunk.block_cells());
    auto lattice = polygons
                       ? decodeLatticePolygons(chunk.data(), *origin, n, chunk.quantisation_m(),
                                               chunk.cell_steps(), chunk.polygon_count())
                       : decodeLatticePoints(chunk.data(), *origin, n, chunk.quantisation_m(),
                                             chunk.cell_steps(), chunk.point_count());
    if (!lattice.ok()) return lattice.status();
    decoded.cells = std::move(lattice->cells);
    decoded.polygons = std::move(lattice->polygons);
    decoded.points = std::move(lattice->points);
    return decoded;
  }
  auto cells = maskedCells(chunk, *origin);
  if (!cells.ok()) return cells.status();
  decoded.cells = std::move(*cells);
  const bool is_mesh = chunk.kind() == v1::GeometryChunk::KIND_POLYGON_MESH;
  if (chunk.data().empty()) {
    if (chunk.polygon_count() != 0 || chunk.point_count() != 0)
      return dataLoss("geometry chunk declares geometry but carries no Draco data");
    return decoded;
  }
  draco::DecoderBuffer buffer;
  buffer.Init(chunk.data().data(), chunk.data().size());
  draco::Decoder decoder;
  if (is_mesh) {
    auto mesh = decoder.DecodeMeshFromBuffer(&buffer);
    if (!mesh.ok())
      return dataLoss(std::string("polygon chunk: Draco: ") + mesh.status().error_msg());
    const draco::Mesh& m = *mesh.value();
    const auto* position = attribute(m, kPositionId, draco::GeometryAttribute::POSITION, 3);
    const auto* label = attribute(m, kMeshLabelId, draco::GeometryAttribute::GENERIC, 1);
    const auto* polygon_id = attribute(m, kMeshPolygonId, draco::GeometryAttribute::GENERIC, 1);
    if (!position || !label || !polygon_id)
      return dataLoss("polygon chunk lacks its position, label or polygon id attribute");
    struct Gathered {
      Label label;
      Eigen::Vector3f normal = Eigen::Vector3f::Zero();
      std::vector<Eigen::Vector3f> vertices;
    };
    std::map<uint32_t, Gathered> by_id;
    for (draco::FaceIndex f(0); f < m.num_faces(); ++f) {
      const draco::Mesh::Face& face = m.face(f);
      uint32_t id = 0;
      uint8_t label_value = 0;
      polygon_id->ConvertValue<uint32_t>(polygon_id->mapped_index(face[0]), 1, &id);
      label->ConvertValue<uint8_t>(label->mapped_index(face[0]), 1, &label_value);
      if (label_value >= kLabelCount)
        return dataLoss("polygon chunk: label " + std::to_string(label_value) + " is unknown");
      Gathered& polygon = by_id[id];
      polygon.label = static_cast<Label>(label_value);
      Eigen::Vector3f corners[3];
      for (int c = 0; c < 3; ++c)
        position->ConvertValue<float>(position->mapped_index(face[c]), 3, corners[c].data());
      // Area-weighted: a sliver triangle's normal is noise after quantisation.
      polygon.normal += (corners[1] - corners[0]).cross(corners[2] - corners[0]);
      polygon.vertices.insert(polygon.vertices.end(), corners, corners + 3);
    }
    if (by_id.size() != chunk.polygon_count())
      return dataLoss("polygon chunk declares " + std::to_string(chunk.polygon_count()) +
                      " polygons but holds " + std::to_string(by_id.size()));
    for (auto& [id, polygon] : by_id) {
      const Eigen::Vector3f normal =
          polygon.normal.norm() > 0 ? polygon.normal.normalized() : Eigen::Vector3f::UnitZ();
      decoded.polygons.push_back({id, polygon.label, convexOrder(polygon.vertices, normal)});
    }
    return decoded;
  }
  auto cloud = decoder.DecodePointCloudFromBuffer(&buffer);
  if (!cloud.ok())
    return dataLoss(std::string("point chunk: Draco: ") + cloud.status().error_msg());
  const draco::PointCloud& pc = *cloud.value();
  const auto* position = attribute(pc, kPositionId, draco::GeometryAttribute::POSITION, 3);
  const auto* color = attribute(pc, kPointColorId, draco::GeometryAttribute::COLOR, 3);
  const auto* label = attribute(pc, kPointLabelId, draco::GeometryAttribute::GENERIC, 1);
  if (!position || !color || !label)
    return dataLoss("point chunk lacks its position, colour or label attribute");
  if (pc.num_points() != chunk.point_count())
    return dataLoss("point chunk declares " + std::to_string(chunk.point_count()) +
                    " points but holds " + std::to_string(pc.num_points()));
  decoded.points.resize(pc.num_points());
  for (draco::PointIndex p(0); p < pc.num_points(); ++p) {
    WirePoint& point = decoded.points[p.value()];
    uint8_t rgb[3] = {0, 0, 0}, label_value = 0;
    position->ConvertValue<float>(position->mapped_index(p), 3, point.position_W.data());
    color->ConvertValue<uint8_t>(color->mapped_index(p), 3, rgb);
    label->ConvertValue<uint8_t>(label->mapped_index(p), 1, &label_value);
    if (label_value >= kLabelCount)
      return dataLoss("point chunk: label " + std::to_string(label_value) + " is unknown");
    point.color = {rgb[0], rgb[1], rgb[2]};
    point.label = static_cast<Label>(label_value);
  }
  return decoded;
}

}  // namespace flatland::protocol
