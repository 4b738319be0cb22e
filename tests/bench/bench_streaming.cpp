// Streaming on the wire, side by side with its peers, on maps built by the real mapper
// (two_level and 7-Scenes dev, true poses): bytes per polygon of the lattice and Draco chunks
// at 1 cm against raw float protobuf, Draco with default settings and zstd, and per point of
// the Draco point chunks; the
// initial map in bytes; bytes per keyframe while mapping; and teleop-command-to-plan latency
// over a real WebSocket against REST.
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "app/planner_service.h"
#include "app/terrain_snapshot.h"
#include "flatland/client/client.h"
#include "http_test_client.h"
#include "mapping/polygon_map.h"
#include "odometry/floor_alignment.h"
#include "sensors/frame_source.h"
#include "service/http_server.h"
#include "stereo/stereo_matcher.h"
#include "streaming/map_streamer.h"
#include "test_data.h"

namespace flatland {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

struct Mapped {
  std::unique_ptr<mapping::PolygonMap> map;
  std::vector<size_t> delta_bytes;  // hybrid deltas after each keyframe (unlimited budget)
  double keyframe_rate_hz = 0;
};

// Integrates every `stride`-th frame of `uri` with its true pose, streaming each keyframe's
// changes to a hybrid client.
Mapped mapSource(const std::string& uri, int stride, double frame_rate_hz) {
  Mapped out;
  out.map = std::make_unique<mapping::PolygonMap>(mapping::MappingConfig{});
  sensors::SourceConfig config;
  config.uri = uri;
  config.worlds_dir = flatland::testing::sourcePath("config/worlds");
  auto source = sensors::openSource(config, sensors::SyntheticNoiseConfig{});
  if (!source.ok()) {
    std::printf("skipping %s: %s\n", uri.c_str(), source.status().message().c_str());
    return out;
  }
  streaming::MapStreamer streamer(streaming::StreamingConfig{}, 0.1,
                                  {Label::kGround, Label::kLevel});
  streaming::ClientStream client(streamer, v1::VIEW_MODE_HYBRID, 0, 0, 1 << 20, Clock::now());
  sensors::Frame frame;
  bool levelled = false;  // 7-Scenes' ground truth, as the server levels it
  std::optional<Pose> T_W_G;
  for (int64_t k = 0; (*source)->next(frame).value(); ++k) {
    if (k % stride != 0 || !frame.T_W_C_true) continue;
    const sensors::PointCloud cloud =
        stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
    if (!levelled) {
      T_W_G = odometry::levelGroundTruth((*source)->info().gravity_W, cloud.points_C,
                                         *frame.T_W_C_true);
      levelled = true;
    }
    const Pose T_W_C = T_W_G ? *T_W_G * *frame.T_W_C_true : *frame.T_W_C_true;
    const uint64_t before = out.map->version();
    out.map->integrate(
        {static_cast<uint64_t>(frame.index), T_W_C, cloud.points_C, cloud.colors, cloud.width});
    streamer.publish(out.map->version(), streaming::changedCells(*out.map, before));
    size_t bytes = 0;
    for (;;) {
      auto delta = client.next(Clock::now(), {});
      if (!delta.ok() || !delta->has_value()) break;
      bytes += (*delta)->ByteSizeLong();
    }
    out.delta_bytes.push_back(bytes);
  }
  out.keyframe_rate_hz = frame_rate_hz / stride;
  return out;
}

// Raw protobuf of the polygons: id, label and float vertices per polygon (what the wire would
// carry with no geometry coding).
std::string rawFloatProtobuf(const std::vector<const mapping::MapPolygon*>& polygons) {
  std::string out;
  {
    google::protobuf::io::StringOutputStream stream(&out);
    google::protobuf::io::CodedOutputStream coded(&stream);
    for (const auto* p : polygons) {
      std::string body;
      {
        google::protobuf::io::StringOutputStream body_stream(&body);
        google::protobuf::io::CodedOutputStream b(&body_stream);
        b.WriteTag(8);  // field 1 varint: id
        b.WriteVarint64(p->id);
        b.WriteTag(16);  // field 2 varint: label
        b.WriteVarint32(static_cast<uint32_t>(p->label));
        b.WriteTag(26);  // field 3 packed floats: vertices
        b.WriteVarint32(static_cast<uint32_t>(12 * p->polygon.vertices3d().size()));
        for (const auto& v : p->polygon.vertices3d())
          for (int k = 0; k < 3; ++k)
            b.WriteLittleEndian32(std::bit_cast<uint32_t>(static_cast<float>(v[k])));
      }
      coded.WriteTag(10);  // repeated message field 1
      coded.WriteVarint32(static_cast<uint32_t>(body.size()));
      coded.WriteRaw(body.data(), static_cast<int>(body.size()));
    }
  }
  return out;
}

std::string zstd(const std::string& in) {
  std::string out(ZSTD_compressBound(in.size()), '\0');
  out.resize(ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3));
  return out;
}

