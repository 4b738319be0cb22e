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
  // The points as columns x, y, z about the first one, so that each score and sweep below is
  // one vectorised pass (omp simd reductions: -fopenmp-simd, no OpenMP runtime); the array of
  // points left them to scalar code. In float: a cell spans decimetres, so the sums keep six
  // digits where the noise needs three.
  const Eigen::Vector3f origin = points[0];
  const Eigen::Map<const Eigen::Matrix3Xf> points_3xn(points.data()->data(), 3,
                                                      static_cast<Eigen::Index>(n));
  const Eigen::ArrayX3f columns = (points_3xn.colwise() - origin).transpose().array();
  const float* x = columns.col(0).data();
  const float* y = columns.col(1).data();
  const float* z = columns.col(2).data();

  std::uniform_int_distribution<size_t> pick(0, n - 1);
  float best_cost = std::numeric_limits<float>::infinity();
  Eigen::Vector3f best_normal = Eigen::Vector3f::UnitZ();
  float best_offset = 0;  // about origin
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
    const float nx = normal.x(), ny = normal.y(), nz = normal.z();
    float cost = 0, inliers = 0;  // MSAC: the sum of truncated squares
#pragma omp simd reduction(+ : cost, inliers)
    for (size_t i = 0; i < n; ++i) {
      const float e = nx * x[i] + ny * y[i] + nz * z[i] + offset;
      const float e2 = e * e;
      cost += std::min(e2, threshold2);
      inliers += e2 < threshold2 ? 1.0f : 0.0f;
    }
    if (cost < best_cost) {
      best_cost = cost;
      best_normal = normal;
      best_offset = offset;
      // Adaptive stop: enough iterations to draw an all-inlier sample with 99% probability.
      const double w = inliers / static_cast<double>(n);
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

  // Least-squares refinement on the inliers: one sweep marks a plane's inliers (1 or 0) and
  // sums their moments.
  std::vector<float> inside(n);
  double count = 0;
  auto inlier = [&](size_t i, float nx, float ny, float nz, float offset) {  // 1 or 0
    return std::abs(nx * x[i] + ny * y[i] + nz * z[i] + offset) < threshold ? 1.0f : 0.0f;
  };
  Eigen::Vector3d sum_d;
  Eigen::Matrix3d moment;
  auto sweep = [&](const Eigen::Vector3f& normal, float offset) {
    const float nx = normal.x(), ny = normal.y(), nz = normal.z();
    float c = 0, sx = 0, sy = 0, sz = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
#pragma omp simd reduction(+ : c, sx, sy, sz, xx, xy, xz, yy, yz, zz)
    for (size_t i = 0; i < n; ++i) {
      const float in = inlier(i, nx, ny, nz, offset);
      inside[i] = in;
      const float ix = in * x[i], iy = in * y[i], iz = in * z[i];
      c += in;
      sx += ix, sy += iy, sz += iz;
      xx += ix * x[i], xy += ix * y[i], xz += ix * z[i];
      yy += iy * y[i], yz += iy * z[i], zz += iz * z[i];
    }
    count = c;
    sum_d = Eigen::Vector3d(sx, sy, sz);
    moment << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  };
  // The last plane's inliers alone, without the moments no pass will use.
  auto mark = [&](const Eigen::Vector3f& normal, float offset) {
    const float nx = normal.x(), ny = normal.y(), nz = normal.z();
    float c = 0;
#pragma omp simd reduction(+ : c)
    for (size_t i = 0; i < n; ++i) {
      const float in = inlier(i, nx, ny, nz, offset);
      inside[i] = in;
      c += in;
    }
    count = c;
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
    if (normal.dot(normal_before) > kSettledCos || pass + 1 == kRefinePasses) {
      mark(best_normal, best_offset);
      break;
    }
    sweep(best_normal, best_offset);
  }
  // Compacted without a branch: inliers and outliers interleave at the plane's edges.
  best.inliers.resize(n);
  size_t kept = 0;
  for (uint32_t i = 0; i < n; ++i) {
    best.inliers[kept] = i;
    kept += inside[i] != 0 ? 1 : 0;
  }
  best.inliers.resize(kept);
  best.found = best.inliers.size() >= 3;
  best.normal = best_normal.cast<double>();
  best.offset = best_offset - best.normal.dot(origin.cast<double>());
  return best;
}

}  // namespace flatland
