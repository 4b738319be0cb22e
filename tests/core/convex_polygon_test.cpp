#include "core/convex_polygon.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace flatland {
namespace {

const Plane kGround(Eigen::Vector3d::UnitZ(), 0);

std::vector<Eigen::Vector3d> squareWithInterior(double side, double z) {
  std::vector<Eigen::Vector3d> pts = {{0, 0, z}, {side, 0, z}, {side, side, z}, {0, side, z}};
  for (int i = 1; i < 10; ++i) pts.emplace_back(side * i / 10.0, side * (10 - i) / 20.0, z);
  pts.emplace_back(side / 2, 0, z);  // collinear with an edge
  pts.emplace_back(0, 0, z);         // duplicate
  return pts;
}

TEST(ConvexHullTest, DropsInteriorCollinearDuplicateAndNaN) {
  std::vector<Eigen::Vector2d> pts = {{0, 0}, {1, 0},     {0.5, 0}, {1, 1},
                                      {0, 1}, {0.5, 0.5}, {0, 0},   {std::nan(""), 0.2}};
  const auto hull = convexHull2d(pts);
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_TRUE(hull[0].isApprox(Eigen::Vector2d(0, 0)));
  EXPECT_TRUE(hull[1].isApprox(Eigen::Vector2d(1, 0)));  // counter-clockwise
  EXPECT_TRUE(hull[2].isApprox(Eigen::Vector2d(1, 1)));
}

TEST(ConvexHullTest, DegenerateInputs) {
  EXPECT_TRUE(convexHull2d({}).empty());
  const std::vector<Eigen::Vector2d> same = {{1, 1}, {1, 1}, {1, 1}};
  EXPECT_EQ(convexHull2d(same).size(), 1u);
  const std::vector<Eigen::Vector2d> line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  EXPECT_EQ(convexHull2d(line).size(), 2u);
}

// Large sets take the extreme-point prefilter: the result must still be the hull, i.e. a
// strictly convex counter-clockwise polygon of input points that contains every input point.
TEST(ConvexHullTest, ManyPointsGiveTheExactHullIncludingBoundaryPoints) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.01);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Eigen::Vector2d> pts;
    // A rotated, shifted grid (its boundary rows are collinear hull candidates) and a noisy disc.
    const double a = 0.1 * trial;
    const Eigen::Rotation2Dd R(a);
    const Eigen::Vector2d shift(100.0 * trial, -37.5);
    for (int i = 0; i <= 12; ++i)
      for (int j = 0; j <= 7; ++j) pts.push_back(shift + R * Eigen::Vector2d(0.01 * i, 0.01 * j));
    for (int k = 0; k < 200; ++k) {
      const double t = 2 * M_PI * k / 200;
      pts.push_back(shift + Eigen::Vector2d(0.06, 0.035) +
                    (0.05 + noise(rng)) * Eigen::Vector2d(std::cos(t), std::sin(t)));
    }
    const auto hull = convexHull2d(pts);
    ASSERT_GE(hull.size(), 3u);
    const size_t n = hull.size();
    for (size_t i = 0; i < n; ++i) {
      EXPECT_NE(std::find(pts.begin(), pts.end(), hull[i]), pts.end()) << "not an input point";
      const Eigen::Vector2d e = hull[(i + 1) % n] - hull[i];
      const Eigen::Vector2d f = hull[(i + 2) % n] - hull[(i + 1) % n];
      EXPECT_GT(e.x() * f.y() - e.y() * f.x(), 0) << "not strictly convex at " << i;
      for (const auto& q : pts) {
        const Eigen::Vector2d d = q - hull[i];
        ASSERT_GE(e.x() * d.y() - e.y() * d.x(), -1e-9 * e.norm()) << "point outside the hull";
      }
    }
  }
}

