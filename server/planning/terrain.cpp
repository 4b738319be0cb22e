#include "planning/terrain.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <queue>

namespace flatland::planning {
namespace {

// Polygons steeper than this (|normal z| below it, about 78 degrees) are obstacles standing
// in the columns they cross, not surfaces.
constexpr double kSurfaceMinNormalZ = 0.2;
// Surfaces of one column closer than this are one surface (overlapping map polygons).
constexpr float kSameSurfaceM = 0.02f;
// A grid larger than this (cells) means a corrupt or absurd map, not terrain.
constexpr size_t kMaxGridCells = size_t{4000} * 4000;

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

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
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

TerrainPolygon footprintPolygon(const Eigen::Vector3d& base_W, double theta_rad,
                                const RobotProfile& robot, uint64_t id) {
  constexpr double kGroundHeight_m = 0.02;  // the ground seed tolerance of section 5.4
  const Eigen::Vector3d forward(std::cos(theta_rad), std::sin(theta_rad), 0);
  const Eigen::Vector3d left(-forward.y(), forward.x(), 0);
  const double l = 0.5 * robot.length_m, w = 0.5 * robot.width_m;
  const std::vector<Eigen::Vector3d> corners = {
      base_W + l * forward + w * left, base_W - l * forward + w * left,
      base_W - l * forward - w * left, base_W + l * forward - w * left};
  return {
      id, std::abs(base_W.z()) <= kGroundHeight_m ? Label::kGround : Label::kLevel,
      *ConvexPolygon::fromPoints(Plane::throughPoint(Eigen::Vector3d::UnitZ(), base_W), corners)};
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
      // The x-y projection keeps the vertex order, reversed when seen from below.
      const double orientation = p.polygon.plane().normal().z() >= 0 ? 1 : -1;
      const double offset = p.polygon.plane().normal().z() >= 0 ? p.polygon.plane().offset()
                                                                : -p.polygon.plane().offset();
      cellRange(a, b, x0, y0, x1, y1);
      for (int iy = y0; iy <= y1; ++iy) {
        for (int ix = x0; ix <= x1; ++ix) {
          const Eigen::Vector2d c = centre(ix, iy);
          bool inside = true;
          for (size_t i = 0; i < xy.size() && inside; ++i) {
            const Eigen::Vector2d& e0 = xy[i];
            const Eigen::Vector2d& e1 = xy[(i + 1) % xy.size()];
            inside = orientation * cross2(e1 - e0, c - e0) >= -1e-12;
          }
          if (!inside) continue;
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
  out.grid = TerrainGrid(lo, resolution_m, nx, ny, std::move(offsets), std::move(surfaces),
                         std::move(obstacle_offsets), std::move(obstacles));
  TerrainGrid& grid = out.grid;

  // Flood fill: neighbouring standable surfaces of one label, within a step, and of one
  // ceiling class (open sky or not) form a region.
  struct Node {
    int ix, iy, s;
  };
  std::vector<std::vector<Node>> members;
  auto sameClass = [](const ColumnSurface& a, const ColumnSurface& b) {
    return a.label == b.label && std::isinf(a.ceiling_m) == std::isinf(b.ceiling_m);
  };
  constexpr int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      auto column = grid.column(ix, iy);
      for (int s = 0; s < static_cast<int>(column.size()); ++s) {
        if (column[s].region >= 0 || !standable(column[s], robot)) continue;
        const int id = static_cast<int>(members.size());
        members.emplace_back();
        std::vector<Node> stack{{ix, iy, s}};
        column[s].region = id;
        while (!stack.empty()) {
          const Node node = stack.back();
          stack.pop_back();
          members[id].push_back(node);
          const ColumnSurface& here = grid.column(node.ix, node.iy)[node.s];
          for (int k = 0; k < 4; ++k) {
            const int jx = node.ix + kDx[k], jy = node.iy + kDy[k];
            auto next = grid.column(jx, jy);
            const int j = grid.surfaceNear(jx, jy, here.z_m, maxStep(robot, here.label));
            if (j < 0 || next[j].region >= 0 || !standable(next[j], robot) ||
                !sameClass(here, next[j]))
              continue;
            next[j].region = id;
            stack.push_back({jx, jy, j});
          }
        }
      }
    }
  }

  // Aggregation: regions of one label that differ only by their upper surface merge, unless
  // the merged region would cover some column twice.
  std::vector<int> parent(members.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto root = [&](int r) {
    while (parent[r] != r) r = parent[r] = parent[parent[r]];
    return r;
  };
  // The sorted columns of each (aggregated) region, built when a merge first asks.
  std::vector<std::vector<uint32_t>> columns_of(members.size());
  auto columnsOf = [&](int r) -> std::vector<uint32_t>& {
    if (columns_of[r].empty()) {
      for (const Node& n : members[r]) columns_of[r].push_back(n.iy * nx + n.ix);
      std::sort(columns_of[r].begin(), columns_of[r].end());
    }
    return columns_of[r];
  };
  auto overlap = [&](int a, int b) {
    const auto &ca = columnsOf(a), &cb = columnsOf(b);
    size_t i = 0, j = 0;
    while (i < ca.size() && j < cb.size()) {
      if (ca[i] == cb[j]) return true;
      ca[i] < cb[j] ? ++i : ++j;
    }
    return false;
  };
  for (size_t r = 0; r < members.size(); ++r) {
    for (const Node& n : members[r]) {
      const ColumnSurface& here = grid.column(n.ix, n.iy)[n.s];
      for (int k = 0; k < 4; ++k) {
        const int jx = n.ix + kDx[k], jy = n.iy + kDy[k];
        const int j = grid.surfaceNear(jx, jy, here.z_m, maxStep(robot, here.label));
        if (j < 0) continue;
        const ColumnSurface& there = grid.column(jx, jy)[j];
        if (there.region < 0 || there.label != here.label) continue;
        const int a = root(static_cast<int>(r)), b = root(there.region);
        if (a == b || overlap(a, b)) continue;
        parent[b] = a;
        std::vector<uint32_t> merged;
        std::merge(columns_of[a].begin(), columns_of[a].end(), columns_of[b].begin(),
                   columns_of[b].end(), std::back_inserter(merged));
        columns_of[a] = std::move(merged);
        columns_of[b].clear();
      }
    }
  }
  // Dense ids for the aggregated regions, statistics and adjacency.
  std::vector<int> dense(members.size(), -1);
  for (size_t r = 0; r < members.size(); ++r) {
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
  for (size_t r = 0; r < members.size(); ++r) {
    Region& region = out.regions[dense[root(static_cast<int>(r))]];
    for (const Node& n : members[r]) {
      ColumnSurface& s = grid.column(n.ix, n.iy)[n.s];
      s.region = region.id;
      region.label = s.label;
      region.under_ceiling = region.under_ceiling || !std::isinf(s.ceiling_m);
      region.cells += 1;
      region.centroid_W += Eigen::Vector3d(centre(n.ix, n.iy).x(), centre(n.ix, n.iy).y(), s.z_m);
      region.min_z_m = std::min(region.min_z_m, static_cast<double>(s.z_m));
      region.max_z_m = std::max(region.max_z_m, static_cast<double>(s.z_m));
    }
  }
  for (Region& region : out.regions) {
    region.area_m2 = region.cells * cell_area;
    region.centroid_W /= static_cast<double>(std::max<size_t>(region.cells, 1));
  }
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      for (const ColumnSurface& here : grid.column(ix, iy)) {
        if (here.region < 0) continue;
        for (int k = 0; k < 4; ++k) {
          const auto next = neighbourAcrossGap(grid, robot, ix, iy, kDx[k], kDy[k], here.z_m,
                                               robot.max_stair_rise_m, kMaxGapCells);
          if (!next) continue;
          const int other = grid.column(next->cell.ix, next->cell.iy)[next->index].region;
          if (other < 0 || other == here.region) continue;
          auto& list = out.regions[here.region].neighbours;
          if (std::find(list.begin(), list.end(), other) == list.end()) list.push_back(other);
          auto& back = out.regions[other].neighbours;
          if (std::find(back.begin(), back.end(), here.region) == back.end())
            back.push_back(here.region);
        }
      }
    }
  }
  for (Region& region : out.regions) std::sort(region.neighbours.begin(), region.neighbours.end());
  return out;
}

}  // namespace flatland::planning