// The same per-block meshes with draco::Encoder's defaults (no quantisation set).
size_t dracoDefaultBytes(const std::map<CellKey, std::vector<const mapping::MapPolygon*>>& blocks) {
  size_t total = 0;
  for (const auto& [block, polygons] : blocks) {
    int faces = 0;
    for (const auto* p : polygons) faces += static_cast<int>(p->polygon.vertices3d().size()) - 2;
    draco::TriangleSoupMeshBuilder builder;
    builder.Start(faces);
    const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    int f = 0;
    for (const auto* p : polygons) {
      const auto& v = p->polygon.vertices3d();
      for (size_t i = 1; i + 1 < v.size(); ++i, ++f) {
        const Eigen::Vector3f a = v[0].cast<float>(), b = v[i].cast<float>(),
                              c = v[i + 1].cast<float>();
        builder.SetAttributeValuesForFace(pos, draco::FaceIndex(f), a.data(), b.data(), c.data());
      }
    }
    auto mesh = builder.Finalize();
    draco::Encoder encoder;
    draco::EncoderBuffer buffer;
    if (mesh && encoder.EncodeMeshToBuffer(*mesh, &buffer).ok()) total += buffer.size();
  }
  return total;
}

void wireTable(const std::string& name, const mapping::PolygonMap& map) {
  std::vector<const mapping::MapPolygon*> polygons;
  std::map<CellKey, std::vector<const mapping::MapPolygon*>> blocks;
  size_t surfels = 0;
  for (const auto& [key, cell] : map.cells()) {
    surfels += cell.surfels.size();
    for (const auto& p : cell.polygons) {
      polygons.push_back(&p);
      blocks[protocol::blockOf(key, 4)].push_back(&p);
    }
  }
  const double n = static_cast<double>(polygons.size());
  std::printf("\n%s: %zu polygons in %zu blocks, %zu surfels\n", name.c_str(), polygons.size(),
              blocks.size(), surfels);
  std::printf("  %-40s %10s %8s %9s\n", "polygons on the wire", "bytes", "B/poly", "encode ms");
  auto row = [&](const char* what, size_t bytes, double ms) {
    std::printf("  %-40s %10zu %8.1f %9.1f\n", what, bytes, static_cast<double>(bytes) / n, ms);
  };
  auto start = Clock::now();
  const std::string raw = rawFloatProtobuf(polygons);
  row("raw float protobuf", raw.size(), msSince(start));
  start = Clock::now();
  const std::string packed = zstd(raw);
  row("zstd -3 of the raw protobuf (whole map)", packed.size(), msSince(start));
  start = Clock::now();
  const size_t draco_default = dracoDefaultBytes(blocks);
  row("Draco, default settings (per block)", draco_default, msSince(start));
  struct Variant {
    const char* codec;
    int block_cells, level;
  };
  for (const Variant& v : {Variant{"draco", 2, 7},
                           {"draco", 4, 7},
                           {"draco", 4, 10},
                           {"draco", 8, 7},
                           {"lattice", 2, 7},
                           {"lattice", 4, 7},
                           {"lattice", 8, 7}}) {
    const auto [codec, block_cells, level] = v;
    streaming::StreamingConfig config;
    config.polygon_codec = codec;
    config.chunk_block_cells = block_cells;
    config.draco_compression_level = level;
    streaming::MapStreamer streamer(config, map.config().cell_size_m, {});
    streamer.publish(map.version(), streaming::changedCells(map, 0));
    streaming::ClientStream client(streamer, v1::VIEW_MODE_SCHEMATIC, 0, 0, 1 << 30, Clock::now());
    start = Clock::now();
    auto delta = client.next(Clock::now(), {});
    const double ms = msSince(start);
    const std::string label =
        std::string(codec == std::string("draco") ? "Draco" : "Lattice") + " chunks, 1 cm, " +
        std::to_string(block_cells) + "^3 blocks" +
        (codec == std::string("draco") ? ", level " + std::to_string(level) : std::string());
    if (delta.ok() && delta->has_value()) {
      size_t payload = 0;
      for (const auto& chunk : (*delta)->chunks()) payload += chunk.data().size();
      row(label.c_str(), (*delta)->ByteSizeLong(), ms);
      std::printf("  %-40s %10zu %8.1f  (%d chunks)\n", "  of which geometry payload", payload,
                  static_cast<double>(payload) / n, (*delta)->chunks_size());
    }
  }
  // Every surfel (the actual view), in the default 8x8x8-cell blocks.
  std::printf("  %-40s %10s %8s %9s\n", "surfels on the wire", "bytes", "B/point", "encode ms");
  struct PointVariant {
    const char* label;
    const char* codec;
    int level;
  };
  for (const PointVariant& v : {PointVariant{"Draco point clouds, level 7", "draco", 7},
                                {"Draco point clouds, level 0 (fastest)", "draco", 0},
                                {"lattice point code (default)", "lattice", 7}}) {
    streaming::StreamingConfig config;
    config.point_codec = v.codec;
    config.draco_compression_level = v.level;
    streaming::MapStreamer streamer(config, map.config().cell_size_m, {});
    streamer.publish(map.version(), streaming::changedCells(map, 0));
    streaming::ClientStream actual(streamer, v1::VIEW_MODE_ACTUAL, 0, 0, 1 << 30, Clock::now());
    start = Clock::now();
    auto points = actual.next(Clock::now(), {});
    const double ms = msSince(start);
    if (points.ok() && points->has_value())
      std::printf(
          "  %-40s %10zu %8.2f %9.1f  (raw: 15 B/point)\n", v.label, (*points)->ByteSizeLong(),
          static_cast<double>((*points)->ByteSizeLong()) / static_cast<double>(surfels), ms);
  }
}

