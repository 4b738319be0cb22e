#include "mapping/local_model.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace flatland::mapping {

CellDecomposition decompose(std::span<const Eigen::Vector3f> points_W, std::span<const Rgb8> colors,
                            double cell_size_m) {
  const bool colored = colors.size() == points_W.size();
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
  for (size_t k = 0; k < keyed.size(); ++k) {
    if (k == 0 || keyed[k].first != keyed[k - 1].first) {
      out.cells.push_back(CellKey::unpack(keyed[k].first));
      out.offsets.push_back(static_cast<uint32_t>(k));
    }
    out.points_W.push_back(points_W[keyed[k].second]);
    if (colored) out.colors.push_back(colors[keyed[k].second]);
  }
  out.offsets.push_back(static_cast<uint32_t>(keyed.size()));
  return out;
}

RmsacResult fitPlaneRmsac(std::span<const Eigen::Vector3f> points, double inlier_m, int iterations,
                          bool pretest, std::mt19937& rng) {
  RmsacResult best;
  const size_t n = points.size();
  if (n < 3) return best;
  const float threshold = static_cast<float>(inlier_m);
  const float threshold2 = threshold * threshold;
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  double best_cost = std::numeric_limits<double>::infinity();
  Eigen::Vector3f best_normal = Eigen::Vector3f::UnitZ();
  float best_offset = 0;
  int needed = iterations;
  for (int it = 0; it < needed && it < iterations; ++it) {
    const size_t a = pick(rng), b = pick(rng), c = pick(rng);
    if (a == b || b == c || a == c) continue;
    Eigen::Vector3f normal = (points[b] - points[a]).cross(points[c] - points[a]);
    const float norm = normal.norm();
    if (!(norm > 1e-9f)) continue;  // collinear sample
    normal /= norm;
    const float offset = -normal.dot(points[a]);
    if (pretest) {  // T(1,1): one random point must agree before all are scored
      const size_t d = pick(rng);
      if (std::abs(normal.dot(points[d]) + offset) > threshold) continue;
    }
    double cost = 0;
    size_t inliers = 0;
    for (const auto& p : points) {
      const float e = normal.dot(p) + offset;
      const float e2 = e * e;
      if (e2 < threshold2) {
        cost += e2;
        ++inliers;
      } else {
        cost += threshold2;
      }
    }
    if (cost < best_cost) {
      best_cost = cost;
      best_normal = normal;
      best_offset = offset;
      // Adaptive stop: enough iterations to draw an all-inlier sample with 99% probability.
      const double w = static_cast<double>(inliers) / n;
      const double p_good = w * w * w;
      if (p_good > 0.999999) {
        needed = it + 1;
      } else if (p_good > 0) {
        needed = std::min(iterations,
                          static_cast<int>(std::ceil(std::log(0.01) / std::log(1 - p_good))));
      }
    }
  }
  if (!std::isfinite(best_cost)) return best;

  // Least-squares refinement on the inliers, then the final inlier set.
  auto collect = [&](const Eigen::Vector3f& normal, float offset) {
    std::vector<uint32_t> idx;
    for (uint32_t i = 0; i < n; ++i) {
      if (std::abs(normal.dot(points[i]) + offset) < threshold) idx.push_back(i);
    }
    return idx;
  };
  std::vector<uint32_t> inliers = collect(best_normal, best_offset);
  if (inliers.size() >= 3) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (uint32_t i : inliers) mean += points[i].cast<double>();
    mean /= static_cast<double>(inliers.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (uint32_t i : inliers) {
      const Eigen::Vector3d d = points[i].cast<double>() - mean;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
    best.minor_spread_m = std::sqrt(std::max(0.0, solver.eigenvalues()(1) / inliers.size()));
    if (solver.eigenvalues()(1) > 1e-12 * std::max(1.0, solver.eigenvalues()(2))) {
      Eigen::Vector3d normal = solver.eigenvectors().col(0);
      if (normal.dot(best_normal.cast<double>()) < 0) normal = -normal;
      best_normal = normal.cast<float>();
      best_offset = static_cast<float>(-normal.dot(mean));
      inliers = collect(best_normal, best_offset);
    }
  }
  best.found = inliers.size() >= 3;
  best.normal = best_normal.cast<double>();
  best.offset = best_offset;
  best.inliers = std::move(inliers);
  return best;
}

LocalModelBuilder::LocalModelBuilder(const MappingConfig& config, uint32_t seed)
    : config_(config), rng_(seed) {}

std::vector<LocalPolygon> LocalModelBuilder::build(const CellDecomposition& cells) {
  std::vector<LocalPolygon> out;
  std::vector<Eigen::Vector3f> remaining;
  std::vector<Eigen::Vector3d> inlier_points;
  for (size_t c = 0; c < cells.cells.size(); ++c) {
    const uint32_t begin = cells.offsets[c], end = cells.offsets[c + 1];
    if (end - begin <= static_cast<uint32_t>(config_.n_min)) continue;
    remaining.assign(cells.points_W.begin() + begin, cells.points_W.begin() + end);
    for (int k = 0; k < config_.n_poly && remaining.size() > static_cast<size_t>(config_.n_min);
         ++k) {
      const RmsacResult fit = fitPlaneRmsac(remaining, config_.rmsac_inlier_m,
                                            config_.rmsac_iterations, config_.rmsac_pretest, rng_);
      if (!fit.found || fit.inliers.size() <= static_cast<size_t>(config_.n_min)) break;
      if (fit.minor_spread_m < config_.min_polygon_width_m) break;  // a sliver: plane undetermined
      inlier_points.clear();
      for (uint32_t i : fit.inliers) inlier_points.push_back(remaining[i].cast<double>());
      auto polygon = ConvexPolygon::fromPoints(Plane(fit.normal, fit.offset), inlier_points);
      if (polygon.ok()) {
        out.push_back(
            {cells.cells[c], std::move(polygon).value(), static_cast<int64_t>(fit.inliers.size())});
      }
      // Drop the inliers and look for the next plane in what is left.
      std::vector<bool> used(remaining.size(), false);
      for (uint32_t i : fit.inliers) used[i] = true;
      size_t w = 0;
      for (size_t i = 0; i < remaining.size(); ++i) {
        if (!used[i]) remaining[w++] = remaining[i];
      }
      remaining.resize(w);
    }
  }
  return out;
}

}  // namespace flatland::mapping
