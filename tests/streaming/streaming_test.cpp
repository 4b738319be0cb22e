// Map streaming against the real mapper: the codecs' round trips, and clients whose
// replicas, fed the deltas, equal the map cell by cell (within the quantisation step), resume
// from a version, and stay within their byte budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "mapping/polygon_map.h"
#include "protocol/geometry_codec.h"
#include "protocol/lattice_point_code.h"
#include "protocol/lattice_polygon_code.h"
#include "protocol/map_replica.h"
#include "replica_compare.h"
#include "sensors/synthetic_source.h"
#include "stereo/stereo_matcher.h"
#include "streaming/map_streamer.h"
#include "test_data.h"

namespace flatland::streaming {
namespace {

constexpr double kStep = 0.01;  // streaming.position_quantisation_m
using flatland::testing::expectReplicaEqualsMap;
using flatland::testing::nearSome;

// Every chunk test runs with both the lattice codes and Draco.
class GeometryCodecTest : public ::testing::TestWithParam<protocol::PolygonCodec> {
 protected:
  protocol::CodecOptions options() const {
    const bool lattice = GetParam() == protocol::PolygonCodec::kLattice;
    return {kStep, 7, GetParam(),
            lattice ? protocol::PointCodec::kLattice : protocol::PointCodec::kDraco, 0.1};
  }
};
INSTANTIATE_TEST_SUITE_P(Codecs, GeometryCodecTest,
                         ::testing::Values(protocol::PolygonCodec::kLattice,
                                           protocol::PolygonCodec::kDraco),
                         [](const auto& info) {
                           return info.param == protocol::PolygonCodec::kLattice ? "Lattice"
                                                                                 : "Draco";
                         });

TEST_P(GeometryCodecTest, PolygonsAndPointsRoundTripWithinTheQuantisationStep) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> offset(0.f, 0.1f);
  std::vector<protocol::CellContent> cells;
  uint32_t next_id = 100;
  for (int c = 0; c < 20; ++c) {
    protocol::CellContent cell;
    cell.key = {c % 4, (c / 4) % 4, c / 16};  // all in block (0, 0, 0)
    const Eigen::Vector3f base = Eigen::Vector3f(cell.key.x, cell.key.y, cell.key.z) * 0.1f;
    protocol::WirePolygon polygon{next_id++, static_cast<Label>(1 + c % 5), {}};
    for (int k = 0; k < 6; ++k) {  // a tilted hexagon inside the cell
      const float angle = static_cast<float>(k) * 1.0472f;
      polygon.vertices_W.push_back(base + Eigen::Vector3f(0.05f + 0.04f * std::cos(angle),
                                                          0.05f + 0.04f * std::sin(angle),
                                                          0.03f + 0.01f * std::cos(angle)));
    }
    cell.polygons.push_back(polygon);
    for (int p = 0; p < 25; ++p) {
      cell.points.push_back({base + Eigen::Vector3f(offset(rng), offset(rng), offset(rng)),
                             {static_cast<uint8_t>(p * 10), 7, static_cast<uint8_t>(c)},
                             static_cast<Label>(1 + p % 5)});
    }
    cells.push_back(cell);
  }
  const protocol::CodecOptions options = this->options();

  auto mesh = protocol::encodePolygonChunk({0, 0, 0}, 4, cells, options);
  ASSERT_TRUE(mesh.ok()) << mesh.status().toString();
  EXPECT_EQ(mesh->polygon_count(), 20u);
  EXPECT_EQ(mesh->kind(), GetParam() == protocol::PolygonCodec::kLattice
                              ? v1::GeometryChunk::KIND_POLYGON_LATTICE
                              : v1::GeometryChunk::KIND_POLYGON_MESH);
  std::printf("20 hexagons: %zu bytes (%.1f B per polygon)\n", mesh->data().size(),
              static_cast<double>(mesh->data().size()) / 20);
  auto decoded = protocol::decodeChunk(*mesh);
  ASSERT_TRUE(decoded.ok()) << decoded.status().toString();
  ASSERT_EQ(decoded->polygons.size(), 20u);
  ASSERT_EQ(decoded->cells.size(), 20u);
  std::map<uint32_t, const protocol::WirePolygon*> by_id;
  for (const auto& p : decoded->polygons) by_id[p.id] = &p;
  for (size_t i = 0; i < cells.size(); ++i) {
    const auto& original = cells[i].polygons[0];
    ASSERT_TRUE(by_id.contains(original.id)) << original.id;
    const auto& got = *by_id.at(original.id);
    EXPECT_EQ(got.label, original.label);
    ASSERT_EQ(got.vertices_W.size(), original.vertices_W.size());
    for (const auto& v : original.vertices_W) EXPECT_TRUE(nearSome(v, got.vertices_W, kStep));
    EXPECT_EQ(decoded->cells[i], cells[i].key);
  }

