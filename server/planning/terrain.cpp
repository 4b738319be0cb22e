#include "planning/terrain.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

namespace flatland::planning {
namespace {

// Polygons steeper than this (|normal z| below it, about 78 degrees) are obstacles standing
// in the columns they cross, not surfaces.
constexpr double kSurfaceMinNormalZ = 0.2;
// Surfaces of one column closer than this are one surface (overlapping map polygons).
constexpr float kSameSurfaceM = 0.02f;
// A grid larger than this (cells) means a corrupt or absurd map, not terrain.
constexpr size_t kMaxGridCells = size_t{4000} * 4000;
// How far, in cells, past a polygon's edge a column centre still takes it as a surface.
constexpr double kSeamFraction = 0.25;

// A polygon crossing a column, before the columns are built.
struct SurfaceItem {
  uint32_t column, polygon;
  float z_m;  // at the column centre
};
struct ObstacleItem {
  uint32_t column;
  ColumnObstacle obstacle;
};

// `items` grouped by column (a counting sort, stable): column c's items are
// [offsets[c], offsets[c + 1]).
template <typename Item>
std::vector<Item> groupByColumn(std::vector<Item> items, size_t columns,
                                std::vector<uint32_t>& offsets) {
  offsets.assign(columns + 1, 0);
  for (const Item& item : items) ++offsets[item.column + 1];
  for (size_t c = 0; c < columns; ++c) offsets[c + 1] += offsets[c];
  std::vector<uint32_t> next(offsets.begin(), offsets.end() - 1);
  std::vector<Item> grouped(items.size());
  for (const Item& item : items) grouped[next[item.column]++] = item;
  return grouped;
}

// The plane's normal, turned to point up.
Eigen::Vector3d upward(const Plane& plane) {
  return plane.normal().z() < 0 ? Eigen::Vector3d(-plane.normal()) : plane.normal();
}

double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

TerrainGrid::TerrainGrid(const Eigen::Vector2d& origin_m, double resolution_m, int nx, int ny,
                         std::vector<uint32_t> surface_offsets, std::vector<ColumnSurface> surfaces,
                         std::vector<uint32_t> obstacle_offsets,
                         std::vector<ColumnObstacle> obstacles)
    : origin_m_(origin_m),
      resolution_m_(resolution_m),
      nx_(nx),
      ny_(ny),
      surface_offsets_(std::move(surface_offsets)),
      surfaces_(std::move(surfaces)),
      obstacle_offsets_(std::move(obstacle_offsets)),
      obstacles_(std::move(obstacles)) {}

std::span<ColumnSurface> TerrainGrid::column(int ix, int iy) {
  if (!contains(ix, iy)) return {};
  const size_t c = static_cast<size_t>(iy) * nx_ + ix;
  return {surfaces_.data() + surface_offsets_[c], surfaces_.data() + surface_offsets_[c + 1]};
}

double TerrainGrid::distanceOutside(const Eigen::Vector2d& xy_m) const {
  const Eigen::Vector2d below = (minCorner() - xy_m).cwiseMax(0.0);
  const Eigen::Vector2d above = (xy_m - maxCorner()).cwiseMax(0.0);
  return (below + above).norm();
}

int TerrainGrid::surfaceNear(int ix, int iy, double z_m, double tolerance_m) const {
  const auto surfaces = column(ix, iy);
  int best = -1;
  double best_dz = tolerance_m;
  for (size_t i = 0; i < surfaces.size(); ++i) {
    const double dz = std::abs(surfaces[i].z_m - z_m);
    if (dz <= best_dz) best = static_cast<int>(i), best_dz = dz;
  }
  return best;
}

int Decomposition::regionAt(const Eigen::Vector3d& p_W, double tolerance_m) const {
  const auto cell = grid.cellAt(p_W.head<2>());
  if (!cell) return -1;
  const int s = grid.surfaceNear(cell->ix, cell->iy, p_W.z(), tolerance_m);
  return s < 0 ? -1 : grid.column(cell->ix, cell->iy)[s].region;
}

std::optional<SurfaceRef> standingSurface(const TerrainGrid& grid, const RobotProfile& robot,
                                          const Eigen::Vector3d& p_W) {
  const auto cell = grid.cellAt(p_W.head<2>());
  if (!cell) return std::nullopt;
  const int reach = static_cast<int>(0.5 * robot.width_m / grid.resolution());
  std::optional<SurfaceRef> best;
  int best_d2 = std::numeric_limits<int>::max();
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      const int d2 = dx * dx + dy * dy;
      const GridCell c{cell->ix + dx, cell->iy + dy};
      if (d2 >= best_d2 || d2 > reach * reach || !grid.contains(c.ix, c.iy)) continue;
      const int s = grid.surfaceNear(c.ix, c.iy, p_W.z(), robot.max_stair_rise_m);
      if (s < 0 || !standable(grid.column(c.ix, c.iy)[s], robot)) continue;
      best = SurfaceRef{c, s};
      best_d2 = d2;
    }
  }
  return best;
}

