#include "mapping/map_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/text_file.h"
#include "flatland/v1/map_file.pb.h"
#include "mapping/internal/stored_cell.h"

namespace flatland::mapping {
namespace {
using internal::appendLittleEndian;
using internal::crc32;
using internal::readLittleEndian;

constexpr char kMagic[8] = {'F', 'L', 'M', 'A', 'P', '\r', '\n', '\x1a'};
constexpr size_t kHeaderBytes = 8 + 4 + 8;

}  // namespace

std::string internal::mapFileBytes(const v1::MapFile& file) {
  const std::string body = file.SerializeAsString();
  std::string bytes(kMagic, sizeof kMagic);
  appendLittleEndian<uint32_t>(bytes, kMapFormatVersion);
  appendLittleEndian<uint64_t>(bytes, body.size());
  bytes += body;
  appendLittleEndian<uint32_t>(bytes, crc32(body));
  return bytes;
}

std::string mapFileBytes(const PolygonMap& map, const std::string& source) {
  v1::MapFile file;
  file.set_source(source);
  file.set_cell_size_m(map.config().cell_size_m);
  file.set_map_version(map.version());
  file.set_created_by("flatland");
  file.set_next_polygon_id(map.nextPolygonId());
  for (const auto& [key, cell] : map.cells()) internal::encodeCell(key, cell, *file.add_cells());
  return internal::mapFileBytes(file);
}

Status saveMap(const PolygonMap& map, const std::string& path, const std::string& source) {
  return writeFileAtomically(path, mapFileBytes(map, source));
}

namespace {

// The checked body of a .flmap file.
StatusOr<v1::MapFile> readMapFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return notFound("cannot open map file " + path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string bytes = buffer.str();
  if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    return dataLoss(path + ": not a Flatland map file (bad magic)");
  }
  const uint32_t format = readLittleEndian<uint32_t>(bytes.data() + 8);
  if (format != kMapFormatVersion) {
    return invalidArgument(path + ": map format version " + std::to_string(format) +
                           ", this build reads version " + std::to_string(kMapFormatVersion));
  }
  const uint64_t length = readLittleEndian<uint64_t>(bytes.data() + 12);
  // Compared without adding to `length`: a forged length near 2^64 would wrap around.
  if (bytes.size() < kHeaderBytes + 4 || length != bytes.size() - kHeaderBytes - 4) {
    return dataLoss(path + ": truncated or oversized (" + std::to_string(bytes.size()) +
                    " bytes, the header promises a body of " + std::to_string(length) + " bytes)");
  }
  const std::string body = bytes.substr(kHeaderBytes, length);
  if (readLittleEndian<uint32_t>(bytes.data() + kHeaderBytes + length) != crc32(body)) {
    return dataLoss(path + ": checksum mismatch (the file is corrupt)");
  }
  v1::MapFile file;
  if (!file.ParseFromString(body)) return dataLoss(path + ": cannot decode the map body");
  return file;
}

}  // namespace

StatusOr<std::string> storedMapSource(const std::string& path) {
  ASSIGN_OR_RETURN(v1::MapFile file, readMapFile(path));
  return file.source();
}

StatusOr<PolygonMap> loadMap(const std::string& path, const MappingConfig& config) {
  ASSIGN_OR_RETURN(v1::MapFile file, readMapFile(path));
  if (std::abs(file.cell_size_m() - config.cell_size_m) > 1e-9) {
    return invalidArgument(path + ": the map was built with cell_size_m " +
                           std::to_string(file.cell_size_m()) + ", the configuration says " +
                           std::to_string(config.cell_size_m));
  }
  std::unordered_map<CellKey, MapCell, CellKeyHash> cells;
  for (const v1::StoredCell& c : file.cells()) {
    ASSIGN_OR_RETURN(cells[internal::keyOf(c)], internal::decodeCell(c, path));
  }
  PolygonMap map(config);
  map.restore(std::move(cells), file.map_version(), file.next_polygon_id());
  return map;
}

std::string plyBytes(const PolygonMap& map) {
  std::string vertices, faces;
  size_t vertex_count = 0, face_count = 0;
  auto put_float = [&](float f) { vertices.append(reinterpret_cast<const char*>(&f), 4); };
  for (const auto& [key, cell] : map.cells()) {
    for (const MapPolygon& p : cell.polygons) {
      const auto vs = p.polygon.vertices3d();
      if (vs.size() < 3 || vs.size() > 255) continue;
      const Rgb8 color = labelColor(p.label);
      faces.push_back(static_cast<char>(vs.size()));
      for (const auto& v : vs) {
        put_float(static_cast<float>(v.x()));
        put_float(static_cast<float>(v.y()));
        put_float(static_cast<float>(v.z()));
        vertices.push_back(static_cast<char>(color.r));
        vertices.push_back(static_cast<char>(color.g));
        vertices.push_back(static_cast<char>(color.b));
        vertices.push_back(static_cast<char>(p.label));
        const int32_t index = static_cast<int32_t>(vertex_count++);
        faces.append(reinterpret_cast<const char*>(&index), 4);
      }
      ++face_count;
    }
  }
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment Flatland polygon map, version "
         << map.version() << "\nelement vertex " << vertex_count
         << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
            "property uchar green\nproperty uchar blue\nproperty uchar label\nelement face "
         << face_count << "\nproperty list uchar int vertex_indices\nend_header\n";
  return header.str() + vertices + faces;
}