// The whole map to one viewer of each view mode, with the default hybrid labels: bytes and
// chunks per mode, and the encoding time of all three from one streamer (modes that show a
// cell alike share its chunk) against one streamer per mode (no sharing). Median of 5.
void viewModes(const std::string& name, const mapping::PolygonMap& map) {
  constexpr std::array<std::pair<v1::ViewMode, const char*>, 3> kModes = {
      {{v1::VIEW_MODE_SCHEMATIC, "schematic"},
       {v1::VIEW_MODE_HYBRID, "hybrid"},
       {v1::VIEW_MODE_ACTUAL, "actual"}}};
  auto streamer = [&] {
    auto s = std::make_unique<streaming::MapStreamer>(
        streaming::StreamingConfig{}, map.config().cell_size_m,
        std::vector<Label>{Label::kGround, Label::kLevel});
    s->publish(map.version(), streaming::changedCells(map, 0));
    return s;
  };
  std::string sizes;
  auto encode = [&](streaming::MapStreamer& from, v1::ViewMode mode) {
    streaming::ClientStream client(from, mode, 0, 0, 1 << 30, Clock::now());
    auto delta = client.next(Clock::now(), {});
    return delta.ok() && delta->has_value() ? *std::move(*delta) : v1::MapDelta();
  };
  std::vector<double> shared_ms, separate_ms;
  for (int rep = 0; rep < 5; ++rep) {
    const auto one = streamer();
    auto start = Clock::now();
    sizes.clear();
    for (const auto& [mode, mode_name] : kModes) {
      const v1::MapDelta delta = encode(*one, mode);
      sizes += " " + std::string(mode_name) + " " + std::to_string(delta.ByteSizeLong()) + " B (" +
               std::to_string(delta.chunks_size()) + " chunks);";
    }
    shared_ms.push_back(msSince(start));
    std::array<std::unique_ptr<streaming::MapStreamer>, 3> each = {streamer(), streamer(),
                                                                   streamer()};
    start = Clock::now();
    for (size_t m = 0; m < kModes.size(); ++m) encode(*each[m], kModes[m].first);
    separate_ms.push_back(msSince(start));
  }
  std::sort(shared_ms.begin(), shared_ms.end());
  std::sort(separate_ms.begin(), separate_ms.end());
  std::printf(
      "  %s, the whole map in each view mode:%s encoding all three: %.1f ms shared, %.1f ms "
      "with a streamer per mode (ratio %.2f)\n",
      name.c_str(), sizes.c_str(), shared_ms[2], separate_ms[2], shared_ms[2] / separate_ms[2]);
}

