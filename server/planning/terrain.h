// Terrain decomposition (JFR 2009 section 6.2). The labelled polygons are rasterised onto an
// x-y grid (each column's OVERLAP set); every column keeps the surfaces crossing it, bottom to
// top, with the free range above each (up to the lowest obstacle: a ceiling, an overhang, a
// wall standing in the column). Surfaces the robot can stand on (a walkable label, a slope
// it can walk, the clearance it needs) are flood-filled into regions of one label, regions
// differing only by their upper surface (open sky or a high ceiling) are aggregated unless
// that would make a region's x-y projection overlap itself, and the region adjacency graph
// is built. Frame W, z up; metres.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "core/convex_polygon.h"
#include "core/label.h"
#include "planning/robot_profile.h"

namespace flatland::planning {

// One map polygon as the planner sees it.
struct TerrainPolygon {
  uint64_t id = 0;
  Label label = Label::kUnknown;
  ConvexPolygon polygon;
};

// A surface crossing one grid column.
struct ColumnSurface {
  float z_m = 0;                                             // height at the column centre
  float ceiling_m = std::numeric_limits<float>::infinity();  // lowest obstacle above
  Eigen::Vector3f normal_W = Eigen::Vector3f::UnitZ();       // unit, z >= 0
  Label label = Label::kUnknown;
  uint64_t polygon_id = 0;
  int32_t region = -1;  // -1: the robot cannot stand here
  float clearance() const { return ceiling_m - z_m; }
};

// A wall-like polygon's vertical extent in a column it stands in.
struct ColumnObstacle {
  float bottom_m = 0, top_m = 0;
};

// Grid cell (ix, iy) of a column; ix along x.
struct GridCell {
  int ix = 0, iy = 0;
  friend bool operator==(const GridCell&, const GridCell&) = default;
};

class TerrainGrid {
 public:
  TerrainGrid() = default;
  TerrainGrid(const Eigen::Vector2d& origin_m, double resolution_m, int nx, int ny,
              std::vector<uint32_t> surface_offsets, std::vector<ColumnSurface> surfaces,
              std::vector<uint32_t> obstacle_offsets, std::vector<ColumnObstacle> obstacles);

