// Robust plane fitting: RMSAC, i.e. MSAC scoring with the T(1,1) pre-test of Chum and Matas
// (2002), as JFR 2009 Algorithm 1 uses per cell.
#pragma once

#include <Eigen/Core>
#include <random>
#include <span>
#include <vector>

namespace flatland {

struct RmsacResult {
  bool found = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
  std::vector<uint32_t> inliers;  // indices into the points given
  // Standard deviation of the inliers along the plane's shorter in-plane axis: near zero for
  // a sliver (nearly collinear points), whose plane is undetermined about its axis.
  double minor_spread_m = 0;
};

// A hypothesis is scored on all points only if one random point is an inlier; the winner is
// refined by least squares on its inliers, and again on the new inliers until the normal
// settles. Stops early once an all-inlier sample has been drawn with 99% probability.
RmsacResult fitPlaneRmsac(std::span<const Eigen::Vector3f> points, double inlier_m, int iterations,
                          bool pretest, std::mt19937& rng);

}  // namespace flatland