// The strip hull: a convex polygon of input points inside the exact hull, within the error
// bound of every point; on a grid (vertical left and right edges) exactly its corners.
TEST(ConvexHullTest, ApproximateHullIsWithinItsBoundOfEveryPoint) {
  std::vector<Eigen::Vector2d> grid;
  for (int i = 0; i <= 12; ++i)
    for (int j = 0; j <= 7; ++j) grid.emplace_back(0.01 * i, 0.01 * j);
  const std::vector<Eigen::Vector2d> corners = {{0, 0}, {0.12, 0}, {0.12, 0.07}, {0, 0.07}};
  EXPECT_EQ(approximateHull2d(grid, 0.005), corners);

  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.004);
  std::uniform_real_distribution<double> uniform(-0.06, 0.06);
  constexpr double kMaxErrorM = 0.0025;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Rotation2Dd R(0.1 * trial);
    const Eigen::Vector2d shift(10.0 * trial, -3.5);
    std::vector<Eigen::Vector2d> pts;
    for (int k = 0; k < 150; ++k) {
      const Eigen::Vector2d q(uniform(rng), 0.5 * uniform(rng) + noise(rng));
      pts.push_back(shift + R * q);
    }
    pts.emplace_back(std::nan(""), 0);
    const auto exact = convexHull2d(pts);
    EXPECT_EQ(approximateHull2d(pts, 0), exact);
    const auto hull = approximateHull2d(pts, kMaxErrorM);
    ASSERT_GE(hull.size(), 3u);
    const size_t n = hull.size();
    for (size_t i = 0; i < n; ++i) {
      EXPECT_NE(std::find(pts.begin(), pts.end(), hull[i]), pts.end()) << "not an input point";
      const Eigen::Vector2d e = hull[(i + 1) % n] - hull[i];
      const Eigen::Vector2d f = hull[(i + 2) % n] - hull[(i + 1) % n];
      EXPECT_GT(e.x() * f.y() - e.y() * f.x(), 0) << "not strictly convex at " << i;
    }
    // Areas and perimeter through ConvexPolygon, on the ground plane (x, y as they are).
    auto polygon = [](const std::vector<Eigen::Vector2d>& outline) {
      std::vector<Eigen::Vector3d> corners;
      for (const auto& v : outline) corners.emplace_back(v.x(), v.y(), 0);
      return ConvexPolygon::fromPoints(kGround, corners).value();
    };
    const ConvexPolygon exact_polygon = polygon(exact), approximate_polygon = polygon(hull);
    // Every point within the bound of each edge's inner side (so of the polygon).
    for (const auto& q : pts) {
      if (!q.allFinite()) continue;
      double outside_m = 0;
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d e = hull[(i + 1) % n] - hull[i];
        const Eigen::Vector2d d = q - hull[i];
        outside_m = std::max(outside_m, -(e.x() * d.y() - e.y() * d.x()) / e.norm());
      }
      ASSERT_LE(outside_m, kMaxErrorM) << "trial " << trial;
    }
    EXPECT_LE(approximate_polygon.area(), exact_polygon.area() + 1e-12);
    EXPECT_GE(approximate_polygon.area(),
              exact_polygon.area() - kMaxErrorM * exact_polygon.perimeter());
  }
}