  double resolution() const { return resolution_m_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  bool contains(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < nx_ && iy < ny_; }
  // `xy_m` in grid units: cells from the grid's min corner.
  Eigen::Vector2d toGrid(const Eigen::Vector2d& xy_m) const {
    return (xy_m - origin_m_) / resolution_m_;
  }
  // Inline: the execution cost asks for every footprint sample of every pose.
  std::optional<GridCell> cellAtGrid(const Eigen::Vector2d& g) const {
    if (!(g.x() >= 0 && g.y() >= 0 && g.x() < nx_ && g.y() < ny_)) return std::nullopt;
    return GridCell{static_cast<int>(g.x()), static_cast<int>(g.y())};  // truncation: floor here
  }
  std::optional<GridCell> cellAt(const Eigen::Vector2d& xy_m) const {
    return cellAtGrid(toGrid(xy_m));
  }
  // x-y distance in metres from `xy_m` to the grid's box, 0 inside.
  double distanceOutside(const Eigen::Vector2d& xy_m) const;
  Eigen::Vector2d minCorner() const { return origin_m_; }
  Eigen::Vector2d maxCorner() const {
    return origin_m_ + resolution_m_ * Eigen::Vector2d(nx_, ny_);
  }
  Eigen::Vector2d centre(int ix, int iy) const {
    return origin_m_ + resolution_m_ * Eigen::Vector2d(ix + 0.5, iy + 0.5);
  }
  // The column's surfaces, bottom to top (empty outside the grid).
  std::span<const ColumnSurface> column(int ix, int iy) const {
    if (!contains(ix, iy)) return {};
    const size_t c = static_cast<size_t>(iy) * nx_ + ix;
    return {surfaces_.data() + surface_offsets_[c], surfaces_.data() + surface_offsets_[c + 1]};
  }
  std::span<ColumnSurface> column(int ix, int iy);
  std::span<const ColumnObstacle> obstacles(int ix, int iy) const {
    if (!contains(ix, iy)) return {};
    const size_t c = static_cast<size_t>(iy) * nx_ + ix;
    return {obstacles_.data() + obstacle_offsets_[c], obstacles_.data() + obstacle_offsets_[c + 1]};
  }
  // Index in column(ix, iy) of the surface nearest to height z within `tolerance_m`, or -1.
  int surfaceNear(int ix, int iy, double z_m, double tolerance_m) const;
  size_t surfaceCount() const { return surfaces_.size(); }
  // Index in surfaces() of surface j of column (ix, iy), which must exist.
  size_t surfaceIndex(int ix, int iy, int j) const {
    return surface_offsets_[static_cast<size_t>(iy) * nx_ + ix] + static_cast<size_t>(j);
  }
  // Every surface, column after column (ix fastest).
  std::span<const ColumnSurface> surfaces() const { return surfaces_; }
  std::span<ColumnSurface> surfaces() { return surfaces_; }

 private:
  Eigen::Vector2d origin_m_ = Eigen::Vector2d::Zero();  // min corner
  double resolution_m_ = 0.05;
  int nx_ = 0, ny_ = 0;
  // CSR: column c holds surfaces_[surface_offsets_[c], surface_offsets_[c + 1]), likewise
  // for obstacles.
  std::vector<uint32_t> surface_offsets_;
  std::vector<ColumnSurface> surfaces_;
  std::vector<uint32_t> obstacle_offsets_;
  std::vector<ColumnObstacle> obstacles_;
};

struct Region {
  int id = 0;
  Label label = Label::kUnknown;
  bool under_ceiling = false;  // some of it has a (high enough) ceiling above
  size_t cells = 0;
  double area_m2 = 0;
  Eigen::Vector3d centroid_W = Eigen::Vector3d::Zero();
  double min_z_m = 0, max_z_m = 0;
  std::vector<int> neighbours;  // adjacent regions the robot can cross into, ascending
};

struct Decomposition {
  TerrainGrid grid;
  std::vector<Region> regions;
  // The region the robot standing near `p_W` (within a step of its height) is in, or -1.
  int regionAt(const Eigen::Vector3d& p_W, double tolerance_m) const;
};

struct SurfaceRef {
  GridCell cell;
  int index = -1;  // in the column
};

// The surface the robot standing at `p_W` stands on: in the nearest column within half its
// width with a standable surface within a stair rise of its height (the map under its centre
// may be off by a little: a tread's edge, a riser's cell), or none.
std::optional<SurfaceRef> standingSurface(const TerrainGrid& grid, const RobotProfile& robot,
                                          const Eigen::Vector3d& p_W);

// The first surface the robot may stand on going from (ix, iy) in direction (dx, dy) whose
// height is within max_dz_m of z_m, across at most max_gap columns that have none (map
// polygons leave gaps at stair risers and landing edges); none if there is no such surface.
std::optional<SurfaceRef> neighbourAcrossGap(const TerrainGrid& grid, const RobotProfile& robot,
                                             int ix, int iy, int dx, int dy, double z_m,
                                             double max_dz_m, int max_gap);
inline constexpr int kMaxGapCells = 3;

// Largest height difference between neighbouring surfaces of one region for this label.
double maxStep(const RobotProfile& robot, Label label);
// True if the robot may stand on `s` (walkable label, slope, clearance).
bool standable(const ColumnSurface& s, const RobotProfile& robot);

Decomposition decompose(std::span<const TerrainPolygon> polygons, const RobotProfile& robot,
                        double resolution_m);

// The ground under the robot itself, which its own cameras never see: a level rectangle of
// its footprint at its base height, labelled ground near z = 0 and level elsewhere. Added to
// the map's polygons for the poses the robot has stood on.
TerrainPolygon footprintPolygon(const Eigen::Vector3d& base_W, double theta_rad,
                                const RobotProfile& robot, uint64_t id);
// The ground around the robot where it first stood, out to `radius_m`, which its camera could
// not see from there (sensors::nearestGroundSeenM): a level 16-gon labelled as a footprint.
TerrainPolygon unseenStartPolygon(const Eigen::Vector3d& base_W, double radius_m, uint64_t id);

}  // namespace flatland::planning
