// Semantic labels (JFR 2009 section 5.4): level / vertical / unknown by normal angle, ground
// by a wave from the seeds at z = 0, stairs by Algorithm 2 (level treads linked by a rise,
// found within the search radius; open risers count too).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <span>

#include "core/flat_index.h"
#include "mapping/polygon_map.h"

namespace flatland::mapping {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

struct Ref {
  CellKey cell;
  MapPolygon* polygon;
};

struct UnionFind {
  std::vector<size_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  size_t find(size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  // The smaller index becomes the root: a set's root does not depend on the order of unions.
  void unite(size_t a, size_t b) {
    const size_t ra = find(a), rb = find(b);
    parent[std::max(ra, rb)] = std::min(ra, rb);
  }
};

}  // namespace

void PolygonMap::relabel(UpdateStats& stats) {
  const LabelConfig& lc = config_.labels;
  std::vector<Ref> refs;
  FlatIndex first_ref;  // packed cell key -> index of its first ref
  first_ref.clear(cells_.size());
  for (auto& [key, cell] : cells_) {
    if (cell.polygons.empty()) continue;
    first_ref.insert(key.packed(), static_cast<int32_t>(refs.size()));
    for (MapPolygon& polygon : cell.polygons) refs.push_back({key, &polygon});
  }
  auto poly = [&](size_t r) -> const MapPolygon& { return *refs[r].polygon; };
  // The cells of a box reaching dxy cells horizontally and dz vertically around a cell
  // (without its own layer when `other_layers_only`), in x, y, z order.
  struct BoxCell {
    int32_t dx, dy, dz;
    uint64_t packed_offset;
  };
  auto box = [](int32_t dxy, int32_t dz, bool other_layers_only) {
    std::vector<BoxCell> cells;
    for (int32_t x = -dxy; x <= dxy; ++x) {
      for (int32_t y = -dxy; y <= dxy; ++y) {
        for (int32_t z = -dz; z <= dz; ++z) {
          if (z != 0 || !other_layers_only)
            cells.push_back({x, y, z, CellKey::packedOffset(x, y, z)});
        }
      }
    }
    return cells;
  };
  // Visits the refs of the box's cells around `key`. Each cell is looked up by the key's
  // packed() plus the packed offset; beyond the packable range that sum names another cell or
  // none, whose refs are then not the intended cell's, and none are visited.
  auto for_each_in_box = [&](const CellKey& key, std::span<const BoxCell> cells, auto&& fn) {
    const uint64_t packed_key = key.packed();
    for (const BoxCell& c : cells) {
      const CellKey cell = key.offset(c.dx, c.dy, c.dz);
      const int32_t first = first_ref.find(packed_key + c.packed_offset);
      if (first < 0) continue;
      for (size_t r = static_cast<size_t>(first); r < refs.size() && refs[r].cell == cell; ++r) {
        fn(r);
      }
    }
  };

  // Angle classes, by the normal's vertical component: the angle to vertical is below a
  // threshold exactly when |n_z| is above its cosine.
  auto cos_deg = [](double deg) { return std::cos(deg * kDegToRad); };
  const double level_cos = cos_deg(lc.level_max_angle_deg);
  const double vertical_cos = cos_deg(lc.vertical_min_angle_deg);
  std::vector<Label> labels(refs.size(), Label::kUnknown);
  std::vector<Eigen::Vector3d> centroids(refs.size());
  for (size_t r = 0; r < refs.size(); ++r) {
    const ConvexPolygon& p = poly(r).polygon;
    centroids[r] = p.centroid();
    const double nz = std::abs(p.plane().normal().z());
    if (nz > level_cos) {
      labels[r] = Label::kLevel;
    } else if (nz < vertical_cos) {
      labels[r] = Label::kVertical;
    } else if (lc.ramp_enabled && nz <= cos_deg(lc.ramp_min_angle_deg) &&
               nz >= cos_deg(lc.ramp_max_angle_deg)) {
      labels[r] = Label::kRamp;
    }
  }

  // Level polygons in neighbouring cells, each pair once (from the 13 neighbours that follow a
  // cell in its 3x3x3 box): the ground wave crosses between those within the grow angle and
  // distance, and those similar belong to one level region.
  const std::vector<BoxCell> neighbour_box = box(1, 1, false);
  const std::span<const BoxCell> following_neighbours(neighbour_box.begin() + 14,
                                                      neighbour_box.end());
  const double grow_cos = cos_deg(lc.ground_grow_angle_deg);
  std::vector<std::pair<uint32_t, uint32_t>> ground_links;
  UnionFind regions(refs.size());
  for (size_t r = 0; r < refs.size(); ++r) {
    if (labels[r] != Label::kLevel) continue;
    const ConvexPolygon& p = poly(r).polygon;
    for_each_in_box(refs[r].cell, following_neighbours, [&](size_t q) {
      if (labels[q] != Label::kLevel) return;
      const ConvexPolygon& other = poly(q).polygon;
      const double cos_angle = p.plane().normal().dot(other.plane().normal());
      const bool may_grow = cos_angle > grow_cos, may_join = cos_angle > merge_cos_;
      if (!may_grow && !may_join) return;
      const double distance = polygonDistance(p, other);
      if (may_grow && distance < lc.ground_grow_distance_m) {
        ground_links.emplace_back(static_cast<uint32_t>(r), static_cast<uint32_t>(q));
      }
      if (may_join && distance < config_.merge_distance_m) regions.unite(r, q);
    });
  }
  // The wave's links per polygon, both ways (compressed rows).
  std::vector<uint32_t> link_begin(refs.size() + 1, 0), linked_to(2 * ground_links.size());
  for (const auto& [a, b] : ground_links) ++link_begin[a + 1], ++link_begin[b + 1];
  std::partial_sum(link_begin.begin(), link_begin.end(), link_begin.begin());
  {
    std::vector<uint32_t> fill(link_begin.begin(), link_begin.end() - 1);
    for (const auto& [a, b] : ground_links) linked_to[fill[a]++] = b, linked_to[fill[b]++] = a;
  }

  // Ground: level polygons within ground_seed_height_m of z = 0, grown along the links.
  std::queue<size_t> wave;
  for (size_t r = 0; r < refs.size(); ++r) {
    if (labels[r] == Label::kLevel && std::abs(centroids[r].z()) < lc.ground_seed_height_m) {
      labels[r] = Label::kGround;
      wave.push(r);
    }
  }
  while (!wave.empty()) {
    const size_t r = wave.front();
    wave.pop();
    for (uint32_t i = link_begin[r]; i < link_begin[r + 1]; ++i) {
      const uint32_t q = linked_to[i];
      if (labels[q] != Label::kLevel) continue;
      labels[q] = Label::kGround;
      wave.push(q);
    }
  }

  // Level regions (those with a ground polygon are floors), numbered in order of their roots;
  // tread candidates are the others narrow in their minor horizontal direction.
  std::vector<int32_t> region_of(refs.size(), -1);  // polygon -> region, -1 if not level
  std::vector<std::vector<size_t>> members;         // region -> its polygons
  for (size_t r = 0; r < refs.size(); ++r) {
    if (labels[r] != Label::kLevel && labels[r] != Label::kGround) continue;
    const size_t root = regions.find(r);  // the smallest index: root <= r
    if (region_of[root] < 0) {
      region_of[root] = static_cast<int32_t>(members.size());
      members.emplace_back();
    }
    region_of[r] = region_of[root];
    members[region_of[r]].push_back(r);
  }
  struct Region {
    bool tread = false;
    bool ground = false;
    bool linked = false;  // has a rise link to another region
    double z = 0;
    double area_m2 = 0;
    Eigen::Vector2d center = Eigen::Vector2d::Zero();
  };
  std::vector<Region> region_info(members.size());
  std::vector<Eigen::Vector2d> vs;
  for (size_t g = 0; g < members.size(); ++g) {
    const std::vector<size_t>& list = members[g];
    Region& info = region_info[g];
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    double z = 0, area = 0;
    Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();
    for (size_t r : list) {
      const double a = poly(r).polygon.area();
      const Eigen::Vector3d& n = poly(r).polygon.plane().normal();
      mean_normal += a * (n.z() < 0 ? -n : n);
      mean += a * centroids[r].head<2>();
      z += a * centroids[r].z();
      area += a;
      info.ground = info.ground || labels[r] == Label::kGround;
    }
    mean /= area;
    info.z = z / area;
    info.area_m2 = area;
    info.center = mean;
    // Extent along the minor axis of the region's vertices.
    vs.clear();
    for (size_t r : list) {
      for (const auto& v : poly(r).polygon.vertices3d()) vs.push_back(v.head<2>());
    }
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& v : vs) cov += (v - mean) * (v - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(cov);
    const Eigen::Vector2d minor = solver.eigenvectors().col(0);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& v : vs) lo = std::min(lo, minor.dot(v)), hi = std::max(hi, minor.dot(v));
    const double min_extent = hi - lo;
    // A tread is narrow but not a speck: at least two polygons.
    const double tilt_deg = std::acos(std::min(1.0, mean_normal.normalized().z())) / kDegToRad;
    info.tread = !info.ground && list.size() >= 2 && min_extent <= lc.stairs_max_tread_depth_m &&
                 tilt_deg <= lc.stairs_max_tread_tilt_deg;
  }
  // Rise links: a tread polygon and a level polygon of another region, horizontally within the
  // search radius (plus a cell, centroids sit inside cells) and a rise apart, up or down.
  // Only tread polygons are searched from: floors are large, treads few.
  const double reach = lc.stairs_search_radius_m + config_.cell_size_m;
  const int dxy = static_cast<int>(std::ceil(reach / config_.cell_size_m));
  const int dz = static_cast<int>(std::ceil(lc.stairs_max_rise_m / config_.cell_size_m)) + 1;
  const std::vector<BoxCell> rise_box = box(dxy, dz, true);
  UnionFind flights(members.size());
  for (size_t r = 0; r < refs.size(); ++r) {
    if (region_of[r] < 0 || !region_info[region_of[r]].tread) continue;
    for_each_in_box(refs[r].cell, rise_box, [&](size_t q) {
      if (region_of[q] < 0 || region_of[q] == region_of[r]) return;
      const double rise = std::abs(centroids[q].z() - centroids[r].z());
      if (rise < lc.stairs_min_rise_m || rise > lc.stairs_max_rise_m) return;
      if ((centroids[q].head<2>() - centroids[r].head<2>()).norm() > reach) return;
      flights.unite(region_of[r], region_of[q]);
      region_info[region_of[r]].linked = region_info[region_of[q]].linked = true;
    });
  }
  std::map<size_t, std::vector<size_t>> flight_regions;
  for (size_t g = 0; g < region_info.size(); ++g) {
    if (region_info[g].linked) flight_regions[flights.find(g)].push_back(g);
  }
  stairs_.clear();
  std::vector<int> flight_of(refs.size(), -1);
  std::vector<Eigen::Vector2d> flight_direction;  // horizontal, bottom to top
  for (auto& [flight, list] : flight_regions) {
    size_t treads = 0;
    for (size_t g : list) treads += region_info[g].tread ? 1 : 0;
    if (static_cast<int>(treads) < lc.stairs_min_steps) continue;
    std::sort(list.begin(), list.end(),
              [&](size_t a, size_t b) { return region_info[a].z < region_info[b].z; });
    // Steps are the rises between the distinct heights of the flight (treads, the floor it
    // starts from and the landing it reaches). A height level holds the regions within a
    // minimum rise of its lowest one (gaps chained region to region would merge a noisy
    // flight into one level); a level with less area than a tread is noise.
    struct Level {
      double z_sum = 0, area_m2 = 0;  // area-weighted
      Eigen::Vector2d tread_center_sum = Eigen::Vector2d::Zero();
      double tread_area_m2 = 0;
    };
    std::vector<Level> levels;
    double level_base_z = 0;
    for (size_t g : list) {
      const Region& r = region_info[g];
      if (levels.empty() || r.z - level_base_z >= lc.stairs_min_rise_m) {
        levels.emplace_back();
        level_base_z = r.z;
      }
      Level& level = levels.back();
      level.z_sum += r.area_m2 * r.z;
      level.area_m2 += r.area_m2;
      if (r.tread) {
        level.tread_center_sum += r.area_m2 * r.center;
        level.tread_area_m2 += r.area_m2;
      }
    }
    std::vector<double> heights;
    std::vector<Eigen::Vector2d> tread_centers;  // of the levels with a tread's area of treads
    for (const Level& level : levels) {
      if (level.area_m2 < lc.stairs_min_tread_area_m2 || !(level.area_m2 > 0)) continue;
      heights.push_back(level.z_sum / level.area_m2);
      if (level.tread_area_m2 >= lc.stairs_min_tread_area_m2 && level.tread_area_m2 > 0)
        tread_centers.push_back(level.tread_center_sum / level.tread_area_m2);
    }
    if (heights.size() < 2) continue;
    StairsFlight f;
    f.steps = static_cast<int>(heights.size()) - 1;
    f.rise_m = (heights.back() - heights.front()) / f.steps;
    const Eigen::Vector2d along =
        tread_centers.size() >= 2 ? Eigen::Vector2d(tread_centers.back() - tread_centers.front())
                                  : Eigen::Vector2d::Zero();
    f.run_m = tread_centers.size() >= 2
                  ? along.norm() / static_cast<double>(tread_centers.size() - 1)
                  : 0;
    for (size_t g : list) {
      if (!region_info[g].tread) continue;
      for (size_t r : members[g]) {
        labels[r] = Label::kStairs;
        flight_of[r] = static_cast<int>(stairs_.size());
        f.tread_ids.push_back(poly(r).id);
      }
    }
    flight_direction.push_back(along.norm() > 0 ? Eigen::Vector2d(along.normalized())
                                                : Eigen::Vector2d::Zero());
    stairs_.push_back(std::move(f));
  }
  // Risers: vertical polygons facing along a flight (not its side walls) within the search
  // radius of one of its treads; searched from the treads, which are few.
  const double riser_alignment = std::cos(30.0 * kDegToRad);
  const int dr = static_cast<int>(std::ceil(lc.stairs_search_radius_m / config_.cell_size_m));
  const std::vector<BoxCell> riser_box = box(dr, dr, false);
  for (size_t t = 0; t < refs.size(); ++t) {
    if (flight_of[t] < 0) continue;
    for_each_in_box(refs[t].cell, riser_box, [&](size_t r) {
      if (labels[r] != Label::kVertical) return;
      if ((centroids[t] - centroids[r]).norm() > lc.stairs_search_radius_m) return;
      const Eigen::Vector3d n = poly(r).polygon.plane().normal();
      if (std::abs(flight_direction[flight_of[t]].dot(n.head<2>())) > riser_alignment) {
        labels[r] = Label::kStairs;
      }
    });
  }

  for (size_t r = 0; r < refs.size(); ++r) {
    MapPolygon& p = *refs[r].polygon;
    if (p.label == labels[r]) continue;
    p.label = labels[r];
    p.version = version_;
    MapCell& cell = cells_.at(refs[r].cell);
    touch(refs[r].cell, cell);
    ++stats.relabelled;
  }
}

}  // namespace flatland::mapping
