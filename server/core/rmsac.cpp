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
  // The points as columns x, y, z about the first one: each score and sweep below is a few
  // packet operations over the columns, where the array of points left them to scalar code.
  // In float: a cell spans decimetres, so the sums keep six digits where the noise needs three.
  const Eigen::Vector3f origin = points[0];
  const Eigen::Map<const Eigen::Matrix3Xf> points_3xn(points.data()->data(), 3,
                                                      static_cast<Eigen::Index>(n));
  const Eigen::ArrayX3f p = (points_3xn.colwise() - origin).transpose().array();
  auto residuals = [&](const Eigen::Vector3f& normal, float offset) {
    return normal.x() * p.col(0) + normal.y() * p.col(1) + normal.z() * p.col(2) + offset;
  };

  std::uniform_int_distribution<size_t> pick(0, n - 1);
  float best_cost = std::numeric_limits<float>::infinity();
  Eigen::Vector3f best_normal = Eigen::Vector3f::UnitZ();
  float best_offset = 0;  // about origin
  Eigen::ArrayXf squared(n);
  int needed = iterations;
  for (int it = 0; it < needed && it < iterations; ++it) {
    const size_t a = pick(rng), b = pick(rng), c = pick(rng);
    if (a == b || b == c || a == c) continue;
    Eigen::Vector3f normal = (points[b] - points[a]).cross(points[c] - points[a]);
    const float norm = normal.norm();
    if (!(norm > 1e-9f)) continue;  // collinear sample
    normal /= norm;
    const float offset = -normal.dot(points[a] - origin);
    if (pretest) {  // T(1,1): one random point must agree before all are scored
      const size_t d = pick(rng);
      if (std::abs(normal.dot(points[d] - origin) + offset) > threshold) continue;
    }
    squared = residuals(normal, offset).square();
    const float cost = squared.min(threshold2).sum();  // MSAC: truncated squares
    if (cost < best_cost) {
      best_cost = cost;
      best_normal = normal;
      best_offset = offset;
      // Adaptive stop: enough iterations to draw an all-inlier sample with 99% probability.
      const double w = static_cast<double>((squared < threshold2).count()) / n;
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

  // Least-squares refinement on the inliers: one sweep gives a plane's inliers (as 1 or 0)
  // and their moments.
  Eigen::ArrayXf inside(n);
  double count = 0;
  Eigen::Vector3d sum_d;
  Eigen::Matrix3d moment;
  auto sweep = [&](const Eigen::Vector3f& normal, float offset) {
    inside = (residuals(normal, offset).abs() < threshold).cast<float>();
    count = inside.sum();
    for (int i = 0; i < 3; ++i) {
      sum_d(i) = (p.col(i) * inside).sum();
      for (int j = i; j < 3; ++j)
        moment(i, j) = moment(j, i) = (p.col(i) * inside * p.col(j)).sum();
    }
  };
  sweep(best_normal, best_offset);
  for (int pass = 0; pass < kRefinePasses && count >= 3; ++pass) {
    const Eigen::Vector3d normal_before = best_normal.cast<double>();
    const Eigen::Vector3d mean_d = sum_d / count;
    const Eigen::Matrix3d cov = moment / count - mean_d * mean_d.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
    best.minor_spread_m = std::sqrt(std::max(0.0, solver.eigenvalues()(1)));
    if (!(solver.eigenvalues()(1) > 1e-12 * std::max(1.0, solver.eigenvalues()(2)))) break;
    Eigen::Vector3d normal = solver.eigenvectors().col(0);
    if (normal.dot(normal_before) < 0) normal = -normal;
    best_normal = normal.cast<float>();
    best_offset = static_cast<float>(-normal.dot(mean_d));
    sweep(best_normal, best_offset);
    if (normal.dot(normal_before) > kSettledCos) break;
  }
  best.inliers.reserve(static_cast<size_t>(count));
  for (uint32_t i = 0; i < n; ++i) {
    if (inside(i) != 0) best.inliers.push_back(i);
  }
  best.found = best.inliers.size() >= 3;
  best.normal = best_normal.cast<double>();
  best.offset = best_offset - best.normal.dot(origin.cast<double>());
  return best;
}

}  // namespace flatland
