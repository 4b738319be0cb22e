// Terrain for planning tests: synthetic worlds mapped by the real mapping pipeline (renderer,
// stereo depth noise, local model, merge, refinement, labels) with true poses, built once per
// test process, or once per ctest run when FLATLAND_MAPPED_WORLDS names a folder to share them
// through.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "app/terrain_snapshot.h"
#include "mapping/map_file.h"
#include "mapping/polygon_map.h"
#include "planning/plan.h"
#include "planning/terrain.h"
#include "sensors/synthetic_source.h"
#include "stereo/stereo_matcher.h"
#include "test_data.h"

namespace flatland::planning::testing {

// A horizontal rectangle at height z.
inline TerrainPolygon slab(uint64_t id, Label label, double x0, double y0, double x1, double y1,
                           double z) {
  const std::vector<Eigen::Vector3d> corners = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  return {id, label,
          *ConvexPolygon::fromPoints(Plane::throughPoint(Eigen::Vector3d::UnitZ(), corners[0]),
                                     corners)};
}

// The map of `world` from every `stride`-th frame.
inline mapping::PolygonMap mapWorld(const std::string& world, int stride) {
  auto source = sensors::SyntheticSource::open(
      flatland::testing::sourcePath("config/worlds/" + world + ".yaml"),
      sensors::SyntheticNoiseConfig{}, 0);
  FLATLAND_CHECK(source.ok(), source.status().toString());
  mapping::PolygonMap map{mapping::MappingConfig{}};
  sensors::Frame frame;
  for (int64_t k = 0; (*source)->next(frame).value(); k += stride) {
    (*source)->seek(k + stride);
    const sensors::PointCloud cloud =
        stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
    map.integrate({static_cast<uint64_t>(frame.index), *frame.T_W_C_true, cloud.points_C,
                   cloud.colors, cloud.width});
  }
  return map;
}

// The map of `world` from every `stride`-th frame, from `folder` if another process has saved
// it there, else mapped and saved there (renamed into place, so that a reader never sees part
// of a file).
inline mapping::PolygonMap sharedMapOfWorld(const std::filesystem::path& folder,
                                            const std::string& world, int stride) {
  const std::filesystem::path path = folder / (world + "-" + std::to_string(stride) + ".flmap");
  if (std::filesystem::exists(path)) {
    auto loaded = mapping::loadMap(path.string(), mapping::MappingConfig{});
    FLATLAND_CHECK(loaded.ok(), loaded.status().toString());
    return std::move(loaded).value();
  }
  mapping::PolygonMap map = mapWorld(world, stride);
  std::filesystem::create_directories(folder);
  const std::filesystem::path mine = path.string() + "." + std::to_string(::getpid());
  FLATLAND_CHECK(mapping::saveMap(map, mine.string()).ok(), "cannot save " + mine.string());
  std::filesystem::rename(mine, path);
  return map;
}

// The polygons of `world` mapped from every `stride`-th frame.
inline const std::vector<TerrainPolygon>& mappedWorld(const std::string& world, int stride = 4) {
  static std::map<std::string, std::vector<TerrainPolygon>> cache;
  const std::string key = world + "/" + std::to_string(stride);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const char* shared = std::getenv("FLATLAND_MAPPED_WORLDS");
  return cache[key] = app::terrainOf(shared ? sharedMapOfWorld(shared, world, stride)
                                            : mapWorld(world, stride));
}

// Prints a plan's segments (gait, terrain, length, cost, end) for the test log.
inline void printSegments(const Plan& plan) {
  for (const auto& s : plan.segments) {
    std::printf("  %-14s on %-7s %.2f m cost %.2f, ends at (%.2f %.2f %.2f)\n",
                std::string(gaitName(s.gait)).c_str(), std::string(labelName(s.terrain)).c_str(),
                s.length_m, s.cost, s.waypoints.back().position_W.x(),
                s.waypoints.back().position_W.y(), s.waypoints.back().position_W.z());
  }
}

}  // namespace flatland::planning::testing
