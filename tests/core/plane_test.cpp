#include "core/plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace flatland {
namespace {

TEST(PlaneTest, FitRecoversPlaneFromNoisyPoints) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, -0.2, 1).normalized();
  const Plane truth(n, -0.7);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.001);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    points.push_back(truth.project(p) + noise(rng) * n);
  }
  const auto fit = Plane::fit(points);
  ASSERT_TRUE(fit.ok());
  const Plane p = fit->orientedTowards(n);
  EXPECT_LT(p.angleTo(truth), 0.005);
  EXPECT_NEAR(p.offset(), truth.offset(), 0.001);
}

TEST(PlaneTest, DegenerateInputsFail) {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_FALSE(Plane::fit(two).ok());
  const std::vector<Eigen::Vector3d> collinear = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  EXPECT_FALSE(Plane::fit(collinear).ok());
  const std::vector<Eigen::Vector3d> duplicates = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
  EXPECT_FALSE(Plane::fit(duplicates).ok());
  const double nan = std::nan("");
  const std::vector<Eigen::Vector3d> with_nan = {{0, 0, 0}, {1, 0, 0}, {nan, 0, 1}, {0, 1, 0}};
  const auto fit = Plane::fit(with_nan);  // NaN point skipped, three good ones remain
  ASSERT_TRUE(fit.ok());
  EXPECT_NEAR(std::abs(fit->normal().z()), 1.0, 1e-12);
  const std::vector<double> bad_weights = {1, 2};
  EXPECT_FALSE(Plane::fit(with_nan, bad_weights).ok());
}

TEST(PlaneTest, WeightsPullTheFit) {
  // Two parallel sheets at z=0 (weight 9) and z=1 (weight 1): the fit sits at z=0.1.
  std::vector<Eigen::Vector3d> points;
  std::vector<double> weights;
  for (int x = 0; x < 3; ++x) {
    for (int y = 0; y < 3; ++y) {
      points.emplace_back(x, y, 0);
      weights.push_back(9);
      points.emplace_back(x, y, 1);
      weights.push_back(1);
    }
  }
  const auto fit = Plane::fit(points, weights);
  ASSERT_TRUE(fit.ok());
  EXPECT_NEAR(fit->signedDistance(Eigen::Vector3d(0, 0, 0.1)), 0.0, 1e-12);
}

TEST(PlaneTest, DistancesProjectionAndAngles) {
  const Plane ground(Eigen::Vector3d(0, 0, 2), 0);  // normal normalised
  EXPECT_DOUBLE_EQ(ground.normal().z(), 1.0);
  EXPECT_DOUBLE_EQ(ground.signedDistance({3, 4, -0.5}), -0.5);
  EXPECT_TRUE(ground.project({3, 4, 5}).isApprox(Eigen::Vector3d(3, 4, 0)));
  const Plane wall(Eigen::Vector3d(1, 0, 0), -2);
  EXPECT_NEAR(ground.angleTo(wall), M_PI / 2, 1e-12);
  EXPECT_NEAR(ground.angleTo(ground.flipped()), M_PI, 1e-12);
  EXPECT_NEAR(ground.unorientedAngleTo(ground.flipped()), 0, 1e-12);
  EXPECT_DOUBLE_EQ(Plane::throughPoint({0, 0, 1}, {5, 5, 3}).offset(), -3);
}

TEST(PlaneDeathTest, ZeroNormalIsABug) {
  EXPECT_DEATH(Plane(Eigen::Vector3d::Zero(), 1), "non-zero normal");
}

}  // namespace
}  // namespace flatland
