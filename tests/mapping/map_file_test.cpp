#include "mapping/map_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

namespace flatland::mapping {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  return fs::temp_directory_path() / ("flatland_" + name + "_" + std::to_string(::getpid()));
}

PolygonMap sampleMap() {
  MappingConfig config;
  config.max_range_m = 100;
  PolygonMap map(config);
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0, 0.002);
  std::vector<Eigen::Vector3f> points;
  std::vector<Rgb8> colors;
  for (double x = 0.005; x < 1; x += 0.01) {
    for (double y = 0.005; y < 0.6; y += 0.01) {
      points.emplace_back(x, y, 0.005 + g(rng));         // floor
      points.emplace_back(x, 0.85 + g(rng), 0.005 + y);  // wall at y = 0.85
      colors.push_back({10, 20, 30});
      colors.push_back({200, 100, 50});
    }
  }
  map.integrate(Keyframe{7, Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.5, 0.3, 1.0)),
                         points, colors, 0});
  return map;
}

TEST(MapFileTest, SaveLoadRoundTrip) {
  const PolygonMap map = sampleMap();
  ASSERT_GT(map.polygonCount(), 50u);
  const fs::path path = scratch("roundtrip") += ".flmap";
  ASSERT_TRUE(saveMap(map, path.string()).ok());
  EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
  const auto loaded = loadMap(path.string(), map.config());
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->version(), map.version());
  EXPECT_EQ(loaded->polygonCount(), map.polygonCount());
  EXPECT_EQ(loaded->surfelCount(), map.surfelCount());
  for (const auto& [key, cell] : map.cells()) {
    const MapCell* other = loaded->cell(key);
    ASSERT_NE(other, nullptr);
    EXPECT_EQ(other->version, cell.version);
    ASSERT_EQ(other->polygons.size(), cell.polygons.size());
    for (size_t i = 0; i < cell.polygons.size(); ++i) {
      const MapPolygon& a = cell.polygons[i];
      const MapPolygon& b = other->polygons[i];
      EXPECT_EQ(a.id, b.id);
      EXPECT_EQ(a.label, b.label);
      EXPECT_EQ(a.support, b.support);
      EXPECT_EQ(a.keyframe_id, b.keyframe_id);
      EXPECT_NEAR(a.polygon.area(), b.polygon.area(), 1e-12);
      EXPECT_TRUE(a.polygon.centroid().isApprox(b.polygon.centroid(), 1e-12));
    }
    ASSERT_EQ(other->surfels.size(), cell.surfels.size());
    if (!cell.surfels.empty()) {
      EXPECT_TRUE(other->surfels[0].position_W.isApprox(cell.surfels[0].position_W));
      EXPECT_EQ(other->surfels[0].count, cell.surfels[0].count);
      EXPECT_EQ(other->surfels[0].keyframe_id, 7u);  // the anchor for loop closure
    }
  }
  EXPECT_EQ(loaded->changedSince(0).size(), map.changedSince(0).size());
  fs::remove(path);
}