std::optional<SurfaceRef> neighbourAcrossGap(const TerrainGrid& grid, const RobotProfile& robot,
                                             int ix, int iy, int dx, int dy, double z_m,
                                             double max_dz_m, int max_gap) {
  for (int k = 1; k <= max_gap + 1; ++k) {
    const int jx = ix + k * dx, jy = iy + k * dy;
    if (!grid.contains(jx, jy)) return std::nullopt;
    const int j = grid.surfaceNear(jx, jy, z_m, max_dz_m);
    if (j >= 0 && standable(grid.column(jx, jy)[j], robot)) return SurfaceRef{{jx, jy}, j};
  }
  return std::nullopt;
}

namespace {

// A level polygon through `corners` at the base's height, labelled as ground the robot stands
// on: ground near z = 0, level elsewhere.
TerrainPolygon standingPolygon(const Eigen::Vector3d& base_W,
                               const std::vector<Eigen::Vector3d>& corners, uint64_t id) {
  constexpr double kGroundHeight_m = 0.02;  // the ground seed tolerance of section 5.4
  return {
      id, std::abs(base_W.z()) <= kGroundHeight_m ? Label::kGround : Label::kLevel,
      *ConvexPolygon::fromPoints(Plane::throughPoint(Eigen::Vector3d::UnitZ(), base_W), corners)};
}

}  // namespace

TerrainPolygon footprintPolygon(const Eigen::Vector3d& base_W, double theta_rad,
                                const RobotProfile& robot, uint64_t id) {
  const Eigen::Vector3d forward(std::cos(theta_rad), std::sin(theta_rad), 0);
  const Eigen::Vector3d left(-forward.y(), forward.x(), 0);
  const double l = 0.5 * robot.length_m, w = 0.5 * robot.width_m;
  const std::vector<Eigen::Vector3d> corners = {
      base_W + l * forward + w * left, base_W - l * forward + w * left,
      base_W - l * forward - w * left, base_W + l * forward - w * left};
  return standingPolygon(base_W, corners, id);
}

TerrainPolygon unseenStartPolygon(const Eigen::Vector3d& base_W, double radius_m, uint64_t id) {
  constexpr int kSides = 16;
  std::vector<Eigen::Vector3d> corners;
  for (int k = 0; k < kSides; ++k) {
    const double a = 2 * M_PI * k / kSides;
    corners.push_back(base_W + radius_m * Eigen::Vector3d(std::cos(a), std::sin(a), 0));
  }
  return standingPolygon(base_W, corners, id);
}

double maxStep(const RobotProfile& robot, Label label) {
  return label == Label::kStairs ? robot.max_stair_rise_m : robot.max_step_m;
}

