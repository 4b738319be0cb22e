#include "core/rmsac.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace flatland {

namespace {

// Least-squares passes at most, each on the inliers of the one before (Chum, Matas and
// Kittler's local optimisation): a noisy cell's first fit, tilted, has the wrong inliers.
constexpr int kRefinePasses = 3;
const double kSettledCos = std::cos(0.5 * M_PI / 180);  // a pass turned the normal under 0.5 deg

}  // namespace

RmsacResult fitPlaneRmsac(std::span<const Eigen::Vector3f> points, double inlier_m, int iterations,
                          bool pretest, std::mt19937& rng) {
  RmsacResult best;
  const size_t n = points.size();
  if (n < 3) return best;
  const float threshold = static_cast<float>(inlier_m);
  const float threshold2 = threshold * threshold;
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  float best_cost = std::numeric_limits<float>::infinity();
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
    // Branch-free in float: a cell's few hundred truncated squares lose nothing to rounding
    // that matters for ranking hypotheses.
    float cost = 0;
    size_t inliers = 0;
    for (const auto& p : points) {
      const float e = normal.dot(p) + offset;
      const float e2 = e * e;
      inliers += e2 < threshold2 ? 1 : 0;
      cost += std::min(e2, threshold2);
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

  // Least-squares refinement on the inliers, then the final inlier set. One sweep collects a
  // plane's inliers and their moments, in float about the cell's first point: a cell spans
  // decimetres, so the sums keep six digits where the noise needs three.
  std::vector<uint32_t> inliers;
  inliers.reserve(n);
  const Eigen::Vector3f origin = points[0];
  Eigen::Vector3f sum;
  float xx, xy, xz, yy, yz, zz;
  auto sweep = [&](const Eigen::Vector3f& normal, float offset) {
    inliers.clear();
    sum.setZero();
    xx = xy = xz = yy = yz = zz = 0;
    for (uint32_t i = 0; i < n; ++i) {
      if (!(std::abs(normal.dot(points[i]) + offset) < threshold)) continue;
      inliers.push_back(i);
      const Eigen::Vector3f d = points[i] - origin;
      sum += d;
      xx += d.x() * d.x(), xy += d.x() * d.y(), xz += d.x() * d.z();
      yy += d.y() * d.y(), yz += d.y() * d.z(), zz += d.z() * d.z();
    }
  };
  sweep(best_normal, best_offset);
  for (int pass = 0; pass < kRefinePasses && inliers.size() >= 3; ++pass) {
    const Eigen::Vector3d normal_before = best_normal.cast<double>();
    const double count = static_cast<double>(inliers.size());
    const Eigen::Vector3d mean_d = sum.cast<double>() / count;
    Eigen::Matrix3d moment;
    moment << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    const Eigen::Matrix3d cov = moment / count - mean_d * mean_d.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
    best.minor_spread_m = std::sqrt(std::max(0.0, solver.eigenvalues()(1)));
    if (!(solver.eigenvalues()(1) > 1e-12 * std::max(1.0, solver.eigenvalues()(2)))) break;
    Eigen::Vector3d normal = solver.eigenvectors().col(0);
    if (normal.dot(normal_before) < 0) normal = -normal;
    best_normal = normal.cast<float>();
    best_offset = static_cast<float>(-normal.dot(origin.cast<double>() + mean_d));
    sweep(best_normal, best_offset);
    if (normal.dot(normal_before) > kSettledCos) break;
  }
  best.found = inliers.size() >= 3;
  best.normal = best_normal.cast<double>();
  best.offset = best_offset;
  best.inliers = std::move(inliers);
  return best;
}

}  // namespace flatland