  auto cloud = protocol::encodePointChunk({0, 0, 0}, 4, cells, options);
  ASSERT_TRUE(cloud.ok()) << cloud.status().toString();
  auto points = protocol::decodeChunk(*cloud);
  ASSERT_TRUE(points.ok()) << points.status().toString();
  ASSERT_EQ(points->points.size(), 500u);
  // Draco reorders points: match each original to a decoded point of the same colour.
  std::multimap<std::tuple<int, int, int, int>, Eigen::Vector3f> by_attributes;
  for (const auto& p : points->points)
    by_attributes.emplace(std::tuple{p.color.r, p.color.g, p.color.b, static_cast<int>(p.label)},
                          p.position_W);
  for (const auto& cell : cells) {
    for (const auto& p : cell.points) {
      const auto [begin, end] = by_attributes.equal_range(
          std::tuple{p.color.r, p.color.g, p.color.b, static_cast<int>(p.label)});
      EXPECT_TRUE(std::any_of(begin, end, [&](const auto& e) {
        return flatland::testing::withinHalfStep(e.second, p.position_W, kStep);
      })) << "point lost or moved by more than half a step";
    }
  }
}

TEST_P(GeometryCodecTest, BadGeometryAndCorruptChunksAreNamed) {
  const protocol::CodecOptions options = this->options();
  protocol::CellContent cell;
  cell.polygons.push_back({1, Label::kGround, {{0, 0, 0}, {0.1f, 0, 0}}});
  auto two_vertices = protocol::encodePolygonChunk({0, 0, 0}, 4, {&cell, 1}, options);
  ASSERT_FALSE(two_vertices.ok());
  EXPECT_NE(two_vertices.status().message().find("fewer than 3"), std::string::npos);
  cell.polygons[0].vertices_W.push_back({NAN, 0.1f, 0});
  EXPECT_NE(protocol::encodePolygonChunk({0, 0, 0}, 4, {&cell, 1}, options)
                .status()
                .message()
                .find("non-finite"),
            std::string::npos);

  cell.polygons[0].vertices_W.back() = {0, 0.1f, 0};
  auto chunk = protocol::encodePolygonChunk({0, 0, 0}, 4, {&cell, 1}, options);
  ASSERT_TRUE(chunk.ok());
  v1::GeometryChunk truncated = *chunk;
  truncated.set_data(chunk->data().substr(0, chunk->data().size() / 2));
  auto bad = protocol::decodeChunk(truncated);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(bad.status().message().find("polygon chunk"), std::string::npos);

  v1::GeometryChunk miscounted = *chunk;
  miscounted.set_polygon_count(5);
  EXPECT_NE(protocol::decodeChunk(miscounted).status().message().find("declares 5"),
            std::string::npos);
  v1::GeometryChunk as_points = *chunk;
  as_points.set_kind(v1::GeometryChunk::KIND_POINT_CLOUD);
  EXPECT_FALSE(protocol::decodeChunk(as_points).ok());
  v1::GeometryChunk big_block = *chunk;
  big_block.set_block_cells(9);
  EXPECT_NE(protocol::decodeChunk(big_block).status().message().find("block_cells 9"),
            std::string::npos);
  // Block keys whose cells overflow 32 bits, or whose last cell leaves the packable range.
  for (const int32_t block_x : {1 << 30, -(1 << 30), (CellKey::kMaxAbsCoordinate + 1) / 4}) {
    v1::GeometryChunk far_block = *chunk;
    far_block.mutable_block()->set_x(block_x);
    EXPECT_NE(protocol::decodeChunk(far_block).status().message().find("block is out of range"),
              std::string::npos)
        << block_x;
  }
  if (GetParam() == protocol::PolygonCodec::kDraco) {
    v1::GeometryChunk short_mask = *chunk;
    short_mask.set_cell_mask("\x01");
    EXPECT_NE(protocol::decodeChunk(short_mask).status().message().find("1 bytes, not 8"),
              std::string::npos);
    v1::GeometryChunk stray_mask = *chunk;
    stray_mask.set_block_cells(3);
    stray_mask.set_cell_mask(std::string("\0\0\0\x80", 4));  // bit 31: outside a 3x3x3 block
    EXPECT_NE(protocol::decodeChunk(stray_mask).status().message().find("outside its block"),
              std::string::npos);
  } else {  // the lattice code names its cells itself
    v1::GeometryChunk masked = *chunk;
    masked.set_cell_mask("\x01");
    EXPECT_NE(protocol::decodeChunk(masked).status().message().find("carries a cell mask"),
              std::string::npos);
    v1::GeometryChunk coarse = *chunk;  // its vertices would overflow float
    coarse.set_quantisation_m(5e37f);
    EXPECT_NE(protocol::decodeChunk(coarse).status().message().find("quantisation step of"),
              std::string::npos);
  }
  cell.key = {5, 0, 0};
  EXPECT_NE(protocol::encodePolygonChunk({0, 0, 0}, 4, {&cell, 1}, options)
                .status()
                .message()
                .find("outside the chunk's block"),
            std::string::npos);
  v1::GeometryChunk unknown_kind = *chunk;
  unknown_kind.set_kind(static_cast<v1::GeometryChunk::Kind>(9));
  EXPECT_NE(protocol::decodeChunk(unknown_kind).status().message().find("unknown kind"),
            std::string::npos);
}

TEST(LatticeCodeTest, FarCellsSlopesAndCoincidentVerticesRoundTrip) {
  // Negative keys far from the origin, a steep slope (normal axis x), a polygon with two
  // vertices on one lattice point and a huge one beyond the plane prediction's span.
  std::vector<protocol::CellContent> cells(3);
  cells[0].key = {-80001, 40000, -3};
  const Eigen::Vector3f a = Eigen::Vector3f(-80001, 40000, -3) * 0.1f;
  cells[0].polygons.push_back(
      {7,
       Label::kVertical,
       {a + Eigen::Vector3f(0.05f, 0, 0), a + Eigen::Vector3f(0.06f, 0.1f, 0),
        a + Eigen::Vector3f(0.061f, 0.1f, 0.1f),
        a + Eigen::Vector3f(0.0604f, 0.1f, 0.1f),  // same lattice point
        a + Eigen::Vector3f(0.05f, 0, 0.1f)}});
  cells[0].polygons.push_back(
      {3,
       Label::kStairs,
       {a + Eigen::Vector3f(0, 0, 0.02f), a + Eigen::Vector3f(0.1f, 0, 0.03f),
        a + Eigen::Vector3f(0.1f, 0.1f, 0.04f), a + Eigen::Vector3f(0, 0.1f, 0.03f)}});
  cells[1].key = {-80001, 40001, -3};  // named, no polygons
  cells[2].key = {-80004, 40002, -4};
  const Eigen::Vector3f b = Eigen::Vector3f(-80004, 40002, -4) * 0.1f;
  cells[2].polygons.push_back(
      {4000000000u,
       Label::kGround,
       {b, b + Eigen::Vector3f(60, 0, 0.01f), b + Eigen::Vector3f(60, 70, 0),
        b + Eigen::Vector3f(0, 70, 0.02f), b + Eigen::Vector3f(-1, 35, 0)}});
  const CellKey block = protocol::blockOf(cells[2].key, 4);
  ASSERT_EQ(protocol::blockOf(cells[0].key, 4), block);
  auto chunk = protocol::encodePolygonChunk(
      block, 4, cells,
      {kStep, 7, protocol::PolygonCodec::kLattice, protocol::PointCodec::kLattice, 0.1});
  ASSERT_TRUE(chunk.ok()) << chunk.status().toString();
  auto decoded = protocol::decodeChunk(*chunk);
  ASSERT_TRUE(decoded.ok()) << decoded.status().toString();
  ASSERT_EQ(decoded->cells.size(), 3u);
  std::map<uint32_t, const protocol::WirePolygon*> by_id;
  for (const auto& p : decoded->polygons) by_id[p.id] = &p;
  ASSERT_EQ(by_id.size(), 3u);
  for (const auto& cell : cells) {
    for (const auto& original : cell.polygons) {
      const auto* got = by_id.at(original.id);
      EXPECT_EQ(got->label, original.label);
      for (const auto& v : original.vertices_W) EXPECT_TRUE(nearSome(v, got->vertices_W, kStep));
      for (const auto& v : got->vertices_W) EXPECT_TRUE(nearSome(v, original.vertices_W, kStep));
    }
  }
  EXPECT_EQ(by_id.at(7)->vertices_W.size(), 4u);  // the coincident pair sent once

  // The code's own entry points check the block too.
  std::vector<protocol::CellContent> outside(1);
  outside[0].key = {9, 0, 0};
  EXPECT_NE(protocol::encodeLatticePolygons({0, 0, 0}, 8, outside, kStep, 10)
                .status()
                .message()
                .find("outside the chunk's block"),
            std::string::npos);
  EXPECT_EQ(
      protocol::decodeLatticePolygons(chunk->data(), {0, 0, 0}, 9, kStep, 10, 3).status().code(),
      StatusCode::kDataLoss);
}

TEST(LatticeCodeTest, EveryTruncationAndByteFlipIsRejectedOrDecodesWithoutCrashing) {
  std::vector<protocol::CellContent> cells(8);
  for (int c = 0; c < 8; ++c) {
    cells[c].key = {c % 2, (c / 2) % 2, c / 4};
    const Eigen::Vector3f base = Eigen::Vector3f(c % 2, (c / 2) % 2, c / 4) * 0.1f;
    cells[c].polygons.push_back(
        {static_cast<uint32_t>(10 + c),
         Label::kGround,
         {base, base + Eigen::Vector3f(0.08f, 0.01f, 0),
          base + Eigen::Vector3f(0.09f, 0.09f, 0.01f), base + Eigen::Vector3f(0, 0.07f, 0)}});
  }
  auto chunk = protocol::encodePolygonChunk({0, 0, 0}, 2, cells, {});
  ASSERT_TRUE(chunk.ok()) << chunk.status().toString();
  const std::string code = chunk->data();
  int rejected = 0;
  for (size_t length = 0; length < code.size(); ++length) {
    v1::GeometryChunk truncated = *chunk;
    truncated.set_data(code.substr(0, length));
    auto result = protocol::decodeChunk(truncated);
    ASSERT_FALSE(result.ok()) << "truncated to " << length << " of " << code.size() << " bytes";
    EXPECT_EQ(result.status().code(), StatusCode::kDataLoss);
    ++rejected;
  }
  std::mt19937 rng(11);
  for (int trial = 0; trial < 2000; ++trial) {
    v1::GeometryChunk flipped = *chunk;
    std::string bytes = code;
    bytes[rng() % bytes.size()] ^= static_cast<char>(1 + rng() % 255);
    flipped.set_data(bytes);
    auto result = protocol::decodeChunk(flipped);  // must not crash: DataLoss or polygons
    if (!result.ok()) {
      EXPECT_EQ(result.status().code(), StatusCode::kDataLoss);
      ++rejected;
    }
  }
  EXPECT_GT(rejected, static_cast<int>(code.size()));
}

TEST(LatticePointCodeTest, StraysSharedVoxelsAndFarCellsRoundTripAndDamageIsNamed) {
  std::mt19937 rng(17);
  std::vector<protocol::CellContent> cells(3);
  cells[0].key = {-80001, 40000, -3};
  cells[1].key = {-80002, 40001, -3};  // named, no points
  cells[2].key = {-80004, 40002, -4};
  for (const int c : {0, 2}) {
    const Eigen::Vector3f corner =
        Eigen::Vector3f(cells[c].key.x, cells[c].key.y, cells[c].key.z) * 0.1f;
    for (int i = 0; i < 5; ++i) {
      for (int j = 0; j < 5; ++j) {  // a tilted surface, one point per 2 cm voxel
        const Eigen::Vector3f p =
            corner + Eigen::Vector3f(0.02f * i + 0.01f, 0.02f * j + 0.01f, 0.04f + 0.005f * i);
        cells[c].points.push_back({p,
                                   {static_cast<uint8_t>(100 + 10 * i), static_cast<uint8_t>(j),
                                    static_cast<uint8_t>(rng() % 256)},
                                   Label::kVertical});
      }
    }
    // Two more in one voxel, one on the cell's far corner, two beyond the cell.
    cells[c].points.push_back(
        {corner + Eigen::Vector3f(0.011f, 0.01f, 0.04f), {1, 2, 3}, Label::kStairs});
    cells[c].points.push_back(
        {corner + Eigen::Vector3f(0.012f, 0.01f, 0.04f), {4, 5, 6}, Label::kStairs});
    cells[c].points.push_back(
        {corner + Eigen::Vector3f(0.1f, 0.1f, 0.1f), {255, 255, 255}, Label::kGround});
    cells[c].points.push_back(
        {corner + Eigen::Vector3f(-0.05f, 0.3f, 0.01f), {0, 0, 0}, Label::kUnknown});
    cells[c].points.push_back(
        {corner + Eigen::Vector3f(2.0f, -7.0f, 0.01f), {9, 250, 9}, Label::kLevel});
  }
  const CellKey block = protocol::blockOf(cells[2].key, 4);
  auto chunk = protocol::encodePointChunk(block, 4, cells, {});
  ASSERT_TRUE(chunk.ok()) << chunk.status().toString();
  EXPECT_EQ(chunk->kind(), v1::GeometryChunk::KIND_POINT_LATTICE);
  EXPECT_EQ(chunk->point_count(), 60u);
  std::printf("60 points: %zu bytes\n", chunk->data().size());
  auto decoded = protocol::decodeChunk(*chunk);
  ASSERT_TRUE(decoded.ok()) << decoded.status().toString();
  EXPECT_EQ(decoded->cells.size(), 3u);
  ASSERT_EQ(decoded->points.size(), 60u);
  std::vector<bool> matched(decoded->points.size(), false);
  for (const auto& cell : cells) {
    for (const auto& p : cell.points) {
      bool found = false;
      for (size_t i = 0; i < decoded->points.size() && !found; ++i) {
        const auto& q = decoded->points[i];
        found = !matched[i] && q.color == p.color && q.label == p.label &&
                flatland::testing::withinHalfStep(q.position_W, p.position_W, kStep);
        if (found) matched[i] = true;
      }
      EXPECT_TRUE(found) << "point " << p.position_W.transpose() << " lost or changed";
    }
  }

  const std::string code = chunk->data();
  for (size_t length = 0; length < code.size(); ++length) {
    v1::GeometryChunk truncated = *chunk;
    truncated.set_data(code.substr(0, length));
    auto result = protocol::decodeChunk(truncated);
    ASSERT_FALSE(result.ok()) << "truncated to " << length << " of " << code.size() << " bytes";
    EXPECT_NE(result.status().message().find("lattice point chunk"), std::string::npos);
  }
  for (int trial = 0; trial < 2000; ++trial) {
    v1::GeometryChunk flipped = *chunk;
    std::string bytes = code;
    bytes[rng() % bytes.size()] ^= static_cast<char>(1 + rng() % 255);
    flipped.set_data(bytes);
    auto result = protocol::decodeChunk(flipped);  // must not crash: DataLoss or points
    if (!result.ok()) {
      EXPECT_EQ(result.status().code(), StatusCode::kDataLoss);
    }
  }
  v1::GeometryChunk miscounted = *chunk;
  miscounted.set_point_count(61);
  EXPECT_NE(protocol::decodeChunk(miscounted).status().message().find("declares 61"),
            std::string::npos);
  v1::GeometryChunk fine_lattice = *chunk;
  fine_lattice.set_cell_steps(100);
  EXPECT_NE(protocol::decodeChunk(fine_lattice).status().message().find("cell_steps 100"),
            std::string::npos);

  // What the code cannot carry is refused before any byte is written.
  cells[0].points[0].position_W.x() = NAN;
  EXPECT_NE(protocol::encodePointChunk(block, 4, cells, {}).status().message().find("non-finite"),
            std::string::npos);
  protocol::CodecOptions millimetres;
  millimetres.position_quantisation_m = 0.001;  // 100 steps per 10 cm cell
  EXPECT_NE(protocol::encodePointChunk(block, 4, {&cells[2], 1}, millimetres)
                .status()
                .message()
                .find("cell_steps"),
            std::string::npos);
}

// The browser decodes the lattice codes with web/src/lattice_decode.js and
// lattice_point_decode.js: web/test/lattice.test.js decodes the chunks of
// web/test/fixtures/lattice_chunks.json and checks them against the polygons and points stored
// beside them. This test checks the stored codes are what the encoders write for those today;
// FLATLAND_UPDATE_FIXTURES=1 makes new geometry and rewrites the file.
// Surfel-like points in the cell (a tilted surface, one point in most 2 cm voxels, smooth
// colours with noise), now and then two in a voxel or one beyond the cell.
nlohmann::json fixturePoints(std::mt19937& rng, const CellKey& key) {
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  const Eigen::Vector3f corner = Eigen::Vector3f(key.x, key.y, key.z) * 0.1f;
  const int axis = static_cast<int>(rng() % 3);
  const float height = 0.02f + 0.06f * unit(rng), tilt = 0.3f * (unit(rng) - 0.5f);
  const int label = 1 + static_cast<int>(rng() % 6);
  const int base = static_cast<int>(rng() % 200);
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      if (unit(rng) < 0.25f) continue;
      for (int copies = unit(rng) < 0.1f ? 2 : 1; copies > 0; --copies) {
        Eigen::Vector3f p;
        p[(axis + 1) % 3] = 0.02f * static_cast<float>(i) + 0.02f * unit(rng);
        p[(axis + 2) % 3] = 0.02f * static_cast<float>(j) + 0.02f * unit(rng);
        p[axis] = height + tilt * p[(axis + 1) % 3] + 0.004f * (unit(rng) - 0.5f);
        if (unit(rng) < 0.03f) p[axis] += 0.25f;
        p += corner;
        const int shade = base + 5 * i + static_cast<int>(rng() % 9);
        out.push_back({{"position", {p.x(), p.y(), p.z()}},
                       {"rgb", {shade, shade / 2, 255 - shade}},
                       {"label", unit(rng) < 0.05f ? 0 : label}});
      }
    }
  }
  return out;
}

