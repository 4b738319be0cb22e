#include "mapping/local_model.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace flatland::mapping {

CellDecomposition decompose(std::span<const Eigen::Vector3f> points_W, std::span<const Rgb8> colors,
                            double cell_size_m, std::span<const uint8_t> counted) {
  const bool colored = colors.size() == points_W.size();
  const bool flagged = counted.size() == points_W.size();
  std::vector<std::pair<uint64_t, uint32_t>> keyed;
  keyed.reserve(points_W.size());
  for (uint32_t i = 0; i < points_W.size(); ++i) {
    const Eigen::Vector3f& p = points_W[i];
    if (!p.allFinite()) continue;
    const CellKey key = CellKey::fromPoint(p.cast<double>(), cell_size_m);
    if (!key.inPackableRange()) continue;
    keyed.emplace_back(key.packed(), i);
  }
  std::sort(keyed.begin(), keyed.end());
  CellDecomposition out;
  out.points_W.reserve(keyed.size());
  if (colored) out.colors.reserve(keyed.size());
  if (flagged) out.counted.reserve(keyed.size());
  for (size_t k = 0; k < keyed.size(); ++k) {
    if (k == 0 || keyed[k].first != keyed[k - 1].first) {
      out.cells.push_back(CellKey::unpack(keyed[k].first));
      out.offsets.push_back(static_cast<uint32_t>(k));
    }
    out.points_W.push_back(points_W[keyed[k].second]);
    if (colored) out.colors.push_back(colors[keyed[k].second]);
    if (flagged) out.counted.push_back(counted[keyed[k].second]);
  }
  out.offsets.push_back(static_cast<uint32_t>(keyed.size()));
  return out;
}

LocalModelBuilder::LocalModelBuilder(const MappingConfig& config) : config_(config) {}

std::vector<LocalPolygon> LocalModelBuilder::build(const CellDecomposition& cells, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<LocalPolygon> out;
  std::vector<Eigen::Vector3f> remaining;
  std::vector<uint8_t> remaining_counted;  // parallel to remaining
  std::vector<Eigen::Vector3d> inlier_points;
  for (size_t c = 0; c < cells.cells.size(); ++c) {
    const uint32_t begin = cells.offsets[c], end = cells.offsets[c + 1];
    if (end - begin <= static_cast<uint32_t>(config_.n_min)) continue;
    remaining.assign(cells.points_W.begin() + begin, cells.points_W.begin() + end);
    if (cells.counted.empty()) {
      remaining_counted.assign(remaining.size(), 1);
    } else {
      remaining_counted.assign(cells.counted.begin() + begin, cells.counted.begin() + end);
    }
    for (int k = 0; k < config_.n_poly && remaining.size() > static_cast<size_t>(config_.n_min);
         ++k) {
      const RmsacResult fit = fitPlaneRmsac(remaining, config_.rmsac_inlier_m,
                                            config_.rmsac_iterations, config_.rmsac_pretest, rng);
      if (!fit.found || fit.inliers.size() <= static_cast<size_t>(config_.n_min)) break;
      if (fit.minor_spread_m < config_.min_polygon_width_m) break;  // a sliver: plane undetermined
      inlier_points.clear();
      int64_t support = 0;
      for (uint32_t i : fit.inliers) {
        inlier_points.push_back(remaining[i].cast<double>());
        support += remaining_counted[i];
      }
      auto polygon = ConvexPolygon::fromPoints(Plane(fit.normal, fit.offset), inlier_points);
      if (polygon.ok()) {
        out.push_back({cells.cells[c], polygon->simplified(config_.hull_tolerance_m),
                       std::max<int64_t>(support, 1)});
      }
      // Drop the inliers and look for the next plane in what is left.
      std::vector<bool> used(remaining.size(), false);
      for (uint32_t i : fit.inliers) used[i] = true;
      size_t w = 0;
      for (size_t i = 0; i < remaining.size(); ++i) {
        if (!used[i]) {
          remaining[w] = remaining[i];
          remaining_counted[w++] = remaining_counted[i];
        }
      }
      remaining.resize(w);
      remaining_counted.resize(w);
    }
  }
  return out;
}

}  // namespace flatland::mapping
