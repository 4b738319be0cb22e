#include "core/convex_polygon.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace flatland {
namespace {
double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// A basis (u, v) of the plane with u x v = n, chosen deterministically from n.
void planeBasis(const Eigen::Vector3d& n, Eigen::Vector3d& u, Eigen::Vector3d& v) {
  Eigen::Index axis;
  n.cwiseAbs().minCoeff(&axis);
  u = n.cross(Eigen::Vector3d::Unit(axis)).normalized();
  v = n.cross(u);
}

// Integral of |d(t)| over an edge of length `length` where d is linear from d0 to d1.
double absLinearIntegral(double d0, double d1, double length) {
  if ((d0 >= 0) == (d1 >= 0)) return length * 0.5 * (std::abs(d0) + std::abs(d1));
  const double sum = std::abs(d0) + std::abs(d1);
  return length * 0.5 * (d0 * d0 + d1 * d1) / sum;
}

void dropNonFinite(std::vector<Eigen::Vector2d>& p) {
  p.erase(std::remove_if(p.begin(), p.end(), [](const auto& q) { return !q.allFinite(); }),
          p.end());
}

// The points a hull can have as vertices: all but those strictly inside the polygon of the
// extreme points in eight directions (Akl and Toussaint 1978). A plane patch's inliers are
// mostly interior, so the sort that follows gets a few dozen points instead of hundreds.
// Filters `p` in place.
std::vector<Eigen::Vector2d> hullCandidates(std::vector<Eigen::Vector2d> p) {
  dropNonFinite(p);
  if (p.size() < 16) return p;
  // Extremes along x, y, x + y and x - y, counter-clockwise from +x: the order they follow
  // round the hull.
  std::array<size_t, 8> extreme{};
  std::array<double, 8> reach;
  reach.fill(-std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < p.size(); ++i) {
    const double x = p[i].x(), y = p[i].y();
    const std::array<double, 8> along = {x, x + y, y, y - x, -x, -x - y, -y, x - y};
    for (size_t d = 0; d < along.size(); ++d) {
      if (along[d] > reach[d]) {
        reach[d] = along[d];
        extreme[d] = i;
      }
    }
  }
  // Each edge of the extremes' polygon as a half-plane n.q > c, c moved in by a nanometre so
  // that rounding never drops a point on the boundary. Always eight: a repeated extreme's edge
  // is 0 > -1, which every point passes, so the test below has a fixed length and vectorises.
  constexpr double kMarginM = 1e-9;
  using Array8d = Eigen::Array<double, 8, 1>;
  Array8d nx = Array8d::Zero(), ny = Array8d::Zero(), c = Array8d::Constant(-1);
  size_t edges = 0;
  for (size_t d = 0; d < extreme.size(); ++d) {
    const Eigen::Vector2d& a = p[extreme[d]];
    const Eigen::Vector2d& b = p[extreme[(d + 1) % extreme.size()]];
    if (a == b) continue;
    nx[edges] = a.y() - b.y();  // the edge turned left
    ny[edges] = b.x() - a.x();
    c[edges] = nx[edges] * a.x() + ny[edges] * a.y() + kMarginM * std::hypot(nx[edges], ny[edges]);
    ++edges;
  }
  if (edges < 3) return p;
  // Branch-free: interior and boundary points interleave, so a branch per point mispredicts.
  size_t kept = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const bool outside = (nx * p[i].x() + ny * p[i].y() - c).minCoeff() <= 0;
    p[kept] = p[i];
    kept += outside ? 1 : 0;
  }
  p.resize(kept);
  return p;
}
}  // namespace