nlohmann::json fixturePolygons(std::mt19937& rng, const CellKey& block, int n, int cells) {
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  nlohmann::json out = nlohmann::json::array();
  uint32_t id = 1000 + rng() % 5000;
  std::set<uint32_t> used_ids;
  CellKey key;
  int axis = 2;
  for (int c = 0; c < cells; ++c) {
    // Half the cells follow the one before along x (a surface across cells, whose planes
    // predict each other), the others anywhere in the block.
    if (c == 0 || rng() % 2 == 0 || key.x + 1 >= (block.x + 1) * n)
      key = {block.x * n + static_cast<int>(rng() % n), block.y * n + static_cast<int>(rng() % n),
             block.z * n + static_cast<int>(rng() % n)};
    else
      key = key.offset(1, 0, 0);
    if (std::any_of(out.begin(), out.end(), [&](const auto& cell) {
          return cell["key"] == nlohmann::json::array({key.x, key.y, key.z});
        }))
      continue;
    nlohmann::json polygons = nlohmann::json::array();
    for (int p = 0; p < 1 + static_cast<int>(rng() % 2); ++p) {
      if (rng() % 2 == 0) axis = static_cast<int>(rng() % 3);  // the normal's axis
      const float size = (rng() % 10 == 0) ? 30.f : 0.1f;      // now and then far beyond the cell
      const Eigen::Vector3f corner = Eigen::Vector3f(key.x, key.y, key.z) * 0.1f;
      const float tilt_u = 0.4f * (unit(rng) - 0.5f), tilt_v = 0.4f * (unit(rng) - 0.5f);
      const float height = 0.1f * unit(rng);
      const int vertices = 3 + static_cast<int>(rng() % 6);
      nlohmann::json vs = nlohmann::json::array();
      for (int k = 0; k < vertices; ++k) {  // an ellipse-like convex outline around the cell
        const float angle = 6.2831853f * static_cast<float>(k) / static_cast<float>(vertices);
        const float u = size * (0.5f + 0.55f * std::cos(angle)),
                    v = size * (0.5f + 0.55f * std::sin(angle));
        Eigen::Vector3f p3;
        p3[(axis + 1) % 3] = u;
        p3[(axis + 2) % 3] = v;
        p3[axis] = height + tilt_u * u + tilt_v * v;
        p3 += corner;
        vs.push_back({p3.x(), p3.y(), p3.z()});
      }
      // Half the ids continue an earlier one closely (as a keyframe's new polygons do), half
      // jump.
      id += rng() % 2 == 0 ? 1 + rng() % 3 : static_cast<uint32_t>(rng() % 700) - 300;
      while (!used_ids.insert(id).second) ++id;  // ids are unique in a map
      polygons.push_back({{"id", id}, {"label", 1 + rng() % 6}, {"vertices", vs}});
    }
    out.push_back({{"key", {key.x, key.y, key.z}},
                   {"polygons", polygons},
                   {"points", fixturePoints(rng, key)}});
  }
  return out;
}