TEST(ConvexPolygonTest, SquareMeasures) {
  const auto poly = ConvexPolygon::fromPoints(kGround, squareWithInterior(2.0, 0.3));
  ASSERT_TRUE(poly.ok());
  EXPECT_EQ(poly->vertices2d().size(), 4u);
  EXPECT_NEAR(poly->area(), 4.0, 1e-12);  // positive: CCW seen from the normal
  EXPECT_NEAR(poly->perimeter(), 8.0, 1e-12);
  EXPECT_TRUE(poly->centroid().isApprox(Eigen::Vector3d(1, 1, 0), 1e-12));  // on the plane
  for (const auto& v : poly->vertices3d()) EXPECT_NEAR(v.z(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(poly->distanceToPlane({5, 5, 0.25}), 0.25);
  EXPECT_TRUE(poly->containsProjection({1.5, 0.5, 9}));
  EXPECT_FALSE(poly->containsProjection({2.5, 0.5, 0}));
}

// `count` points of the cube [-1, 1]^3 projected onto `plane`.
std::vector<Eigen::Vector3d> randomPointsOn(const Plane& plane, int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < count; ++i) points.push_back(plane.project({u(rng), u(rng), u(rng)}));
  return points;
}

TEST(ConvexPolygonTest, TiltedPlaneKeepsCcwAndArea) {
  const Plane tilted(Eigen::Vector3d(1, 1, 1), -1);
  const std::vector<Eigen::Vector3d> pts = randomPointsOn(tilted, 200, 3);
  const auto poly = ConvexPolygon::fromPoints(tilted, pts);
  ASSERT_TRUE(poly.ok());
  EXPECT_GT(poly->area(), 0);
  for (const auto& v : poly->vertices3d()) EXPECT_NEAR(tilted.signedDistance(v), 0, 1e-12);
  for (const auto& p : pts) EXPECT_TRUE(poly->containsProjection(p + 1e-9 * tilted.normal()));
}

// Flipping keeps the outline and gives the polygon a hull of its vertices on the flipped
// plane would: the same vertices, in the same order, counter-clockwise about the new normal.
TEST(ConvexPolygonTest, FlippedIsTheHullOfItsVerticesOnTheFlippedPlane) {
  const Plane tilted(Eigen::Vector3d(0.3, -1, 0.8), 0.4);
  const std::vector<Eigen::Vector3d> pts = randomPointsOn(tilted, 100, 5);
  const auto poly = ConvexPolygon::fromPoints(tilted, pts);
  ASSERT_TRUE(poly.ok());
  const auto rebuilt = ConvexPolygon::fromPoints(tilted.flipped(), poly->vertices3d());
  ASSERT_TRUE(rebuilt.ok());
  const ConvexPolygon flipped = ConvexPolygon(*poly).flipped();
  EXPECT_TRUE(flipped.plane().normal().isApprox(-tilted.normal()));
  EXPECT_NEAR(flipped.plane().offset(), -tilted.offset(), 1e-15);
  ASSERT_EQ(flipped.vertices2d().size(), rebuilt->vertices2d().size());
  for (size_t i = 0; i < flipped.vertices2d().size(); ++i) {
    EXPECT_TRUE(flipped.vertices2d()[i].isApprox(rebuilt->vertices2d()[i], 1e-12)) << i;
    EXPECT_TRUE(flipped.vertices3d()[i].isApprox(rebuilt->vertices3d()[i], 1e-12)) << i;
    EXPECT_TRUE(flipped.toWorld(flipped.vertices2d()[i]).isApprox(flipped.vertices3d()[i], 1e-12));
  }
  EXPECT_NEAR(flipped.area(), poly->area(), 1e-12);
  EXPECT_GT(flipped.area(), 0);
  EXPECT_TRUE(flipped.centroid().isApprox(poly->centroid(), 1e-12));
}

// The hull of a fit's inliers, taken by index from float points, is the hull of those points
// in double: the points left out (here the outer ring) do not count.
TEST(ConvexPolygonTest, FromPointsAtIndicesTakesOnlyThosePoints) {
  std::vector<Eigen::Vector3f> cloud;
  std::vector<uint32_t> inner;
  std::vector<Eigen::Vector3d> inner_points;
  for (int i = 0; i < 40; ++i) {
    const double angle = 2 * M_PI * i / 40;
    const double radius = i % 2 == 0 ? 0.05 : 0.02;  // every other point on the outer ring
    cloud.emplace_back(static_cast<float>(1 + radius * std::cos(angle)),
                       static_cast<float>(-2 + radius * std::sin(angle)), 0.5f);
    if (i % 2 == 1) {
      inner.push_back(static_cast<uint32_t>(i));
      inner_points.push_back(cloud.back().cast<double>());
    }
  }
  const Plane plane(Eigen::Vector3d::UnitZ(), -0.5);
  const auto by_index = ConvexPolygon::fromPoints(plane, cloud, inner);
  const auto copied = ConvexPolygon::fromPoints(plane, inner_points);
  ASSERT_TRUE(by_index.ok() && copied.ok());
  EXPECT_EQ(by_index->vertices2d(), copied->vertices2d());
  EXPECT_EQ(by_index->vertices2d().size(), 20u);
  EXPECT_NEAR(by_index->area(), 20 * 0.5 * 0.02 * 0.02 * std::sin(2 * M_PI / 20), 1e-6);
  EXPECT_FALSE(ConvexPolygon::fromPoints(plane, cloud, std::vector<uint32_t>{0, 1}).ok());
}

// A cell's inliers are projected in float about the first one: on a tilted plane 30 m from
// the origin, the hull is that of the same points in double to within a micrometre.
TEST(ConvexPolygonTest, FromFloatPointsFarFromTheOriginIsTheHullInDouble) {
  const Eigen::Vector3d cell_m(30, -12, 4);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.2, -0.5, 1).normalized();
  const Plane tilted = Plane::throughPoint(normal, cell_m);
  std::vector<Eigen::Vector3f> cloud;
  std::vector<Eigen::Vector3d> cloud_d;
  std::vector<uint32_t> all;
  for (const Eigen::Vector3d& offset : randomPointsOn(Plane(normal, 0), 300, 7)) {
    // A 10 cm patch about the cell's point, as float.
    cloud.push_back((cell_m + 0.05 * offset).cast<float>());
    cloud_d.push_back(cloud.back().cast<double>());
    all.push_back(static_cast<uint32_t>(all.size()));
  }
  const auto in_float = ConvexPolygon::fromPoints(tilted, cloud, all);
  const auto in_double = ConvexPolygon::fromPoints(tilted, cloud_d);
  ASSERT_TRUE(in_float.ok() && in_double.ok());
  ASSERT_EQ(in_float->vertices2d().size(), in_double->vertices2d().size());
  for (size_t i = 0; i < in_float->vertices2d().size(); ++i) {
    EXPECT_LT((in_float->vertices2d()[i] - in_double->vertices2d()[i]).norm(), 1e-6) << i;
  }
  EXPECT_NEAR(in_float->area(), in_double->area(), 1e-8);
  // Traced by strips in float (and simplified) to 2.5 mm: inside the exact hull, short of it
  // by at most the strips' and the simplification's error along its outline.
  constexpr double kToleranceM = 0.0025;
  const auto traced = ConvexPolygon::fromPoints(tilted, cloud, all, kToleranceM);
  ASSERT_TRUE(traced.ok());
  EXPECT_LT(traced->vertices2d().size(), in_double->vertices2d().size());
  EXPECT_LE(traced->area(), in_double->area() + 1e-9);
  EXPECT_GE(traced->area(), in_double->area() - 2 * kToleranceM * in_double->perimeter());
  for (const Eigen::Vector3d& v : traced->vertices3d())
    EXPECT_NEAR(tilted.signedDistance(v), 0, 1e-9);
  // A non-finite point among them, even the first, is dropped.
  std::vector<uint32_t> with_nan = {static_cast<uint32_t>(cloud.size())};
  with_nan.insert(with_nan.end(), all.begin(), all.end());
  cloud.push_back(Eigen::Vector3f::Constant(std::nanf("")));
  const auto without_nan = ConvexPolygon::fromPoints(tilted, cloud, with_nan);
  ASSERT_TRUE(without_nan.ok());
  EXPECT_EQ(without_nan->vertices2d(), in_double->vertices2d());
}