bool standable(const ColumnSurface& s, const RobotProfile& robot) {
  if (s.label == Label::kVertical || s.label == Label::kNone) return false;
  if (s.clearance() < robot.height_m) return false;
  // The planners ask this for every surface they look at: the cosine of the last profile's
  // slope limit is kept (per thread).
  thread_local double slope_deg = std::numeric_limits<double>::quiet_NaN(), min_normal_z = 1;
  if (robot.max_slope_deg != slope_deg) {
    slope_deg = robot.max_slope_deg;
    min_normal_z = std::cos(slope_deg * M_PI / 180);
  }
  return s.normal_W.z() >= min_normal_z;
}

Decomposition decompose(std::span<const TerrainPolygon> polygons, const RobotProfile& robot,
                        double resolution_m) {
  Decomposition out;
  // Extent of the terrain, one cell of margin.
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (const auto& p : polygons) {
    for (const auto& v : p.polygon.vertices3d()) {
      if (!v.allFinite()) continue;
      lo = lo.cwiseMin(v.head<2>());
      hi = hi.cwiseMax(v.head<2>());
    }
  }
  if (!(lo.x() <= hi.x())) return out;
  lo -= Eigen::Vector2d::Constant(resolution_m);
  hi += Eigen::Vector2d::Constant(resolution_m);
  const Eigen::Vector2d size_cells = ((hi - lo) / resolution_m).array().ceil();
  if (size_cells.x() * size_cells.y() > static_cast<double>(kMaxGridCells)) {
    // Keep the part around the origin of the largest plausible size.
    const double half = std::sqrt(static_cast<double>(kMaxGridCells)) * resolution_m / 2;
    lo = lo.cwiseMax(Eigen::Vector2d::Constant(-half));
    hi = hi.cwiseMin(Eigen::Vector2d::Constant(half));
  }
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / resolution_m));
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / resolution_m));
  auto centre = [&](int ix, int iy) {
    return Eigen::Vector2d(lo + resolution_m * Eigen::Vector2d(ix + 0.5, iy + 0.5));
  };
  auto cellRange = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, int& x0, int& y0,
                       int& x1, int& y1) {
    x0 = std::max(0, static_cast<int>(std::floor((a.x() - lo.x()) / resolution_m)));
    y0 = std::max(0, static_cast<int>(std::floor((a.y() - lo.y()) / resolution_m)));
    x1 = std::min(nx - 1, static_cast<int>(std::floor((b.x() - lo.x()) / resolution_m)));
    y1 = std::min(ny - 1, static_cast<int>(std::floor((b.y() - lo.y()) / resolution_m)));
  };

  // The map's polygons are the hulls of their cells' points, a few millimetres inside the cell
  // edges they share: a column whose centre falls in that seam takes the polygons around it.
  const double seam_m = kSeamFraction * resolution_m;
  const Eigen::Vector2d seam = Eigen::Vector2d::Constant(seam_m);

  // OVERLAP sets: which polygons cross which column, as surfaces (their height at the column
  // centre) or as obstacles; compact items, grouped by column afterwards.
  std::vector<SurfaceItem> surface_items;
  std::vector<ObstacleItem> obstacle_items;
  surface_items.reserve(4 * polygons.size());
  std::vector<Eigen::Vector2d> xy;
  for (uint32_t index = 0; index < polygons.size(); ++index) {
    const TerrainPolygon& p = polygons[index];
    const auto& vertices = p.polygon.vertices3d();
    if (vertices.size() < 3) continue;
    const Eigen::Vector3d n = upward(p.polygon.plane());
    xy.clear();
    Eigen::Vector2d a = xy.emplace_back(vertices[0].head<2>()), b = a;
    float z_lo = static_cast<float>(vertices[0].z()), z_hi = z_lo;
    for (size_t i = 1; i < vertices.size(); ++i) {
      xy.emplace_back(vertices[i].head<2>());
      a = a.cwiseMin(xy.back()), b = b.cwiseMax(xy.back());
      z_lo = std::min(z_lo, static_cast<float>(vertices[i].z()));
      z_hi = std::max(z_hi, static_cast<float>(vertices[i].z()));
    }
    int x0, y0, x1, y1;
    if (n.z() >= kSurfaceMinNormalZ) {
      const double offset = p.polygon.plane().normal().z() >= 0 ? p.polygon.plane().offset()
                                                                : -p.polygon.plane().offset();
      cellRange(a - seam, b + seam, x0, y0, x1, y1);
      for (int iy = y0; iy <= y1; ++iy) {
        // The convex projection's span along the band of the seam about the row through the
        // column centres: its edges clipped to the band.
        const double row_y = lo.y() + resolution_m * (iy + 0.5);
        const double band_lo = row_y - seam_m, band_hi = row_y + seam_m;
        double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
        for (size_t i = 0; i < xy.size(); ++i) {
          const Eigen::Vector2d& e0 = xy[i];
          const Eigen::Vector2d& e1 = xy[(i + 1) % xy.size()];
          double t0 = 0, t1 = 1;
          if (e0.y() == e1.y()) {
            if (e0.y() < band_lo || e0.y() > band_hi) continue;
          } else {
            t0 = (band_lo - e0.y()) / (e1.y() - e0.y());
            t1 = (band_hi - e0.y()) / (e1.y() - e0.y());
            if (t0 > t1) std::swap(t0, t1);
            t0 = std::max(t0, 0.0), t1 = std::min(t1, 1.0);
            if (t0 > t1) continue;
          }
          for (const double t : {t0, t1}) {
            const double x = e0.x() + t * (e1.x() - e0.x());
            x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
          }
        }
        if (!(x_lo <= x_hi)) continue;
        const int from = std::max(
            x0, static_cast<int>(std::ceil((x_lo - seam_m - lo.x()) / resolution_m - 0.5)));
        const int to = std::min(
            x1, static_cast<int>(std::floor((x_hi + seam_m - lo.x()) / resolution_m - 0.5)));
        for (int ix = from; ix <= to; ++ix) {
          const Eigen::Vector2d c = centre(ix, iy);
          surface_items.push_back(
              {static_cast<uint32_t>(iy * nx + ix), index,
               static_cast<float>(-(n.x() * c.x() + n.y() * c.y() + offset) / n.z())});
        }
      }
    } else {
      // A wall-like polygon occupies [z_lo, z_hi] in the columns its x-y shadow touches.
      const double reach = 0.5 * resolution_m;
      cellRange(a - Eigen::Vector2d::Constant(reach), b + Eigen::Vector2d::Constant(reach), x0, y0,
                x1, y1);
      for (int iy = y0; iy <= y1; ++iy) {
        for (int ix = x0; ix <= x1; ++ix) {
          const Eigen::Vector2d c = centre(ix, iy);
          double d = std::numeric_limits<double>::infinity();
          for (size_t i = 0; i < xy.size(); ++i)
            d = std::min(d, segmentDistance(c, xy[i], xy[(i + 1) % xy.size()]));
          if (d <= reach)
            obstacle_items.push_back({static_cast<uint32_t>(iy * nx + ix), {z_lo, z_hi}});
        }
      }
    }
  }

  // Columns: surfaces bottom to top (near-duplicates merged), each with its free range.
  const size_t columns = static_cast<size_t>(nx) * ny;
  std::vector<uint32_t> item_offsets, obstacle_offsets;
  surface_items = groupByColumn(std::move(surface_items), columns, item_offsets);
  std::vector<ObstacleItem> obstacles_by_column =
      groupByColumn(std::move(obstacle_items), columns, obstacle_offsets);
  std::vector<ColumnObstacle> obstacles;
  obstacles.reserve(obstacles_by_column.size());
  for (const ObstacleItem& item : obstacles_by_column) obstacles.push_back(item.obstacle);
  std::vector<uint32_t> offsets(columns + 1, 0);
  std::vector<ColumnSurface> surfaces;
  surfaces.reserve(surface_items.size());
  for (size_t c = 0; c < columns; ++c) {
    offsets[c] = static_cast<uint32_t>(surfaces.size());
    const auto begin = surface_items.begin() + item_offsets[c],
               end = surface_items.begin() + item_offsets[c + 1];
    std::sort(begin, end, [](const SurfaceItem& l, const SurfaceItem& r) {
      return l.z_m != r.z_m ? l.z_m < r.z_m : l.polygon < r.polygon;
    });
    const size_t first = surfaces.size();
    for (auto item = begin; item != end; ++item) {
      if (surfaces.size() > first && item->z_m - surfaces.back().z_m < kSameSurfaceM) continue;
      const TerrainPolygon& p = polygons[item->polygon];
      ColumnSurface& s = surfaces.emplace_back();
      s.z_m = item->z_m;
      s.normal_W = upward(p.polygon.plane()).cast<float>();
      s.label = p.label;
      s.polygon_id = p.id;
    }
    const std::span<const ColumnObstacle> standing(obstacles.data() + obstacle_offsets[c],
                                                   obstacles.data() + obstacle_offsets[c + 1]);
    for (size_t k = first; k < surfaces.size(); ++k) {
      ColumnSurface& s = surfaces[k];
      // Anything higher than a step above the surface is an obstacle over it (a stair rise on
      // stairs, whose risers stand under the nose of the tread above).
      const float above = s.z_m + static_cast<float>(maxStep(robot, s.label));
      for (size_t j = k + 1; j < surfaces.size(); ++j) {
        if (surfaces[j].z_m > above) {
          s.ceiling_m = surfaces[j].z_m;
          break;
        }
      }
      for (const ColumnObstacle& ob : standing)
        if (ob.top_m > above) s.ceiling_m = std::min(s.ceiling_m, std::max(ob.bottom_m, s.z_m));
    }
  }
  offsets[columns] = static_cast<uint32_t>(surfaces.size());
  // Each surface's neighbour in the four adjacent columns: the nearest surface there within
  // the largest step the robot makes (-1: none). The flood fill, the aggregation and the
  // adjacency below ask for it, four times per surface each; surfaces are numbered column
  // by column (the grid's order).
  const double link_dz_m = std::max(robot.max_step_m, robot.max_stair_rise_m);
  constexpr int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
  std::vector<int32_t> link(4 * surfaces.size(), -1);
  std::vector<uint32_t> column_of(surfaces.size());
  std::vector<uint8_t> can_stand(surfaces.size());
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const uint32_t c = static_cast<uint32_t>(iy) * nx + ix;
      for (uint32_t i = offsets[c]; i < offsets[c + 1]; ++i) {
        column_of[i] = c;
        can_stand[i] = standable(surfaces[i], robot);
        for (int k = 0; k < 4; ++k) {
          const int jx = ix + kDx[k], jy = iy + kDy[k];
          if (jx < 0 || jy < 0 || jx >= nx || jy >= ny) continue;
          const uint32_t n = static_cast<uint32_t>(jy) * nx + jx;
          double best_dz = link_dz_m;  // ties: the higher surface, as surfaceNear
          for (uint32_t j = offsets[n]; j < offsets[n + 1]; ++j) {
            const double dz = std::abs(static_cast<double>(surfaces[j].z_m) - surfaces[i].z_m);
            if (dz <= best_dz) link[4 * i + k] = static_cast<int32_t>(j), best_dz = dz;
          }
        }
      }
    }
  }
  out.grid = TerrainGrid(lo, resolution_m, nx, ny, std::move(offsets), std::move(surfaces),
                         std::move(obstacle_offsets), std::move(obstacles));
  const TerrainGrid& grid = out.grid;
  const std::span<ColumnSurface> all = out.grid.surfaces();
  // Surface i's neighbour in direction k if within max_dz_m (at most link_dz_m), or -1.
  auto near = [&](uint32_t i, int k, double max_dz_m) {
    const int32_t j = link[4 * i + k];
    return j >= 0 && std::abs(static_cast<double>(all[j].z_m) - all[i].z_m) <= max_dz_m ? j : -1;
  };

  // Flood fill: neighbouring standable surfaces of one label, within a step, and of one
  // ceiling class (open sky or not) form a region; region r's surfaces are
  // members[member_offsets[r], member_offsets[r + 1]).
  std::vector<uint32_t> members, member_offsets{0}, stack;
  members.reserve(all.size());
  auto sameClass = [](const ColumnSurface& a, const ColumnSurface& b) {
    return a.label == b.label && std::isinf(a.ceiling_m) == std::isinf(b.ceiling_m);
  };
  for (uint32_t seed = 0; seed < all.size(); ++seed) {
    if (all[seed].region >= 0 || !can_stand[seed]) continue;
    const int id = static_cast<int>(member_offsets.size() - 1);
    all[seed].region = id;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const uint32_t i = stack.back();
      stack.pop_back();
      members.push_back(i);
      const ColumnSurface& here = all[i];
      for (int k = 0; k < 4; ++k) {
        const int32_t j = near(i, k, maxStep(robot, here.label));
        if (j < 0 || all[j].region >= 0 || !can_stand[j] || !sameClass(here, all[j])) continue;
        all[j].region = id;
        stack.push_back(static_cast<uint32_t>(j));
      }
    }
    member_offsets.push_back(static_cast<uint32_t>(members.size()));
  }
  const size_t flooded = member_offsets.size() - 1;

  // Aggregation: regions of one label that differ only by their upper surface merge, unless
  // the merged region would cover some column twice.
  std::vector<int> parent(flooded);
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto root = [&](int r) {
    while (parent[r] != r) r = parent[r] = parent[parent[r]];
    return r;
  };
  // Each root's flood regions and their surface count.
  std::vector<std::vector<int>> parts(flooded);
  std::vector<size_t> part_surfaces(flooded);
  for (size_t r = 0; r < flooded; ++r) {
    parts[r].push_back(static_cast<int>(r));
    part_surfaces[r] = member_offsets[r + 1] - member_offsets[r];
  }
  // Root pairs found to overlap: they still do after either grows, so each is tested once
  // however long their common boundary.
  std::unordered_set<uint64_t> overlapping;
  // True if roots a and b have surfaces in one column: the smaller one's columns are looked in.
  auto overlap = [&](int a, int b) {
    const uint64_t key = (uint64_t{static_cast<uint32_t>(std::min(a, b))} << 32) |
                         static_cast<uint32_t>(std::max(a, b));
    if (overlapping.count(key)) return true;
    if (part_surfaces[a] > part_surfaces[b]) std::swap(a, b);
    for (const int part : parts[a]) {
      for (uint32_t m = member_offsets[part]; m < member_offsets[part + 1]; ++m) {
        const uint32_t c = column_of[members[m]];
        for (const ColumnSurface& s :
             grid.column(static_cast<int>(c % nx), static_cast<int>(c / nx))) {
          if (s.region >= 0 && root(s.region) == b) {
            overlapping.insert(key);
            return true;
          }
        }
      }
    }
    return false;
  };
  for (size_t r = 0; r < flooded; ++r) {
    for (uint32_t m = member_offsets[r]; m < member_offsets[r + 1]; ++m) {
      const ColumnSurface& here = all[members[m]];
      for (int k = 0; k < 4; ++k) {
        int there_region = -1;
        if (const int32_t j = near(members[m], k, maxStep(robot, here.label)); j >= 0) {
          if (all[j].label == here.label) there_region = all[j].region;
        } else if (here.label == Label::kStairs) {
          // Treads whose riser between them went unseen are one flight, as the stairs
          // planner climbs them.
          const uint32_t c = column_of[members[m]];
          if (const auto next = neighbourAcrossGap(grid, robot, static_cast<int>(c % nx),
                                                   static_cast<int>(c / nx), kDx[k], kDy[k],
                                                   here.z_m, robot.max_stair_rise_m, kMaxGapCells);
              next && grid.column(next->cell.ix, next->cell.iy)[next->index].label == here.label)
            there_region = grid.column(next->cell.ix, next->cell.iy)[next->index].region;
        }
        if (there_region < 0) continue;
        const int a = root(static_cast<int>(r)), b = root(there_region);
        if (a == b || overlap(a, b)) continue;
        parent[b] = a;
        parts[a].insert(parts[a].end(), parts[b].begin(), parts[b].end());
        parts[b].clear();
        part_surfaces[a] += part_surfaces[b];
      }
    }
  }
  // Dense ids for the aggregated regions, statistics and adjacency.
  std::vector<int> dense(flooded, -1);
  for (size_t r = 0; r < flooded; ++r) {
    const int top = root(static_cast<int>(r));
    if (dense[top] < 0) {
      dense[top] = static_cast<int>(out.regions.size());
      out.regions.emplace_back();
      out.regions.back().id = dense[top];
      out.regions.back().min_z_m = std::numeric_limits<double>::infinity();
      out.regions.back().max_z_m = -std::numeric_limits<double>::infinity();
    }
  }
  const double cell_area = resolution_m * resolution_m;
  for (size_t r = 0; r < flooded; ++r) {
    Region& region = out.regions[dense[root(static_cast<int>(r))]];
    for (uint32_t m = member_offsets[r]; m < member_offsets[r + 1]; ++m) {
      ColumnSurface& s = all[members[m]];
      const Eigen::Vector2d c = centre(column_of[members[m]] % nx, column_of[members[m]] / nx);
      s.region = region.id;
      region.label = s.label;
      region.under_ceiling = region.under_ceiling || !std::isinf(s.ceiling_m);
      region.cells += 1;
      region.centroid_W += Eigen::Vector3d(c.x(), c.y(), s.z_m);
      region.min_z_m = std::min(region.min_z_m, static_cast<double>(s.z_m));
      region.max_z_m = std::max(region.max_z_m, static_cast<double>(s.z_m));
    }
  }
  for (Region& region : out.regions) {
    region.area_m2 = region.cells * cell_area;
    region.centroid_W /= static_cast<double>(std::max<size_t>(region.cells, 1));
  }
  for (uint32_t i = 0; i < all.size(); ++i) {
    const ColumnSurface& here = all[i];
    if (here.region < 0) continue;
    for (int k = 0; k < 4; ++k) {
      // The adjacent column's surface when the robot can stand on it (most), else across a gap.
      int other = -1;
      if (const int32_t j = near(i, k, robot.max_stair_rise_m); j >= 0 && can_stand[j]) {
        other = all[j].region;
      } else if (const auto next =
                     neighbourAcrossGap(grid, robot, static_cast<int>(column_of[i] % nx),
                                        static_cast<int>(column_of[i] / nx), kDx[k], kDy[k],
                                        here.z_m, robot.max_stair_rise_m, kMaxGapCells)) {
        other = grid.column(next->cell.ix, next->cell.iy)[next->index].region;
      }
      if (other < 0 || other == here.region) continue;
      auto& list = out.regions[here.region].neighbours;
      if (std::find(list.begin(), list.end(), other) == list.end()) list.push_back(other);
      auto& back = out.regions[other].neighbours;
      if (std::find(back.begin(), back.end(), here.region) == back.end())
        back.push_back(here.region);
    }
  }
  for (Region& region : out.regions) std::sort(region.neighbours.begin(), region.neighbours.end());
  return out;
}

}  // namespace flatland::planning