std::string hex(const std::string& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (unsigned char b : bytes) {
    out += digits[b >> 4];
    out += digits[b & 15];
  }
  return out;
}

TEST(LatticeCodeTest, BrowserFixtureHoldsWhatTheEncoderWrites) {
  const std::string path = flatland::testing::sourcePath("web/test/fixtures/lattice_chunks.json");
  const bool update = std::getenv("FLATLAND_UPDATE_FIXTURES") != nullptr;
  nlohmann::json fixture;
  if (update) {
    std::mt19937 rng(5);
    for (const auto& [block, n, cells] : {std::tuple{CellKey{0, 0, 0}, 8, 40},
                                          {CellKey{-3, 2, -1}, 4, 12},
                                          {CellKey{7, -5, 0}, 2, 6}})
      fixture["chunks"].push_back({{"block", {block.x, block.y, block.z}},
                                   {"block_cells", n},
                                   {"cells", fixturePolygons(rng, block, n, cells)}});
  } else {
    std::ifstream in(path);
    ASSERT_TRUE(in) << path;
    fixture = nlohmann::json::parse(in);
  }
  ASSERT_EQ(fixture["chunks"].size(), 3u);
  for (auto& stored : fixture["chunks"]) {
    std::vector<protocol::CellContent> cells;
    for (const auto& cell : stored["cells"]) {
      protocol::CellContent content;
      content.key = {cell["key"][0], cell["key"][1], cell["key"][2]};
      for (const auto& polygon : cell["polygons"]) {
        protocol::WirePolygon wire{
            polygon["id"], static_cast<Label>(polygon["label"].get<int>()), {}};
        for (const auto& v : polygon["vertices"]) wire.vertices_W.emplace_back(v[0], v[1], v[2]);
        content.polygons.push_back(std::move(wire));
      }
      for (const auto& point : cell["points"]) {
        const auto& p = point["position"];
        const auto& rgb = point["rgb"];
        content.points.push_back(
            {Eigen::Vector3f(p[0], p[1], p[2]),
             {rgb[0].get<uint8_t>(), rgb[1].get<uint8_t>(), rgb[2].get<uint8_t>()},
             static_cast<Label>(point["label"].get<int>())});
      }
      cells.push_back(std::move(content));
    }
    const CellKey block{stored["block"][0], stored["block"][1], stored["block"][2]};
    auto chunk = protocol::encodePolygonChunk(block, stored["block_cells"], cells, {});
    ASSERT_TRUE(chunk.ok()) << chunk.status().toString();
    ASSERT_TRUE(protocol::decodeChunk(*chunk).ok());
    auto points = protocol::encodePointChunk(block, stored["block_cells"], cells, {});
    ASSERT_TRUE(points.ok()) << points.status().toString();
    ASSERT_TRUE(protocol::decodeChunk(*points).ok());
    if (update) {
      stored["data_hex"] = hex(chunk->data());
      stored["quantisation_m"] = chunk->quantisation_m();
      stored["cell_steps"] = chunk->cell_steps();
      stored["polygon_count"] = chunk->polygon_count();
      stored["point_data_hex"] = hex(points->data());
      stored["point_count"] = points->point_count();
    }
    EXPECT_EQ(hex(chunk->data()), stored["data_hex"].get<std::string>())
        << "the lattice polygon code changed: update web/src/lattice_decode.js to match, then "
           "rerun with FLATLAND_UPDATE_FIXTURES=1";
    EXPECT_EQ(hex(points->data()), stored["point_data_hex"].get<std::string>())
        << "the lattice point code changed: update web/src/lattice_point_decode.js to match, "
           "then rerun with FLATLAND_UPDATE_FIXTURES=1";
  }
  if (update) std::ofstream(path) << fixture.dump() << "\n";
}

