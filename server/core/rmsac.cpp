#include "core/rmsac.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace flatland {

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

}  // namespace flatland