// One square seen twice, 1 cm apart, with supports 1 and 3: the plane lies at the weighted
// height and faces the first polygon's way; the outline is the square's. Without weight,
// there is no plane.
TEST(ConvexPolygonTest, WeightedAverageFitsThePlaneBySupport) {
  auto square = [](double x0, double z, const Eigen::Vector3d& normal) {
    const std::vector<Eigen::Vector3d> corners = {
        {x0, 0, z}, {x0 + 1, 0, z}, {x0 + 1, 1, z}, {x0, 1, z}};
    return *ConvexPolygon::fromPoints(Plane::throughPoint(normal, corners[0]), corners);
  };
  const ConvexPolygon a = square(0, 0, -Eigen::Vector3d::UnitZ());
  const ConvexPolygon b = square(0, 0.01, Eigen::Vector3d::UnitZ());
  const std::array<const ConvexPolygon*, 2> both = {&a, &b};
  const auto average = weightedAverage(both, std::array<double, 2>{1, 3}, 0.005);
  ASSERT_TRUE(average.ok()) << average.status().toString();
  EXPECT_TRUE(average->plane().normal().isApprox(-Eigen::Vector3d::UnitZ(), 1e-9));
  EXPECT_NEAR(average->centroid().z(), 0.0075, 1e-9);
  EXPECT_NEAR(average->area(), 1, 1e-9);
  EXPECT_EQ(average->vertices3d().size(), 4u);
  const std::array<const ConvexPolygon*, 1> one = {&b};
  EXPECT_TRUE(weightedAverage(one, std::array<double, 1>{1}, 0).ok());
  EXPECT_FALSE(weightedAverage(one, std::array<double, 1>{0}, 0).ok());
}