// two_level mapped with true poses; after every keyframe the mapper's changed cells go to the
// streamer, as the pipeline's mapper thread does.
struct MappedStream {
  mapping::PolygonMap map{mapping::MappingConfig{}};
  MapStreamer streamer{
      StreamingConfig{}, mapping::MappingConfig{}.cell_size_m, {Label::kGround, Label::kLevel}};

  // Integrates keyframes [first, last) of the walk (every 4th frame), publishing each.
  void integrate(int first, int last) {
    static auto source = sensors::SyntheticSource::open(
        flatland::testing::sourcePath("config/worlds/two_level.yaml"),
        sensors::SyntheticNoiseConfig{}, 0);
    FLATLAND_CHECK(source.ok(), source.status().toString());
    sensors::Frame frame;
    for (int k = first; k < last; ++k) {
      (*source)->seek(4 * k);
      if (!(*source)->next(frame).value()) return;
      const sensors::PointCloud cloud =
          stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
      const uint64_t before = map.version();
      map.integrate({static_cast<uint64_t>(frame.index), *frame.T_W_C_true, cloud.points_C,
                     cloud.colors, cloud.width});
      streamer.publish(map.version(), changedCells(map, before));
    }
  }
};

// Sends everything pending to `replica` (unlimited budget); returns the bytes of the deltas.
size_t drain(ClientStream& client, protocol::MapReplica& replica, std::set<CellKey>* blocks_sent) {
  size_t bytes = 0;
  for (;;) {
    auto delta = client.next(Clock::now(), {});
    EXPECT_TRUE(delta.ok()) << delta.status().toString();
    if (!delta.ok() || !delta->has_value()) return bytes;
    bytes += (*delta)->ByteSizeLong();
    for (const auto& chunk : (*delta)->chunks())
      if (blocks_sent)
        blocks_sent->insert({chunk.block().x(), chunk.block().y(), chunk.block().z()});
    const Status applied = replica.apply(**delta);
    EXPECT_TRUE(applied.ok()) << applied.toString();
  }
}

