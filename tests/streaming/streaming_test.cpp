// Map streaming against the real mapper: the Draco codec round trip, and clients whose
// replicas, fed the deltas, equal the map cell by cell (within the quantisation step), resume
// from a version, and stay within their byte budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "mapping/polygon_map.h"
#include "protocol/geometry_codec.h"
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

TEST(GeometryCodecTest, PolygonsAndPointsRoundTripWithinTheQuantisationStep) {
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
  const protocol::CodecOptions options{kStep, 7};

  auto mesh = protocol::encodePolygonChunk({0, 0, 0}, 4, cells, options);
  ASSERT_TRUE(mesh.ok()) << mesh.status().toString();
  EXPECT_EQ(mesh->polygon_count(), 20u);
  std::printf("20 hexagons: %zu bytes of Draco (%.1f B per polygon)\n", mesh->draco().size(),
              static_cast<double>(mesh->draco().size()) / 20);
  auto decoded = protocol::decodeChunk(*mesh);
  ASSERT_TRUE(decoded.ok()) << decoded.status().toString();
  ASSERT_EQ(decoded->polygons.size(), 20u);
  ASSERT_EQ(decoded->cells.size(), 20u);
  for (size_t i = 0; i < cells.size(); ++i) {
    const auto& original = cells[i].polygons[0];
    const auto& got = decoded->polygons[i];  // decoded by id, ids ascending as built
    EXPECT_EQ(got.id, original.id);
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

TEST(GeometryCodecTest, BadGeometryAndCorruptChunksAreNamed) {
  const protocol::CodecOptions options{kStep, 7};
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
  truncated.set_draco(chunk->draco().substr(0, chunk->draco().size() / 2));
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
  v1::GeometryChunk short_mask = *chunk;
  short_mask.set_cell_mask("\x01");
  EXPECT_NE(protocol::decodeChunk(short_mask).status().message().find("1 bytes, not 8"),
            std::string::npos);
  v1::GeometryChunk stray_mask = *chunk;
  stray_mask.set_block_cells(3);
  stray_mask.set_cell_mask(std::string("\0\0\0\x80", 4));  // bit 31: outside a 3x3x3 block
  EXPECT_NE(protocol::decodeChunk(stray_mask).status().message().find("outside its block"),
            std::string::npos);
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

}  // namespace
}  // namespace flatland::streaming