TEST(ConvexPolygonTest, DegenerateInputsFail) {
  const std::vector<Eigen::Vector3d> collinear = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_FALSE(ConvexPolygon::fromPoints(kGround, collinear).ok());
  const std::vector<Eigen::Vector3d> vertical_line = {{0, 0, 0}, {0, 0, 1}, {0, 0, 2}};
  EXPECT_FALSE(ConvexPolygon::fromPoints(kGround, vertical_line).ok());  // projects to a point
  const double nan = std::nan("");
  const std::vector<Eigen::Vector3d> nans = {{nan, 0, 0}, {1, nan, 0}, {0, 1, 0}};
  EXPECT_FALSE(ConvexPolygon::fromPoints(kGround, nans).ok());
}

TEST(PolygonDistanceTest, ParallelPlanesGiveTheirGap) {
  const auto a = ConvexPolygon::fromPoints(kGround, squareWithInterior(1.0, 0));
  const Plane raised(Eigen::Vector3d::UnitZ(), -0.015);
  const auto b = ConvexPolygon::fromPoints(raised, squareWithInterior(2.0, 0.015));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(polygonDistance(*a, *b), 0.015, 1e-12);
  EXPECT_NEAR(polygonDistance(*b, *a), 0.015, 1e-12);  // symmetric: uses the smaller one
}

TEST(PolygonDistanceTest, CrossingPlanesIntegrateAbsoluteDistance) {
  // Unit square on z=0 against the plane z = x - 0.5: distance along the boundary is
  // |x - 0.5| / sqrt(2). Edges y=0 and y=1 contribute 1/4 each, x=0 and x=1 1/2 each,
  // so the mean over the perimeter 4 is (1.5 / sqrt(2)) / 4.
  const auto square = ConvexPolygon::fromPoints(kGround, squareWithInterior(1.0, 0));
  const Plane slope(Eigen::Vector3d(-1, 0, 1), 0.5);
  std::vector<Eigen::Vector3d> big;
  for (double x = -3; x <= 3; x += 1) {
    for (double y = -3; y <= 3; y += 1) big.push_back(slope.project({x, y, 0}));
  }
  const auto other = ConvexPolygon::fromPoints(slope, big);
  ASSERT_TRUE(square.ok() && other.ok());
  EXPECT_NEAR(polygonDistance(*square, *other), 1.5 / std::sqrt(2.0) / 4.0, 1e-12);
}

// The hull of dense noisy inliers of a 10 cm square has many vertices a few millimetres off
// the square's outline; simplifying at 5 mm keeps its shape with far fewer.
TEST(ConvexPolygonTest, SimplifiedDropsNearlyCollinearVerticesOnly) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 0.1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 2000; ++i) points.emplace_back(u(rng), u(rng), 0);
  const auto hull = ConvexPolygon::fromPoints(kGround, points);
  ASSERT_TRUE(hull.ok());
  const ConvexPolygon simple = hull->simplified(0.005);
  std::printf("hull %zu vertices -> %zu, area %.5f -> %.5f m^2\n", hull->vertices3d().size(),
              simple.vertices3d().size(), hull->area(), simple.area());
  EXPECT_GT(hull->vertices3d().size(), 10u);
  EXPECT_LE(simple.vertices3d().size(), 8u);
  EXPECT_GE(simple.vertices3d().size(), 4u);
  // Inside the hull, and the area lost is at most a tolerance-wide strip along the outline.
  for (const auto& v : simple.vertices3d()) EXPECT_TRUE(hull->containsProjection(v));
  EXPECT_LE(simple.area(), hull->area() + 1e-12);
  EXPECT_GE(simple.area(), hull->area() - 0.005 * hull->perimeter());
  // A triangle has nothing to drop; zero tolerance changes nothing.
  EXPECT_EQ(hull->simplified(0).vertices3d().size(), hull->vertices3d().size());
}

}  // namespace
}  // namespace flatland