TEST(MapStreamerTest, ReplicaEqualsTheMapCellByCellAndResumesFromAVersion) {
  MappedStream mapped;
  protocol::MapReplica replica, resumed;
  ClientStream client(mapped.streamer, v1::VIEW_MODE_SCHEMATIC, 0, 0, 1 << 20, Clock::now());
  size_t snapshot_bytes = 0;
  for (int k = 0; k < 40; k += 10) {
    mapped.integrate(k, k + 10);
    snapshot_bytes = drain(client, replica, nullptr);
    ASSERT_TRUE(replica.complete());
    EXPECT_EQ(replica.version(), mapped.map.version());
  }
  expectReplicaEqualsMap(replica, mapped.map, kStep);
  const uint64_t resume_version = replica.version();
  resumed = replica;

  mapped.integrate(40, 60);
  ClientStream full(mapped.streamer, v1::VIEW_MODE_SCHEMATIC, 0, 0, 1 << 20, Clock::now());
  protocol::MapReplica from_scratch;
  snapshot_bytes = drain(full, from_scratch, nullptr);
  expectReplicaEqualsMap(from_scratch, mapped.map, kStep);

  // Resuming sends only the blocks changed after resume_version.
  std::set<CellKey> changed_blocks;
  for (const CellKey& key : mapped.map.changedSince(resume_version))
    changed_blocks.insert(mapped.streamer.blockOf(key));
  ClientStream resuming(mapped.streamer, v1::VIEW_MODE_SCHEMATIC, 0, resume_version, 1 << 20,
                        Clock::now());
  std::set<CellKey> sent;
  const size_t resume_bytes = drain(resuming, resumed, &sent);
  for (const CellKey& block : sent) EXPECT_TRUE(changed_blocks.count(block));
  expectReplicaEqualsMap(resumed, mapped.map, kStep);
  std::printf("full snapshot %zu bytes (%zu polygons), resume from version %lu: %zu bytes\n",
              snapshot_bytes, mapped.map.polygonCount(), resume_version, resume_bytes);
  EXPECT_LT(resume_bytes, snapshot_bytes);
}

