// A convex polygon lying on a plane: the 2D convex hull of points projected onto the plane,
// kept in plane coordinates (an orthonormal basis u, v with u x v = normal) with vertices in
// counter-clockwise order seen from the normal's side. Units are those of the points (m).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <vector>

#include "core/plane.h"
#include "core/status.h"

namespace flatland {

// Andrew's monotone chain. Non-finite and duplicate points are dropped and collinear points
// on the boundary are removed. Returns the hull CCW; fewer than 3 points when degenerate.
std::vector<Eigen::Vector2d> convexHull2d(std::vector<Eigen::Vector2d> points);

// The convex hull to within `max_error_m`, in linear time (Bentley, Faust and Preparata
// 1982): x is cut into strips at most that wide, and the monotone chain runs, in strip order
// and without a sort, over the lowest and highest point of each strip and the extremes in x.
// Its vertices are input points, so it lies inside the exact hull, and every point lies
// within `max_error_m` of it. CCW like convexHull2d; the exact hull when max_error_m <= 0.
std::vector<Eigen::Vector2d> approximateHull2d(std::vector<Eigen::Vector2d> points,
                                               double max_error_m);

class ConvexPolygon {
 public:
  // Projects `points` onto `plane` and takes their convex hull, simplified to
  // `simplify_tolerance_m` (simplified(); 0: not). Fails with InvalidArgument when fewer than
  // 3 non-collinear finite points remain (the hull would have no area).
  static StatusOr<ConvexPolygon> fromPoints(const Plane& plane,
                                            std::span<const Eigen::Vector3d> points,
                                            double simplify_tolerance_m = 0);
  // The same for the points of `points` at `indices` (a fit's inliers, without copying them),
  // with the hull traced to within `max_hull_error_m` (approximateHull2d; 0: exact) and then
  // simplified to it (simplified()).
  static StatusOr<ConvexPolygon> fromPoints(const Plane& plane,
                                            std::span<const Eigen::Vector3f> points,
                                            std::span<const uint32_t> indices,
                                            double max_hull_error_m = 0);

  const Plane& plane() const { return plane_; }
  const std::vector<Eigen::Vector2d>& vertices2d() const { return vertices_2d_; }
  const std::vector<Eigen::Vector3d>& vertices3d() const { return vertices_3d_; }
  Eigen::Vector3d toWorld(const Eigen::Vector2d& uv) const {
    return origin_ + u_ * uv.x() + v_ * uv.y();
  }
  Eigen::Vector2d toPlane(const Eigen::Vector3d& point) const {
    const Eigen::Vector3d d = point - origin_;
    return {u_.dot(d), v_.dot(d)};
  }

  // Drops, smallest first, the vertices that lie closer than `tolerance_m` to the chord of
  // their neighbours (keeping at least 3): the result stays convex, lies inside this polygon
  // and within `tolerance_m` of its outline. Hulls of dense inliers carry many such vertices.
  // On a polygon about to be dropped (std::move), it reuses its vertex arrays.
  ConvexPolygon simplified(double tolerance_m) const&;
  ConvexPolygon simplified(double tolerance_m) &&;
  // The same outline on the flipped plane (normal and offset negated): exact, without a hull.
  ConvexPolygon flipped() &&;

  double area() const { return area_; }
  double perimeter() const;
  const Eigen::Vector3d& centroid() const { return centroid_; }  // of the area
  // Signed distance of a point to the polygon's plane.
  double distanceToPlane(const Eigen::Vector3d& point) const {
    return plane_.signedDistance(point);
  }
  // True if the projection of `point` onto the plane falls inside the polygon (edges count).
  bool containsProjection(const Eigen::Vector3d& point) const;

 private:
  ConvexPolygon(const Plane& plane, std::vector<Eigen::Vector2d> vertices_2d);
  // `polygon` with `hull_2d` (a convex hull, CCW) as its outline, simplified to
  // `tolerance_m`; fails below 3 vertices.
  static StatusOr<ConvexPolygon> withOutline(ConvexPolygon polygon,
                                             std::vector<Eigen::Vector2d> hull_2d,
                                             double tolerance_m = 0);
  // simplified() on vertices_2d_ alone; true when it dropped any.
  bool simplifyOutline(double tolerance_m);
  void liftVertices();  // vertices_3d_, area_ and centroid_ from vertices_2d_

  Plane plane_;
  Eigen::Vector3d origin_, u_, v_;
  std::vector<Eigen::Vector2d> vertices_2d_;
  // Derived once: polygons are immutable and these are read in every merge and label pass.
  std::vector<Eigen::Vector3d> vertices_3d_;
  double area_ = 0;
  Eigen::Vector3d centroid_ = Eigen::Vector3d::Zero();
};

// The support-weighted average of polygons (JFR 2009 section 5.3): the plane fitted to all
// their vertices, each weighted by its polygon's weight, facing the first polygon's way, and
// the hull of the vertices projected onto it, simplified to `tolerance_m`. Fails when the
// vertices span no plane or their hull no area.
StatusOr<ConvexPolygon> weightedAverage(std::span<const ConvexPolygon* const> polygons,
                                        std::span<const double> weights, double tolerance_m);

// The polygon "distance" of JFR 2009 section 5.3: the mean absolute distance, along the
// boundary of the smaller polygon (by area), to the plane of the other one, i.e. the line
// integral of |point-to-plane distance| divided by the perimeter. Exact for straight edges.
double polygonDistance(const ConvexPolygon& a, const ConvexPolygon& b);

}  // namespace flatland