// glTF 2.0 binary: one triangle mesh (each polygon a fan) with the label colours as COLOR_0,
// under a node that turns W (z up) into glTF's y-up frame.
std::string glbBytes(const PolygonMap& map) {
  std::string positions, colors, indices;
  uint32_t vertex_count = 0, index_count = 0;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo;
  auto append = [](std::string& out, const auto& value) {
    out.append(reinterpret_cast<const char*>(&value), sizeof value);
  };
  for (const auto& [key, cell] : map.cells()) {
    for (const MapPolygon& p : cell.polygons) {
      const auto& vs = p.polygon.vertices3d();
      if (vs.size() < 3) continue;
      const Rgb8 color = labelColor(p.label);
      const uint32_t first = vertex_count;
      for (const auto& v : vs) {
        const Eigen::Vector3f f = v.cast<float>();
        lo = lo.cwiseMin(f);
        hi = hi.cwiseMax(f);
        for (int k = 0; k < 3; ++k) append(positions, f[k]);
        for (uint8_t c : {color.r, color.g, color.b, uint8_t{255}})
          colors.push_back(static_cast<char>(c));
        ++vertex_count;
      }
      for (uint32_t i = 1; i + 1 < vs.size(); ++i) {
        for (uint32_t index : {first, first + i, first + i + 1}) append(indices, index);
        index_count += 3;
      }
    }
  }
  const std::string bin = positions + colors + indices;  // each a multiple of 4 bytes
  nlohmann::json gltf = {
      {"asset", {{"version", "2.0"}, {"generator", "flatland"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}, {"rotation", {-0.70710678, 0, 0, 0.70710678}}}}},
      {"buffers", {{{"byteLength", bin.size()}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", positions.size()}, {"target", 34962}},
        {{"buffer", 0},
         {"byteOffset", positions.size()},
         {"byteLength", colors.size()},
         {"target", 34962}},
        {{"buffer", 0},
         {"byteOffset", positions.size() + colors.size()},
         {"byteLength", indices.size()},
         {"target", 34963}}}}};
  if (vertex_count > 0) {
    gltf["meshes"] = {
        {{"primitives",
          {{{"attributes", {{"POSITION", 0}, {"COLOR_0", 1}}}, {"indices", 2}, {"mode", 4}}}}}};
    gltf["accessors"] = {
        {{"bufferView", 0},
         {"componentType", 5126},
         {"count", vertex_count},
         {"type", "VEC3"},
         {"min", {lo.x(), lo.y(), lo.z()}},
         {"max", {hi.x(), hi.y(), hi.z()}}},
        {{"bufferView", 1},
         {"componentType", 5121},
         {"normalized", true},
         {"count", vertex_count},
         {"type", "VEC4"}},
        {{"bufferView", 2}, {"componentType", 5125}, {"count", index_count}, {"type", "SCALAR"}}};
  } else {
    gltf["nodes"][0].erase("mesh");  // an empty map is a valid, empty scene
    gltf.erase("buffers");
    gltf.erase("bufferViews");
  }
  std::string json = gltf.dump();
  json.append((4 - json.size() % 4) % 4, ' ');
  std::string glb;
  appendLittleEndian<uint32_t>(glb, 0x46546C67);  // "glTF"
  appendLittleEndian<uint32_t>(glb, 2);
  const bool has_bin = vertex_count > 0;
  appendLittleEndian<uint32_t>(
      glb, static_cast<uint32_t>(12 + 8 + json.size() + (has_bin ? 8 + bin.size() : 0)));
  appendLittleEndian<uint32_t>(glb, static_cast<uint32_t>(json.size()));
  appendLittleEndian<uint32_t>(glb, 0x4E4F534A);  // "JSON"
  glb += json;
  if (has_bin) {
    appendLittleEndian<uint32_t>(glb, static_cast<uint32_t>(bin.size()));
    appendLittleEndian<uint32_t>(glb, 0x004E4942);  // "BIN\0"
    glb += bin;
  }
  return glb;
}

StatusOr<std::string> mapBytes(const PolygonMap& map, std::string_view format) {
  if (format == "flmap") return mapFileBytes(map, {});
  if (format == "ply") return plyBytes(map);
  if (format == "glb") return glbBytes(map);
  return invalidArgument("map format '" + std::string(format) + "' is not one of flmap, ply, glb");
}

Status exportPly(const PolygonMap& map, const std::string& path) {
  return writeFileAtomically(path, plyBytes(map));
}

}  // namespace flatland::mapping