TEST(MapStreamerTest, HybridModeSendsPolygonsOfTheLabelsAndPointsOfTheRest) {
  MappedStream mapped;
  mapped.integrate(0, 30);
  ClientStream client(mapped.streamer, v1::VIEW_MODE_HYBRID, 0, 0, 1 << 20, Clock::now());
  protocol::MapReplica replica;
  drain(client, replica, nullptr);
  size_t polygons = 0, points = 0;
  for (const auto& [key, cell] : mapped.map.cells()) {
    const auto content =
        cellContent(key, cell, v1::VIEW_MODE_HYBRID, {Label::kGround, Label::kLevel});
    polygons += content.polygons.size();
    points += content.points.size();
  }
  ASSERT_GT(polygons, 100u);
  ASSERT_GT(points, 1000u);
  EXPECT_EQ(replica.polygons().size(), polygons);
  EXPECT_EQ(replica.points().size(), points);
  for (const auto* polygon : replica.polygons())
    EXPECT_TRUE(polygon->label == Label::kGround || polygon->label == Label::kLevel);
  std::set<Label> point_labels;
  for (const auto* point : replica.points()) point_labels.insert(point->label);
  EXPECT_TRUE(point_labels.count(Label::kVertical)) << "walls travel as points";
}

// A hand-made 0.1 m cell: a square polygon of each label (3 cm apart in height, the first
// best supported) and `surfels` points.
std::shared_ptr<const mapping::MapCell> handCell(const CellKey& key,
                                                 const std::vector<Label>& labels, int surfels,
                                                 uint64_t version, uint64_t& next_id) {
  auto cell = std::make_shared<mapping::MapCell>();
  const Eigen::Vector3d corner = key.center(0.1) - Eigen::Vector3d::Constant(0.05);
  for (size_t i = 0; i < labels.size(); ++i) {
    const double z = corner.z() + 0.02 + 0.03 * static_cast<double>(i);
    const std::vector<Eigen::Vector3d> square = {{corner.x() + 0.01, corner.y() + 0.01, z},
                                                 {corner.x() + 0.09, corner.y() + 0.01, z},
                                                 {corner.x() + 0.09, corner.y() + 0.09, z},
                                                 {corner.x() + 0.01, corner.y() + 0.09, z}};
    cell->polygons.push_back({next_id++,
                              *ConvexPolygon::fromPoints(
                                  Plane::throughPoint(Eigen::Vector3d::UnitZ(), square[0]), square),
                              100 - static_cast<int64_t>(i), labels[i], version, 0});
  }
  for (int k = 0; k < surfels; ++k) {
    mapping::Surfel surfel;
    surfel.position_W =
        (corner + Eigen::Vector3d(0.015 + 0.02 * (k % 4), 0.015 + 0.02 * (k / 4 % 4), 0.05))
            .cast<float>();
    surfel.color = {100, 150, 200};
    surfel.count = 1;
    cell->surfels.push_back(surfel);
  }
  cell->version = version;
  return cell;
}

TEST(MapStreamerTest, ViewModesShareChunksAndEachShowsItsOwnContent) {
  const std::vector<Label> walkable = {Label::kGround, Label::kLevel};
  MapStreamer streamer(StreamingConfig{}, 0.1, walkable);
  uint64_t id = 1;
  // One block: a ground cell, a wall, a cell with a ground and a wall polygon, one with points
  // only and one with a polygon only.
  const CellKey ground{0, 0, 0}, wall{1, 0, 0}, mixed{2, 0, 0}, bare{3, 0, 0}, flat{4, 0, 0};
  std::map<CellKey, std::shared_ptr<const mapping::MapCell>> cells = {
      {ground, handCell(ground, {Label::kGround}, 8, 1, id)},
      {wall, handCell(wall, {Label::kVertical}, 8, 1, id)},
      {mixed, handCell(mixed, {Label::kGround, Label::kVertical}, 8, 1, id)},
      {bare, handCell(bare, {}, 8, 1, id)},
      {flat, handCell(flat, {Label::kLevel}, 0, 1, id)}};
  auto publish = [&](uint64_t version) {
    streamer.publish(version, std::vector<CellChange>(cells.begin(), cells.end()));
  };
  publish(1);
  const std::array<v1::ViewMode, 3> modes = {v1::VIEW_MODE_SCHEMATIC, v1::VIEW_MODE_HYBRID,
                                             v1::VIEW_MODE_ACTUAL};
  std::vector<std::unique_ptr<ClientStream>> clients;
  for (const v1::ViewMode mode : modes)
    clients.push_back(std::make_unique<ClientStream>(streamer, mode, 0, 0, 1 << 20, Clock::now()));
  std::array<protocol::MapReplica, 3> replicas;
  // Each replica holds exactly what its mode shows of every cell: no cell twice, none stale.
  auto expectExact = [&](const std::string& when) {
    for (size_t m = 0; m < modes.size(); ++m) {
      drain(*clients[m], replicas[m], nullptr);
      size_t polygons = 0, points = 0, shown = 0;
      for (const auto& [key, cell] : cells) {
        if (!cell) continue;
        const protocol::CellContent content = cellContent(key, *cell, modes[m], walkable);
        polygons += content.polygons.size();
        points += content.points.size();
        shown += content.polygons.empty() && content.points.empty() ? 0 : 1;
      }
      EXPECT_EQ(replicas[m].polygons().size(), polygons) << when << ", view mode " << modes[m];
      EXPECT_EQ(replicas[m].points().size(), points) << when << ", view mode " << modes[m];
      EXPECT_EQ(replicas[m].cellCount(), shown) << when << ", view mode " << modes[m];
    }
  };
  expectExact("first version");
  // Hybrid: the polygon-label cells' chunk is schematic's, the point cells' chunk actual's,
  // and the mixed cell (its ground polygon only) a chunk of its own.
  auto chunksOf = [&](v1::ViewMode mode) {
    auto block = streamer.block(streamer.blockOf(ground), mode);
    EXPECT_TRUE(block.ok()) << block.status().toString();
    return block.ok() ? (*block)->chunks : decltype((*block)->chunks){};
  };
  const auto schematic = chunksOf(v1::VIEW_MODE_SCHEMATIC), hybrid = chunksOf(v1::VIEW_MODE_HYBRID),
             actual = chunksOf(v1::VIEW_MODE_ACTUAL);
  auto shared = [](const auto& a, const auto& b) {
    return std::count_if(a.begin(), a.end(), [&](const auto& chunk) {
      return std::find(b.begin(), b.end(), chunk) != b.end();
    });
  };
  EXPECT_EQ(hybrid.size(), 3u);
  EXPECT_EQ(shared(hybrid, schematic), 1);
  EXPECT_EQ(shared(hybrid, actual), 1);
  EXPECT_EQ(shared(schematic, actual), 0);

  // The mixed cell loses its wall polygon, the wall becomes ground, the bare cell empties.
  cells[mixed] = handCell(mixed, {Label::kGround}, 8, 2, id);
  cells[wall] = handCell(wall, {Label::kGround}, 8, 2, id);
  cells[bare] = nullptr;
  publish(2);
  expectExact("second version");
  EXPECT_EQ(chunksOf(v1::VIEW_MODE_HYBRID).size(), 1u) << "every cell left shows polygons";
}