TEST(MapFileTest, CorruptFilesAreNamedAndRejected) {
  const PolygonMap map = sampleMap();
  const fs::path path = scratch("corrupt") += ".flmap";
  ASSERT_TRUE(saveMap(map, path.string()).ok());
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto write = [&](const std::string& content) {
    std::ofstream(path, std::ios::binary) << content;
  };
  auto expect = [&](StatusCode code, const std::string& words) {
    const auto loaded = loadMap(path.string(), map.config());
    ASSERT_FALSE(loaded.ok());
    EXPECT_EQ(loaded.status().code(), code) << loaded.status();
    EXPECT_NE(loaded.status().message().find(path.string()), std::string::npos);
    EXPECT_NE(loaded.status().message().find(words), std::string::npos) << loaded.status();
  };
  write(bytes.substr(0, bytes.size() / 2));
  expect(StatusCode::kDataLoss, "truncated");
  // A body length of 2^64 - 1 with 3 bytes after the header: header + length + 4 wraps
  // around to the file's size (found by fuzz_flmap).
  write(bytes.substr(0, 12) + std::string(8, '\xff') + std::string(3, '\0'));
  expect(StatusCode::kDataLoss, "truncated");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  write(flipped);
  expect(StatusCode::kDataLoss, "checksum");
  write("PLY is not a map\n");
  expect(StatusCode::kDataLoss, "bad magic");
  std::string future = bytes;
  future[8] = 9;  // format version 9
  write(future);
  expect(StatusCode::kInvalidArgument, "format version 9");
  write(bytes);
  MappingConfig other = map.config();
  other.cell_size_m = 0.05;
  EXPECT_EQ(loadMap(path.string(), other).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(loadMap("/nonexistent/map.flmap", map.config()).status().code(), StatusCode::kNotFound);
  fs::remove(path);
}

TEST(MapFileTest, PlyExportHasLabelledFaces) {
  const PolygonMap map = sampleMap();
  const fs::path path = scratch("export") += ".ply";
  ASSERT_TRUE(exportPly(map, path.string()).ok());
  std::ifstream in(path, std::ios::binary);
  std::string line;
  size_t vertices = 0, faces = 0;
  bool has_label = false;
  while (std::getline(in, line) && line != "end_header") {
    if (line.rfind("element vertex ", 0) == 0) vertices = std::stoul(line.substr(15));
    if (line.rfind("element face ", 0) == 0) faces = std::stoul(line.substr(13));
    has_label = has_label || line == "property uchar label";
  }
  EXPECT_TRUE(has_label);
  EXPECT_EQ(faces, map.polygonCount());
  // Binary body: 16 bytes a vertex; per face 1 count byte and 4 bytes an index.
  const auto header_end = static_cast<size_t>(in.tellg());
  EXPECT_EQ(fs::file_size(path), header_end + 16 * vertices + faces + 4 * vertices);
  // The first vertex carries a valid label (1..6).
  char vertex[16];
  in.read(vertex, 16);
  EXPECT_GE(vertex[15], 1);
  EXPECT_LE(vertex[15], 6);
  fs::remove(path);
}

// glTF 2.0 binary as three.js and Blender read it: header, a JSON chunk whose accessors count
// the polygons' fan triangles, and a BIN chunk holding them.
TEST(MapFileTest, GlbExportIsAValidGltfMesh) {
  const PolygonMap map = sampleMap();
  auto glb = mapBytes(map, "glb");
  ASSERT_TRUE(glb.ok()) << glb.status().toString();
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    std::memcpy(&v, glb->data() + at, 4);
    return v;
  };
  ASSERT_GE(glb->size(), 20u);
  EXPECT_EQ(glb->substr(0, 4), "glTF");
  EXPECT_EQ(u32(4), 2u);
  EXPECT_EQ(u32(8), glb->size());
  const uint32_t json_bytes = u32(12);
  EXPECT_EQ(u32(16), 0x4E4F534Au);
  const auto json = nlohmann::json::parse(glb->substr(20, json_bytes));
  size_t vertices = 0, triangles = 0;
  for (const auto& [key, cell] : map.cells()) {
    for (const auto& p : cell.polygons) {
      vertices += p.polygon.vertices3d().size();
      triangles += p.polygon.vertices3d().size() - 2;
    }
  }
  EXPECT_EQ(json["accessors"][0]["count"].get<size_t>(), vertices);
  EXPECT_EQ(json["accessors"][2]["count"].get<size_t>(), 3 * triangles);
  const size_t bin_at = 20 + json_bytes;
  EXPECT_EQ(u32(bin_at), json["buffers"][0]["byteLength"].get<uint32_t>());
  EXPECT_EQ(glb->size(), bin_at + 8 + u32(bin_at));
  EXPECT_FALSE(mapBytes(map, "obj").ok());
}

}  // namespace
}  // namespace flatland::mapping
