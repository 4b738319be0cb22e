#include "evaluation/terrain_evaluation.h"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>

#include "sensors/frame_source.h"

namespace flatland::evaluation {
namespace {

StatusOr<std::vector<Eigen::Vector3f>> readCloud(const std::string& path) {
  sensors::SourceConfig source_config;
  source_config.uri = "pcd:" + path;
  ASSIGN_OR_RETURN(auto source, sensors::openSource(source_config, {}));
  sensors::Frame frame;
  ASSIGN_OR_RETURN(const bool got, source->next(frame));
  if (!got) return invalidArgument("PCD " + path + " holds no cloud");
  std::vector<Eigen::Vector3f>& points = frame.cloud.points_C;
  std::erase_if(points, [](const Eigen::Vector3f& p) { return !p.allFinite(); });
  if (points.empty()) return invalidArgument("PCD " + path + " has no finite point");
  return std::move(points);
}

// A point's exact coordinates, for matching the reference to the cloud.
using Bits = std::array<uint32_t, 3>;
Bits bitsOf(const Eigen::Vector3f& p) {
  return {std::bit_cast<uint32_t>(p.x()), std::bit_cast<uint32_t>(p.y()),
          std::bit_cast<uint32_t>(p.z())};
}

}  // namespace

GroundPointEvaluation evaluateGroundPoints(const mapping::PolygonMap& map,
                                           std::span<const Eigen::Vector3f> points_W,
                                           const std::vector<bool>& is_ground,
                                           double max_distance_m) {
  GroundPointEvaluation e;
  for (size_t i = 0; i < points_W.size(); ++i) {
    const Eigen::Vector3d p = points_W[i].cast<double>();
    const mapping::MapCell* cell = map.cell(CellKey::fromPoint(p, map.config().cell_size_m));
    const mapping::MapPolygon* nearest = nullptr;
    double nearest_m = max_distance_m;
    for (size_t k = 0; cell && k < cell->polygons.size(); ++k) {
      const double distance = std::abs(cell->polygons[k].polygon.distanceToPlane(p));
      if (distance <= nearest_m) nearest = &cell->polygons[k], nearest_m = distance;
    }
    const bool labelled_ground = nearest && nearest->label == Label::kGround;
    if (is_ground[i]) {
      ++(labelled_ground ? e.true_ground : e.missed_ground);
    } else {
      ++(labelled_ground ? e.false_ground : e.true_object);
    }
  }
  return e;
}

StatusOr<TerrainEvaluation> evaluateTerrain(const std::string& cloud_pcd,
                                            const std::string& reference_pcd,
                                            const mapping::MappingConfig& config) {
  ASSIGN_OR_RETURN(const std::vector<Eigen::Vector3f> cloud, readCloud(cloud_pcd));
  ASSIGN_OR_RETURN(const std::vector<Eigen::Vector3f> reference, readCloud(reference_pcd));
  std::vector<Bits> cloud_bits(cloud.size());
  std::transform(cloud.begin(), cloud.end(), cloud_bits.begin(), bitsOf);
  std::sort(cloud_bits.begin(), cloud_bits.end());
  std::vector<Bits> ground_bits(reference.size());
  std::transform(reference.begin(), reference.end(), ground_bits.begin(), bitsOf);
  std::sort(ground_bits.begin(), ground_bits.end());
  ground_bits.erase(std::unique(ground_bits.begin(), ground_bits.end()), ground_bits.end());
  const auto foreign = std::count_if(ground_bits.begin(), ground_bits.end(), [&](const Bits& b) {
    return !std::binary_search(cloud_bits.begin(), cloud_bits.end(), b);
  });
  if (foreign > 0) {
    return invalidArgument("reference " + reference_pcd + ": " + std::to_string(foreign) + " of " +
                           std::to_string(ground_bits.size()) + " points are not in the cloud " +
                           cloud_pcd + " (the reference lists the cloud's ground points)");
  }

  // W: x and y from the cloud's corner, z from its low ground. In double: UTM coordinates
  // leave a float a quarter of a metre of precision.
  TerrainEvaluation result;
  std::vector<double> heights;
  heights.reserve(cloud.size());
  result.origin = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (const Eigen::Vector3f& p : cloud) {
    result.origin.head<2>() = result.origin.head<2>().cwiseMin(p.head<2>().cast<double>());
    heights.push_back(p.z());
  }
  const auto percentile = heights.begin() + static_cast<std::ptrdiff_t>(heights.size() / 100);
  std::nth_element(heights.begin(), percentile, heights.end());
  result.origin.z() = *percentile;
  std::vector<Eigen::Vector3f> points_W(cloud.size());
  std::vector<bool> is_ground(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    points_W[i] = (cloud[i].cast<double>() - result.origin).cast<float>();
    is_ground[i] = std::binary_search(ground_bits.begin(), ground_bits.end(), bitsOf(cloud[i]));
  }
  result.reference_ground_points =
      static_cast<size_t>(std::count(is_ground.begin(), is_ground.end(), true));

  mapping::PolygonMap map(config);
  mapping::Keyframe keyframe;
  keyframe.id = 1;
  keyframe.points_C = points_W;  // the camera's frame is W
  const auto start = std::chrono::steady_clock::now();
  map.integrate(keyframe);
  result.map_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  for (const auto& [key, cell] : map.cells()) {
    for (const mapping::MapPolygon& polygon : cell.polygons) {
      ++result.polygons;
      result.ground_polygons += polygon.label == Label::kGround;
    }
  }
  result.points = evaluateGroundPoints(map, points_W, is_ground, config.rmsac_inlier_m);
  return result;
}

}  // namespace flatland::evaluation