TEST(MapStreamerTest, ByteBudgetIsHonouredWithinTenPercentAndNearestBlocksComeFirst) {
  MappedStream mapped;
  mapped.integrate(0, 60);
  ClientStream unlimited(mapped.streamer, v1::VIEW_MODE_HYBRID, 0, 0, 1 << 20, Clock::now());
  protocol::MapReplica all;
  const size_t total = drain(unlimited, all, nullptr);
  // A budget that needs about 20 s for the whole map, measured over 10 s of simulated time.
  const uint64_t budget = total / 20;
  const Eigen::Vector3d robot_W(1.0, 0.5, 0.0);
  const Clock::time_point start = Clock::now();
  ClientStream client(mapped.streamer, v1::VIEW_MODE_HYBRID, budget, 0, 1 << 20, start);
  protocol::MapReplica replica;
  size_t sent = 0;
  double first_distance = -1, last_distance = 0;
  for (int tick = 0; tick < 1000; ++tick) {  // 10 s at 100 Hz
    const Clock::time_point now = start + std::chrono::milliseconds(10 * tick);
    auto delta = client.next(now, {robot_W});
    ASSERT_TRUE(delta.ok());
    if (!delta->has_value()) continue;
    const size_t bytes = (*delta)->ByteSizeLong();
    client.onSent(bytes, now);
    sent += bytes;
    ASSERT_TRUE(replica.apply(**delta).ok());
    for (const auto& chunk : (*delta)->chunks()) {
      const CellKey block{chunk.block().x(), chunk.block().y(), chunk.block().z()};
      const double d = (mapped.streamer.blockCenterW(block) - robot_W).norm();
      if (first_distance < 0) first_distance = d;
      last_distance = d;
    }
  }
  const double rate = static_cast<double>(sent) / 10.0;
  std::printf("budget %lu B/s: sent %.0f B/s over 10 s (map %zu bytes)\n", budget, rate, total);
  EXPECT_LE(rate, 1.1 * static_cast<double>(budget));
  EXPECT_GE(rate, 0.9 * static_cast<double>(budget));
  EXPECT_FALSE(replica.complete());
  EXPECT_LT(first_distance, last_distance) << "the nearest blocks first";
  EXPECT_LT(first_distance, 0.6);
}

// Poses, stats and broadcast plans that would take a budgeted client's whole budget get at
// most ClientStream::kExtrasShare of it while map blocks are pending, so the map keeps coming
// (simulated time; the session sends an extra whenever extrasWithinBudget allows).
TEST(MapStreamerTest, OtherMessagesLeaveTheMapItsShareOfALowBudget) {
  MappedStream mapped;
  mapped.integrate(0, 60);
  const uint64_t budget = 4500;
  const Clock::time_point start = Clock::now();
  ClientStream client(mapped.streamer, v1::VIEW_MODE_HYBRID, budget, 0, 1 << 20, start);
  constexpr size_t kExtraBytes = 300;  // a plan or a robot state
  size_t map_bytes = 0, extra_bytes = 0;
  for (int tick = 0; tick < 1000; ++tick) {  // 10 s at 100 Hz
    const Clock::time_point now = start + std::chrono::milliseconds(10 * tick);
    // Extras first, as the session's tick sends them, each time they may go.
    while (client.extrasWithinBudget(now)) {
      client.onExtraSent(kExtraBytes, now);
      client.onSent(kExtraBytes, now);
      extra_bytes += kExtraBytes;
    }
    auto delta = client.next(now, {});
    ASSERT_TRUE(delta.ok());
    if (!delta->has_value()) continue;
    const size_t bytes = (*delta)->ByteSizeLong();
    client.onSent(bytes, now);
    map_bytes += bytes;
  }
  const double map_rate = map_bytes / 10.0, extra_rate = extra_bytes / 10.0;
  std::printf("budget %lu B/s: map %.0f B/s, other messages %.0f B/s\n", budget, map_rate,
              extra_rate);
  EXPECT_LE(extra_rate, 1.1 * ClientStream::kExtrasShare * budget);
  EXPECT_GE(map_rate, 0.8 * (1 - ClientStream::kExtrasShare) * budget);
  EXPECT_LE(map_rate + extra_rate, 1.1 * budget);
}

}  // namespace
}  // namespace flatland::streaming