std::vector<Eigen::Vector2d> convexHull2d(std::vector<Eigen::Vector2d> points) {
  std::vector<Eigen::Vector2d> p = hullCandidates(std::move(points));
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;

  std::vector<Eigen::Vector2d> hull(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {  // lower hull
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {  // upper hull
    while (k >= t && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  hull.resize(k - 1);  // the last point repeats the first
  return hull;
}

namespace {

// Points in plane coordinates as two columns: of Vector2d points (stride 2) or of floats.
template <typename Real>
using Column = Eigen::Map<const Eigen::Array<Real, Eigen::Dynamic, 1>, 0, Eigen::InnerStride<>>;

// approximateHull2d of the finite points (x[i], y[i]), x spanning [x_min, x_max].
template <typename Real>
std::vector<Eigen::Vector2d> approximateHullOfFinite(Column<Real> x, Column<Real> y, Real x_min,
                                                     Real x_max, double max_error_m) {
  const auto n = static_cast<uint32_t>(x.size());
  auto point = [&](uint32_t i) { return Eigen::Vector2d(x[i], y[i]); };
  const Real width = x_max - x_min;
  if (!(max_error_m > 0) || n < 16 || !(width > 0)) {  // width 0: one vertical line
    std::vector<Eigen::Vector2d> points(n);
    for (uint32_t i = 0; i < n; ++i) points[i] = point(i);
    return convexHull2d(std::move(points));
  }
  const size_t strips =
      std::clamp<size_t>(static_cast<size_t>(std::ceil(width / max_error_m)), 1, n);
  const Real strips_per_m = static_cast<Real>(strips) / width;
  // Each strip's lowest and highest point, and (the chains' ends) the lowest and highest of
  // the leftmost points and of the rightmost. Updated by masks, not branches: whether a
  // point is its strip's lowest so far is a coin toss for a branch predictor (the branches
  // mispredicted every other point).
  struct Extremes {
    Real low_y = std::numeric_limits<Real>::infinity(), high_y = -low_y;
    uint32_t low = 0, high = 0;
    void add(Real y, uint32_t i) {
      const uint32_t lower = 0u - static_cast<uint32_t>(y < low_y);  // all ones or zero
      const uint32_t higher = 0u - static_cast<uint32_t>(y > high_y);
      low ^= (low ^ i) & lower;
      high ^= (high ^ i) & higher;
      low_y = std::min(y, low_y);
      high_y = std::max(y, high_y);
    }
  };
  std::vector<Extremes> strip(strips);
  const auto last_strip = static_cast<int64_t>(strips) - 1;
  Extremes left, right;
  for (uint32_t i = 0; i < n; ++i) {
    const Real xi = x[i], yi = y[i];
    // Through a signed integer: one instruction, where size_t takes a test and a branch.
    const auto k = static_cast<int64_t>((xi - x_min) * strips_per_m);
    strip[std::min(last_strip, k)].add(yi, i);
    if (xi == x_min) left.add(yi, i);
    if (xi == x_max) right.add(yi, i);
  }
  // The lower chain left to right, then the upper chain right to left; a point that does not
  // turn left is dropped, as in convexHull2d (the candidates are already in x order).
  std::vector<Eigen::Vector2d> hull;
  hull.reserve(2 * strips + 4);
  auto chain = [&](uint32_t first, bool upper, uint32_t last) {
    const size_t base = hull.size();
    auto push = [&](const Eigen::Vector2d& q) {
      while (hull.size() >= base + 2 && cross(hull[hull.size() - 2], hull.back(), q) <= 0)
        hull.pop_back();
      if (hull.size() == base || hull.back() != q) hull.push_back(q);
    };
    push(point(first));
    for (size_t k = 0; k < strips; ++k) {
      const Extremes& e = strip[upper ? strips - 1 - k : k];
      if (e.low_y <= e.high_y) push(point(upper ? e.high : e.low));  // else empty
    }
    push(point(last));
  };
  // Each chain ends where the other begins unless the leftmost or rightmost points are a
  // vertical edge.
  chain(left.low, false, right.low);
  if (hull.back() == point(right.high)) hull.pop_back();
  chain(right.high, true, left.high);
  if (hull.size() > 1 && hull.back() == hull.front()) hull.pop_back();
  return hull;
}

}  // namespace

std::vector<Eigen::Vector2d> approximateHull2d(std::vector<Eigen::Vector2d> points,
                                               double max_error_m) {
  dropNonFinite(points);
  if (points.empty()) return points;
  double x_min = points[0].x(), x_max = points[0].x();
  for (const Eigen::Vector2d& q : points) {
    x_min = std::min(x_min, q.x());
    x_max = std::max(x_max, q.x());
  }
  const auto n = static_cast<Eigen::Index>(points.size());
  const Eigen::InnerStride<> stride(2);
  return approximateHullOfFinite<double>({&points[0].x(), n, stride}, {&points[0].y(), n, stride},
                                         x_min, x_max, max_error_m);
}

ConvexPolygon::ConvexPolygon(const Plane& plane, std::vector<Eigen::Vector2d> vertices_2d)
    : plane_(plane), vertices_2d_(std::move(vertices_2d)) {
  planeBasis(plane_.normal(), u_, v_);
  origin_ = -plane_.offset() * plane_.normal();
}

StatusOr<ConvexPolygon> ConvexPolygon::fromPoints(const Plane& plane,
                                                  std::span<const Eigen::Vector3d> points,
                                                  double simplify_tolerance_m) {
  ConvexPolygon polygon(plane, {});
  std::vector<Eigen::Vector2d> projected(points.size());  // non-finite ones stay non-finite
  for (size_t i = 0; i < points.size(); ++i) projected[i] = polygon.toPlane(points[i]);
  return withOutline(std::move(polygon), convexHull2d(std::move(projected)), simplify_tolerance_m);
}

StatusOr<ConvexPolygon> ConvexPolygon::fromPoints(const Plane& plane,
                                                  std::span<const Eigen::Vector3f> points,
                                                  std::span<const uint32_t> indices,
                                                  double max_hull_error_m) {
  ConvexPolygon polygon(plane, {});
  if (indices.empty()) return withOutline(std::move(polygon), {});
  // In float, about the first point: a fit's inliers span a cell, decimetres, where float
  // keeps 10 nm. The pass also takes their range in x, and sums them: a sum that is not
  // finite (a non-finite point, or one so far off that the sum overflows) sends them to the
  // general path, so the strip hull needs no passes of its own.
  const Eigen::Vector3f first = points[indices[0]];
  const Eigen::Vector2d first_2d = polygon.toPlane(first.cast<double>());
  const Eigen::Vector3f u = polygon.u_.cast<float>(), v = polygon.v_.cast<float>();
  const auto n = static_cast<Eigen::Index>(indices.size());
  Eigen::ArrayX2f projected(n, 2);
  float x_min = std::numeric_limits<float>::infinity(), x_max = -x_min, sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3f d = points[indices[i]] - first;
    const float x = u.dot(d), y = v.dot(d);
    projected(i, 0) = x;
    projected(i, 1) = y;
    x_min = std::min(x_min, x);
    x_max = std::max(x_max, x);
    sum += x + y;
  }
  if (!std::isfinite(sum)) {  // in double, as given: the non-finite points are dropped
    std::vector<Eigen::Vector2d> projected_d(indices.size());
    for (size_t i = 0; i < indices.size(); ++i)
      projected_d[i] = polygon.toPlane(points[indices[i]].cast<double>());
    std::vector<Eigen::Vector2d> hull = approximateHull2d(std::move(projected_d), max_hull_error_m);
    return withOutline(std::move(polygon), std::move(hull), max_hull_error_m);
  }
  std::vector<Eigen::Vector2d> hull = approximateHullOfFinite<float>(
      {projected.col(0).data(), n, Eigen::InnerStride<>(1)},
      {projected.col(1).data(), n, Eigen::InnerStride<>(1)}, x_min, x_max, max_hull_error_m);
  for (Eigen::Vector2d& q : hull) q += first_2d;
  // Simplified before the vertices are lifted to 3D, which then happens once, for the few.
  return withOutline(std::move(polygon), std::move(hull), max_hull_error_m);
}

StatusOr<ConvexPolygon> ConvexPolygon::withOutline(ConvexPolygon polygon,
                                                   std::vector<Eigen::Vector2d> hull_2d,
                                                   double tolerance_m) {
  polygon.vertices_2d_ = std::move(hull_2d);
  if (tolerance_m > 0) polygon.simplifyOutline(tolerance_m);
  if (polygon.vertices_2d_.size() < 3) {
    return invalidArgument("convex polygon needs 3 non-collinear finite points, got a hull of " +
                           std::to_string(polygon.vertices_2d_.size()));
  }
  polygon.liftVertices();
  return polygon;
}

void ConvexPolygon::liftVertices() {
  vertices_3d_.clear();
  vertices_3d_.reserve(vertices_2d_.size());
  double twice_area = 0;
  for (size_t i = 0, n = vertices_2d_.size(); i < n; ++i) {
    const auto& a = vertices_2d_[i];
    const auto& b = vertices_2d_[(i + 1) % n];
    twice_area += a.x() * b.y() - b.x() * a.y();
    vertices_3d_.push_back(toWorld(a));
  }
  area_ = 0.5 * twice_area;
  // Area-weighted centroid of the fan triangles (relative to vertex 0 for precision).
  const Eigen::Vector2d o = vertices_2d_[0];
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double fan_twice_area = 0;
  for (size_t i = 1; i + 1 < vertices_2d_.size(); ++i) {
    const Eigen::Vector2d a = vertices_2d_[i] - o;
    const Eigen::Vector2d b = vertices_2d_[i + 1] - o;
    const double w = a.x() * b.y() - b.x() * a.y();
    sum += w * (a + b) / 3.0;
    fan_twice_area += w;
  }
  centroid_ = toWorld(o + sum / fan_twice_area);
}

ConvexPolygon ConvexPolygon::simplified(double tolerance_m) const& {
  return ConvexPolygon(*this).simplified(tolerance_m);
}

ConvexPolygon ConvexPolygon::simplified(double tolerance_m) && {
  if (simplifyOutline(tolerance_m)) liftVertices();
  return std::move(*this);
}

bool ConvexPolygon::simplifyOutline(double tolerance_m) {
  auto& v = vertices_2d_;
  const size_t vertex_count = v.size();
  // Distance of vertex i from the chord of its neighbours: what dropping it cuts off.
  auto cut = [&v](size_t i) {
    const size_t n = v.size();
    const Eigen::Vector2d& a = v[(i + n - 1) % n];
    const Eigen::Vector2d& b = v[(i + 1) % n];
    const Eigen::Vector2d chord = b - a;
    const double length = chord.norm();
    if (length == 0) return 0.0;
    const Eigen::Vector2d d = v[i] - a;
    return std::abs(chord.x() * d.y() - chord.y() * d.x()) / length;
  };
  std::vector<double> cuts(v.size());
  for (size_t i = 0; i < v.size(); ++i) cuts[i] = cut(i);
  while (v.size() > 3) {
    const auto smallest = std::min_element(cuts.begin(), cuts.end());  // the first if tied
    if (*smallest >= tolerance_m) break;
    const auto best = smallest - cuts.begin();
    v.erase(v.begin() + best);
    cuts.erase(smallest);
    // Only the chords of the dropped vertex's neighbours changed.
    const size_t n = v.size(), after = static_cast<size_t>(best) % n, before = (after + n - 1) % n;
    cuts[before] = cut(before);
    cuts[after] = cut(after);
  }
  return v.size() < vertex_count;
}

ConvexPolygon ConvexPolygon::flipped() && {
  // planeBasis(-n) is (-u, v) exactly, and the origin stays: x changes sign, and the mirrored
  // outline runs the other way round. It starts, as a hull does, at its lowest (x, y).
  plane_ = plane_.flipped();
  u_ = -u_;
  for (Eigen::Vector2d& q : vertices_2d_) q.x() = -q.x();
  std::reverse(vertices_2d_.begin(), vertices_2d_.end());
  std::reverse(vertices_3d_.begin(), vertices_3d_.end());
  const auto first = std::min_element(vertices_2d_.begin(), vertices_2d_.end(),
                                      [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
                                        return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
                                      });
  const auto shift = first - vertices_2d_.begin();
  std::rotate(vertices_2d_.begin(), first, vertices_2d_.end());
  std::rotate(vertices_3d_.begin(), vertices_3d_.begin() + shift, vertices_3d_.end());
  return std::move(*this);
}

double ConvexPolygon::perimeter() const {
  double total = 0;
  for (size_t i = 0, n = vertices_2d_.size(); i < n; ++i) {
    total += (vertices_2d_[(i + 1) % n] - vertices_2d_[i]).norm();
  }
  return total;
}

bool ConvexPolygon::containsProjection(const Eigen::Vector3d& point) const {
  constexpr double kEdgeTolerance = 1e-9;  // points on an edge, up to rounding, are inside
  const Eigen::Vector2d q = toPlane(point);
  for (size_t i = 0, n = vertices_2d_.size(); i < n; ++i) {
    const Eigen::Vector2d& a = vertices_2d_[i];
    const Eigen::Vector2d& b = vertices_2d_[(i + 1) % n];
    if (cross(a, b, q) < -kEdgeTolerance * (b - a).norm()) return false;
  }
  return true;
}

double polygonDistance(const ConvexPolygon& a, const ConvexPolygon& b) {
  const bool a_smaller = a.area() <= b.area();
  const ConvexPolygon& smaller = a_smaller ? a : b;
  const Plane& other_plane = (a_smaller ? b : a).plane();
  const std::vector<Eigen::Vector3d>& boundary = smaller.vertices3d();
  double integral = 0, perimeter = 0;
  // Edge by edge from the last vertex round to it, each vertex's distance computed once.
  const Eigen::Vector3d* p0 = &boundary.back();
  double d0 = other_plane.signedDistance(*p0);
  for (const Eigen::Vector3d& p1 : boundary) {
    const double d1 = other_plane.signedDistance(p1);
    const double length = (p1 - *p0).norm();
    integral += absLinearIntegral(d0, d1, length);
    perimeter += length;
    p0 = &p1;
    d0 = d1;
  }
  return integral / perimeter;
}

StatusOr<ConvexPolygon> weightedAverage(std::span<const ConvexPolygon* const> polygons,
                                        std::span<const double> weights, double tolerance_m) {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<double> vertex_weights;
  for (size_t i = 0; i < polygons.size(); ++i) {
    const std::vector<Eigen::Vector3d>& v = polygons[i]->vertices3d();
    vertices.insert(vertices.end(), v.begin(), v.end());
    vertex_weights.insert(vertex_weights.end(), v.size(), weights[i]);
  }
  auto plane = Plane::fit(vertices, vertex_weights);
  if (!plane.ok()) return plane.status();
  return ConvexPolygon::fromPoints(plane->orientedTowards(polygons[0]->plane().normal()), vertices,
                                   tolerance_m);
}

}  // namespace flatland