void mappingRate(const std::string& name, const Mapped& mapped) {
  if (mapped.delta_bytes.empty()) return;
  std::vector<size_t> sorted = mapped.delta_bytes;
  std::sort(sorted.begin(), sorted.end());
  size_t total = 0;
  for (size_t b : sorted) total += b;
  // The first keyframe is the initial view; the steady state is the rest.
  const double steady = static_cast<double>(total - mapped.delta_bytes.front()) /
                        static_cast<double>(sorted.size() - 1);
  std::printf(
      "  hybrid deltas while mapping %s: first keyframe %zu B, then median %zu B, "
      "mean %.0f B per keyframe = %.1f kB/s at %.1f keyframes/s; whole map %zu B\n",
      name.c_str(), mapped.delta_bytes.front(), sorted[sorted.size() / 2], steady,
      steady * mapped.keyframe_rate_hz / 1000, mapped.keyframe_rate_hz, total);
}

// Teleop command -> broadcast plan over a real WebSocket, against POST /api/v1/plan.
void teleopLatency(const mapping::PolygonMap& flat_map) {
  metrics::Registry registry;
  auto robot = planning::loadRobotProfile(flatland::testing::sourcePath("config/robots/rhex.yaml"));
  if (!robot.ok()) return;
  app::PlannerService planner(*robot, planning::PlanningConfig{}, registry);
  planner.setTerrain(
      std::make_shared<const std::vector<planning::TerrainPolygon>>(app::terrainOf(flat_map)),
      flat_map.version());
  planner.setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.0, 0, 0)), 0);
  planner.start();
  streaming::MapStreamer streamer(streaming::StreamingConfig{}, 0.1, {});
  service::ServiceConfig config;
  config.port = 0;
  config.control_token = "bench";
  config.plan_rate_limit_per_s = 1000;
  service::Backend backend;
  backend.plan = [&](const planning::PlanRequest& r, service::Backend::PlanDone done) {
    return planner.submit(r, std::move(done));
  };
  backend.robot = [&] { return planner.robot(); };
  backend.streamer = &streamer;
  service::HttpServer server(config, registry, std::move(backend));
  if (!server.start().ok()) return;
  auto client = client::Client::connect(
      {"ws://127.0.0.1:" + std::to_string(server.port()) + "/ws", "", std::chrono::seconds(5), ""});
  if (!client.ok()) return;
  std::vector<double> teleop_ms, rest_ms;
  for (int i = 0; i < 40; ++i) {
    v1::TeleopCommand command;
    command.set_control_token("bench");
    command.set_aggressiveness(0.3 + 0.01 * i);  // distinct: no cached answer
    command.set_direction_rad(0.02 * (i % 10) - 0.1);
    auto start = Clock::now();
    auto plan = (*client)->teleop(command, std::chrono::seconds(10));
    if (plan.ok()) teleop_ms.push_back(msSince(start));
    const std::string body = "{\"goal\": [3.5, " + std::to_string(0.01 * i) + ", 0]}";
    start = Clock::now();
    const auto res = flatland::testing::httpRequest(server.port(), boost::beast::http::verb::post,
                                                    "/api/v1/plan", body);
    if (res.result_int() == 200) rest_ms.push_back(msSince(start));
  }
  auto quantiles = [](std::vector<double> v, const char* what) {
    if (v.empty()) return;
    std::sort(v.begin(), v.end());
    std::printf("  %-44s p50 %6.1f ms  p95 %6.1f ms  (n=%zu)\n", what, v[v.size() / 2],
                v[v.size() * 95 / 100], v.size());
  };
  std::printf("\nteleop on the flat map (plan = line following from x = 1 m):\n");
  quantiles(teleop_ms, "WebSocket teleop command -> broadcast plan");
  quantiles(rest_ms, "REST POST /api/v1/plan (goal 2.5 m ahead)");
  server.stop();
  planner.stop();
}

}  // namespace
}  // namespace flatland

int main() {
  using namespace flatland;
  const Mapped two_level = mapSource("synthetic:two_level", 4, 30);
  const Mapped flat = mapSource("synthetic:flat", 4, 30);
  const Mapped kitchen =
      mapSource("7scenes:" + flatland::testing::dataPath("rgbd/7scenes-redkitchen-dev"), 5, 30);
  if (two_level.map) wireTable("two_level", *two_level.map);
  if (kitchen.map && kitchen.map->polygonCount() > 0) wireTable("7-Scenes dev", *kitchen.map);
  std::printf("\n");
  if (two_level.map) viewModes("two_level", *two_level.map);
  if (kitchen.map && kitchen.map->polygonCount() > 0) viewModes("7-Scenes dev", *kitchen.map);
  mappingRate("two_level", two_level);
  mappingRate("7-Scenes dev", kitchen);
  if (flat.map) teleopLatency(*flat.map);
  return 0;
}
