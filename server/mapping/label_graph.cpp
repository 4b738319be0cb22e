#include "mapping/label_graph.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/check.h"

namespace flatland::mapping {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
double cosDeg(double deg) { return std::cos(deg * kDegToRad); }

// Union-find over 0..n-1, grown one element at a time.
struct UnionFind {
  std::vector<uint32_t> parent;
  uint32_t add() {
    parent.push_back(static_cast<uint32_t>(parent.size()));
    return parent.back();
  }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  // The smaller index becomes the root: a set's root does not depend on the order of unions.
  void unite(uint32_t a, uint32_t b) {
    const uint32_t ra = find(a), rb = find(b);
    parent[std::max(ra, rb)] = std::min(ra, rb);
  }
};

}  // namespace

LabelGraph::LabelGraph(const MappingConfig& config) : config_(config) {
  const LabelConfig& lc = config.labels;
  level_cos_ = cosDeg(lc.level_max_angle_deg);
  vertical_cos_ = cosDeg(lc.vertical_min_angle_deg);
  ramp_min_cos_ = cosDeg(lc.ramp_min_angle_deg);
  ramp_max_cos_ = cosDeg(lc.ramp_max_angle_deg);
  grow_cos_ = cosDeg(lc.ground_grow_angle_deg);
  merge_cos_ = cosDeg(config.merge_angle_deg);
  // The cells of the cube reaching `reach` cells around a cell, without the cell itself.
  auto box = [](int32_t reach) {
    Box b{{}, reach};
    for (int32_t x = -reach; x <= reach; ++x) {
      for (int32_t y = -reach; y <= reach; ++y) {
        for (int32_t z = -reach; z <= reach; ++z) {
          if (x == 0 && y == 0 && z == 0) continue;
          b.cells.push_back({x, y, z, CellKey::packedOffset(x, y, z)});
        }
      }
    }
    return b;
  };
  neighbours_ = box(1);
  // Rise links reach the search radius horizontally, plus a cell (centroids sit inside cells).
  const double cell_m = config.cell_size_m;
  rise_reach_columns_ =
      static_cast<int32_t>(std::ceil((lc.stairs_search_radius_m + cell_m) / cell_m));
  riser_box_ = box(static_cast<int32_t>(std::ceil(lc.stairs_search_radius_m / cell_m)));
  riser_box_.cells.push_back({0, 0, 0, 0});
}

void LabelGraph::clear() { *this = LabelGraph(config_); }

std::vector<LabelChange> LabelGraph::update(const CellMap& cells,
                                            std::span<const CellKey> changed_cells) {
  Work work;
  for (const CellKey& key : changed_cells) syncCell(key, cells, work);
  link(work.relink, cells);
  for (Work::Before& before : work.changed) compareLinks(before, work);

  // Nodes whose label may change: the new and changed ones, those whose ground flag changed
  // and those whose stairs flag may have.
  std::vector<uint32_t> relabel;
  for (const auto& [n, polygon] : work.relink) relabel.push_back(n);
  updateRegions(work);
  updateGround(work.dirty, relabel);
  // Regions that changed are measured again, or when they hold ground, when a flight needs it.
  std::sort(changed_regions_.begin(), changed_regions_.end());
  changed_regions_.erase(std::unique(changed_regions_.begin(), changed_regions_.end()),
                         changed_regions_.end());
  for (const uint32_t r : changed_regions_) {
    Region& region = regions_[r];
    region.measured = region.tread = false;
    if (!region.alive || region.ground_count > 0) continue;
    measureRegion(r, cells);
    if (region.tread) tread_regions_.push_back(r);
  }
  changed_regions_.clear();
  findFlights(cells, relabel);

  std::vector<LabelChange> changes;
  const uint32_t pass = ++pass_;
  for (const uint32_t n : relabel) {
    Node& node = nodes_[n];
    if (!node.alive || !mark(n, pass)) continue;
    const Label label = labelOf(node);
    if (label == node.label) continue;
    node.label = label;
    changes.push_back({node.cell, node.polygon_id, label});
  }
  return changes;
}

void LabelGraph::syncCell(const CellKey& key, const CellMap& cells, Work& work) {
  const auto cell = cells.find(key);
  const std::span<const MapPolygon> polygons =
      cell == cells.end() ? std::span<const MapPolygon>{} : cell->second.polygons;
  const std::vector<uint32_t>* listed = nodesOf(key);
  // Most cells an update touches only got points.
  if (listed && listed->size() == polygons.size() &&
      std::equal(polygons.begin(), polygons.end(), listed->begin(),
                 [&](const MapPolygon& p, uint32_t n) {
                   return p.id == nodes_[n].polygon_id && p.support == nodes_[n].support;
                 })) {
    return;
  }
  if (!listed && polygons.empty()) return;
  std::vector<uint32_t>& list = nodesFor(key);
  std::vector<uint32_t> before = std::move(list);
  for (const uint32_t n : before) {
    const bool kept = std::any_of(polygons.begin(), polygons.end(), [&](const MapPolygon& p) {
      return p.id == nodes_[n].polygon_id;
    });
    if (!kept) removeNode(n, work);
  }
  std::vector<uint32_t> now;  // in polygon order
  for (const MapPolygon& polygon : polygons) {
    const auto kept = std::find_if(before.begin(), before.end(),
                                   [&](uint32_t n) { return nodes_[n].polygon_id == polygon.id; });
    if (kept == before.end()) {
      const uint32_t n = newNode();
      setPolygon(n, key, polygon);
      work.relink.emplace_back(n, &polygon);
      work.dirty.push_back(n);
      now.push_back(n);
      continue;
    }
    const uint32_t n = *kept;
    now.push_back(n);
    // Merging adds support: a polygon with the support it had is unchanged.
    if (nodes_[n].support == polygon.support) continue;
    Node& node = nodes_[n];
    Work::Before& old = work.changed.emplace_back(Work::Before{n, node.angle_class, isSeed(node),
                                                               std::move(node.ground_links),
                                                               std::move(node.region_links)});
    // About as many links again: reserved at once rather than grown by doubling.
    node.ground_links.clear();
    node.ground_links.reserve(old.ground_links.size());
    node.region_links.clear();
    node.region_links.reserve(old.region_links.size());
    for (const uint32_t m : old.ground_links) std::erase(nodes_[m].ground_links, n);
    for (const uint32_t m : old.region_links) std::erase(nodes_[m].region_links, n);
    setPolygon(n, key, polygon);
    work.relink.emplace_back(n, &polygon);
  }
  list = std::move(now);
}

void LabelGraph::compareLinks(Work::Before& before, Work& work) {
  // A changed polygon changes the shape of its region; when its class, seed and links stay, it
  // changes no component.
  const uint32_t n = before.node;
  Node& node = nodes_[n];
  bool same = node.angle_class == before.angle_class && isSeed(node) == before.seed;
  // Sorts both, and appends the links lost to `lost`.
  auto same_links = [&](std::vector<uint32_t>& old_links, std::vector<uint32_t>& links,
                        std::vector<uint32_t>& lost) {
    std::sort(old_links.begin(), old_links.end());
    std::sort(links.begin(), links.end());
    std::set_difference(old_links.begin(), old_links.end(), links.begin(), links.end(),
                        std::back_inserter(lost));
    const size_t lost_count = lost.size();
    // The other ends' links changed too.
    std::set_symmetric_difference(old_links.begin(), old_links.end(), links.begin(), links.end(),
                                  std::back_inserter(work.dirty));
    return lost_count == 0 && old_links.size() == links.size();
  };
  std::vector<uint32_t> lost_ground, lost_region;
  same = same_links(before.ground_links, node.ground_links, lost_ground) && same;
  same = same_links(before.region_links, node.region_links, lost_region) && same;
  if (node.region >= 0) changed_regions_.push_back(static_cast<uint32_t>(node.region));
  if (same) return;
  work.dirty.push_back(n);
  if (node.angle_class != Label::kLevel) {
    leaveRegion(n);
    node.ground = false;
  } else {
    lost_region.push_back(n);
  }
  work.split_begins.push_back(static_cast<uint32_t>(work.split_nodes.size()));
  work.split_nodes.insert(work.split_nodes.end(), lost_region.begin(), lost_region.end());
}

uint32_t LabelGraph::newNode() {
  uint32_t n;
  if (free_nodes_.empty()) {
    n = static_cast<uint32_t>(nodes_.size());
    nodes_.emplace_back();
    marks_.push_back(0);
    owner_.push_back(0);
  } else {
    n = free_nodes_.back();
    free_nodes_.pop_back();
  }
  Node& node = nodes_[n];
  node.ground = node.stairs = false;
  node.region = -1;
  return n;
}

void LabelGraph::setPolygon(uint32_t n, const CellKey& key, const MapPolygon& polygon) {
  Node& node = nodes_[n];
  const ConvexPolygon& p = polygon.polygon;
  if (node.alive && node.angle_class == Label::kLevel) removeFromColumn(n);
  if (!node.alive) node.label = polygon.label;
  node.alive = true;
  node.cell = key;
  node.polygon_id = polygon.id;
  node.support = polygon.support;
  node.centroid_W = p.centroid();
  const Eigen::Vector3d& normal = p.plane().normal();
  node.up_normal_W = normal.z() < 0 ? Eigen::Vector3d(-normal) : normal;
  node.area_m2 = p.area();
  // Angle classes, by the normal's vertical component: the angle to vertical is below a
  // threshold exactly when |n_z| is above its cosine.
  const double nz = std::abs(normal.z());
  node.angle_class = Label::kUnknown;
  if (nz > level_cos_) {
    node.angle_class = Label::kLevel;
  } else if (nz < vertical_cos_) {
    node.angle_class = Label::kVertical;
  } else if (config_.labels.ramp_enabled && nz <= ramp_min_cos_ && nz >= ramp_max_cos_) {
    node.angle_class = Label::kRamp;
  }
  if (node.angle_class == Label::kLevel) addToColumn(n);
  VertexScatter& v = node.vertices;
  v = VertexScatter{};
  for (const Eigen::Vector3d& vertex : p.vertices3d()) v.mean += vertex.head<2>();
  v.count = static_cast<double>(p.vertices3d().size());
  v.mean /= v.count;
  for (const Eigen::Vector3d& vertex : p.vertices3d()) {
    const Eigen::Vector2d d = vertex.head<2>() - v.mean;
    v.scatter += d * d.transpose();
  }
}

void LabelGraph::removeNode(uint32_t n, Work& work) {
  Node& node = nodes_[n];
  for (const uint32_t m : node.ground_links) {
    std::erase(nodes_[m].ground_links, n);
    work.dirty.push_back(m);
  }
  for (const uint32_t m : node.region_links) {
    std::erase(nodes_[m].region_links, n);
    work.dirty.push_back(m);
  }
  // The polygons it joined may no longer be one region.
  work.split_begins.push_back(static_cast<uint32_t>(work.split_nodes.size()));
  work.split_nodes.insert(work.split_nodes.end(), node.region_links.begin(),
                          node.region_links.end());
  leaveRegion(n);
  if (node.angle_class == Label::kLevel) removeFromColumn(n);
  node.alive = false;
  node.ground_links.clear();
  node.region_links.clear();
  free_nodes_.push_back(n);
}

void LabelGraph::link(std::span<const std::pair<uint32_t, const MapPolygon*>> added,
                      const CellMap& cells) {
  // Each pair of new polygons is linked once, when the second of them is.
  const uint32_t pending = ++pass_;
  for (const auto& [n, polygon] : added) marks_[n] = pending;
  const LabelConfig& lc = config_.labels;
  for (const auto& [node, polygon] : added) {
    const uint32_t n = node;  // lambdas capture variables, not bindings
    marks_[n] = 0;
    if (nodes_[n].angle_class != Label::kLevel) continue;
    const ConvexPolygon& p = polygon->polygon;
    forEachCellInBox(
        nodes_[n].cell, neighbours_, [&](const CellKey& key, const std::vector<uint32_t>& others) {
          const std::vector<MapPolygon>& polygons = cells.at(key).polygons;
          FLATLAND_CHECK(polygons.size() == others.size(), "labels out of step with the map");
          for (size_t i = 0; i < polygons.size(); ++i) {
            const uint32_t m = others[i];
            if (marks_[m] == pending || nodes_[m].angle_class != Label::kLevel) continue;
            const ConvexPolygon& other = polygons[i].polygon;
            const double cos_angle = p.plane().normal().dot(other.plane().normal());
            const bool may_grow = cos_angle > grow_cos_, may_join = cos_angle > merge_cos_;
            if (!may_grow && !may_join) continue;
            const double distance_m = polygonDistance(p, other);
            if (may_grow && distance_m < lc.ground_grow_distance_m) {
              nodes_[n].ground_links.push_back(m);
              nodes_[m].ground_links.push_back(n);
            }
            if (may_join && distance_m < config_.merge_distance_m) {
              nodes_[n].region_links.push_back(m);
              nodes_[m].region_links.push_back(n);
            }
          }
        });
  }
}

void LabelGraph::updateGround(std::span<const uint32_t> dirty, std::vector<uint32_t>& changed) {
  // Ground: the level polygons of the components (by ground links) that hold a seed. A
  // component with a dirty node is searched from it until a seed turns up, which on a floor is
  // at once; then the nodes not yet ground that the wave reaches from there become ground. A
  // search that finds no seed has gone through its whole component, which is not ground.
  const uint32_t seeded = ++pass_;    // in a component with a seed
  const uint32_t unseeded = ++pass_;  // in one without
  auto level = [&](uint32_t n) {
    return nodes_[n].alive && nodes_[n].angle_class == Label::kLevel;
  };
  std::vector<uint32_t> reached;
  for (const uint32_t start : dirty) {
    if (!level(start) || marks_[start] == unseeded) continue;
    if (marks_[start] != seeded) {
      const uint32_t search = ++pass_;
      reached.assign(1, start);
      marks_[start] = search;
      bool found = isSeed(nodes_[start]);
      for (size_t i = 0; i < reached.size() && !found; ++i) {
        for (const uint32_t m : nodes_[reached[i]].ground_links) {
          if (marks_[m] == seeded || isSeed(nodes_[m])) {
            found = true;
            break;
          }
          if (mark(m, search)) reached.push_back(m);
        }
      }
      for (const uint32_t n : reached) {
        marks_[n] = found ? seeded : unseeded;
        if (!found && nodes_[n].ground) {
          setGround(n, false);
          changed.push_back(n);
        }
      }
      if (!found) continue;
    }
    if (nodes_[start].ground) continue;
    reached.assign(1, start);
    setGround(start, true);
    changed.push_back(start);
    for (size_t i = 0; i < reached.size(); ++i) {
      for (const uint32_t m : nodes_[reached[i]].ground_links) {
        marks_[m] = seeded;
        if (nodes_[m].ground) continue;
        setGround(m, true);
        changed.push_back(m);
        reached.push_back(m);
      }
    }
  }
}

void LabelGraph::updateRegions(Work& work) {
  for (const auto& [n, polygon] : work.relink) {
    if (nodes_[n].angle_class == Label::kLevel && nodes_[n].region < 0) joinRegion(n, newRegion());
  }
  for (const auto& [n, polygon] : work.relink) {
    for (const uint32_t m : nodes_[n].region_links) {
      auto a = static_cast<uint32_t>(nodes_[n].region), b = static_cast<uint32_t>(nodes_[m].region);
      if (a == b) continue;
      if (regions_[a].size < regions_[b].size) std::swap(a, b);
      for (const uint32_t k : std::vector<uint32_t>(membersOf(b))) {
        leaveRegion(k);
        joinRegion(k, a);
      }
    }
  }
  // Each group a lost link or polygon joined is searched. A region whose polygons were kept
  // together only by lost links holds two groups' survivors, or more: those are searched
  // together again, so that only one of them keeps the region.
  work.split_begins.push_back(static_cast<uint32_t>(work.split_nodes.size()));
  std::unordered_map<int32_t, std::vector<uint32_t>> survivors;  // by region
  for (size_t g = 0; g + 1 < work.split_begins.size(); ++g) {
    const int64_t survivor = splitCheck(
        std::span(work.split_nodes)
            .subspan(work.split_begins[g], work.split_begins[g + 1] - work.split_begins[g]));
    if (survivor >= 0)
      survivors[nodes_[survivor].region].push_back(static_cast<uint32_t>(survivor));
  }
  for (auto& [region, nodes] : survivors) {
    const int32_t r = region;  // lambdas capture variables, not bindings
    std::erase_if(nodes, [&](uint32_t n) { return nodes_[n].region != r; });
    if (nodes.size() >= 2) splitCheck(nodes);
  }
}

int64_t LabelGraph::splitCheck(std::span<const uint32_t> group) {
  const uint32_t pass = ++pass_;
  std::vector<std::vector<uint32_t>> reached;  // per search, in order; the head is next
  std::vector<size_t> head;
  for (const uint32_t n : group) {
    if (!nodes_[n].alive || nodes_[n].region < 0 || !mark(n, pass)) continue;
    owner_[n] = static_cast<uint32_t>(reached.size());
    reached.push_back({n});
    head.push_back(0);
  }
  if (reached.empty()) return -1;
  UnionFind sets;
  for (size_t i = 0; i < reached.size(); ++i) sets.add();
  std::vector<bool> finished(reached.size(), false);  // per set root
  size_t running = reached.size();
  while (running > 1) {
    for (uint32_t i = 0; i < reached.size(); ++i) {
      if (head[i] == reached[i].size()) continue;
      const uint32_t n = reached[i][head[i]++];
      for (const uint32_t m : nodes_[n].region_links) {
        if (mark(m, pass)) {
          owner_[m] = i;
          reached[i].push_back(m);
        } else if (sets.find(owner_[m]) != sets.find(i)) {
          sets.unite(owner_[m], i);
          --running;
        }
      }
    }
    // Sets whose searches all ran out.
    for (uint32_t i = 0; i < reached.size() && running > 1; ++i) {
      const uint32_t root = sets.find(i);
      if (root != i || finished[root]) continue;
      bool out = true;
      for (uint32_t j = 0; j < reached.size() && out; ++j)
        out = sets.find(j) != root || head[j] == reached[j].size();
      if (!out) continue;
      finished[root] = true;
      --running;
      const uint32_t r = newRegion();
      for (uint32_t j = 0; j < reached.size(); ++j) {
        if (sets.find(j) != root) continue;
        for (const uint32_t k : reached[j]) {
          leaveRegion(k);
          joinRegion(k, r);
        }
      }
    }
  }
  for (uint32_t i = 0; i < reached.size(); ++i) {
    if (!finished[sets.find(i)]) return reached[i].front();
  }
  return -1;
}

uint32_t LabelGraph::newRegion() {
  uint32_t r;
  if (free_regions_.empty()) {
    r = static_cast<uint32_t>(regions_.size());
    regions_.emplace_back();
  } else {
    r = free_regions_.back();
    free_regions_.pop_back();
  }
  Region& region = regions_[r];
  region.members.clear();
  region.size = region.ground_count = 0;
  region.alive = true;
  region.tread = region.measured = false;
  return r;
}

void LabelGraph::joinRegion(uint32_t n, uint32_t r) {
  Region& region = regions_[r];
  nodes_[n].region = static_cast<int32_t>(r);
  region.members.push_back(n);
  ++region.size;
  region.ground_count += nodes_[n].ground ? 1 : 0;
  changed_regions_.push_back(r);
}

void LabelGraph::leaveRegion(uint32_t n) {
  if (nodes_[n].region < 0) return;
  const auto r = static_cast<uint32_t>(nodes_[n].region);
  Region& region = regions_[r];
  nodes_[n].region = -1;
  --region.size;
  region.ground_count -= nodes_[n].ground ? 1 : 0;
  changed_regions_.push_back(r);
  if (region.size > 0) return;
  region.alive = region.tread = false;
  region.members.clear();
  free_regions_.push_back(r);
}

void LabelGraph::setGround(uint32_t n, bool ground) {
  Node& node = nodes_[n];
  if (node.ground == ground) return;
  node.ground = ground;
  if (node.region < 0) return;
  regions_[node.region].ground_count += ground ? 1 : -1;
  changed_regions_.push_back(static_cast<uint32_t>(node.region));
}

const std::vector<uint32_t>& LabelGraph::membersOf(uint32_t r) {
  std::vector<uint32_t>& members = regions_[r].members;
  if (members.size() > regions_[r].size) {
    // Those that left, and those that came back (listed twice).
    const uint32_t pass = ++pass_;
    std::erase_if(members, [&](uint32_t n) {
      return !nodes_[n].alive || nodes_[n].region != static_cast<int32_t>(r) || !mark(n, pass);
    });
  }
  return members;
}

void LabelGraph::measureRegion(uint32_t r, const CellMap& cells) {
  const LabelConfig& lc = config_.labels;
  const std::vector<uint32_t>& members = membersOf(r);
  Region& region = regions_[r];
  region.measured = true;
  double area_m2 = 0, z_sum = 0;
  Eigen::Vector2d center_sum = Eigen::Vector2d::Zero();
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  for (const uint32_t m : members) {
    const Node& node = nodes_[m];
    const double a = node.area_m2;
    normal_sum += a * node.up_normal_W;
    center_sum += a * node.centroid_W.head<2>();
    z_sum += a * node.centroid_W.z();
    area_m2 += a;
  }
  region.center_W = center_sum / area_m2;
  region.z_m = z_sum / area_m2;
  region.area_m2 = area_m2;
  // A tread is a level region that is not ground, narrow along its minor horizontal axis but
  // not a speck: at least two polygons.
  region.tread = false;
  const double tilt_deg = std::acos(std::min(1.0, normal_sum.normalized().z())) / kDegToRad;
  if (region.ground_count > 0 || members.size() < 2 || tilt_deg > lc.stairs_max_tread_tilt_deg)
    return;
  // The minor axis of the region's vertices about its center.
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  Eigen::Vector2d vertex_sum = Eigen::Vector2d::Zero();
  double vertex_count = 0;
  for (const uint32_t m : members) {
    const VertexScatter& v = nodes_[m].vertices;
    const Eigen::Vector2d d = v.mean - region.center_W;
    scatter += v.scatter + v.count * d * d.transpose();
    vertex_sum += v.count * v.mean;
    vertex_count += v.count;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(scatter);
  const Eigen::Vector2d minor = solver.eigenvectors().col(0);
  // Values with variance s^2 span at least 2 s (Popoviciu's inequality): a region spread that
  // wide along the axis is no tread, and its vertices need not be read.
  const double offset = minor.dot(vertex_sum / vertex_count - region.center_W);
  const double variance = minor.dot(scatter * minor) / vertex_count - offset * offset;
  const double max_depth_m = lc.stairs_max_tread_depth_m;
  if (4 * variance > max_depth_m * max_depth_m * (1 + 1e-9)) return;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const uint32_t m : members) {
    for (const Eigen::Vector3d& v : polygonOf(m, cells).polygon.vertices3d()) {
      lo = std::min(lo, minor.dot(v.head<2>()));
      hi = std::max(hi, minor.dot(v.head<2>()));
    }
  }
  region.tread = hi - lo <= max_depth_m;
}

void LabelGraph::findFlights(const CellMap& cells, std::vector<uint32_t>& changed) {
  const LabelConfig& lc = config_.labels;
  for (const uint32_t n : stairs_nodes_) {
    nodes_[n].stairs = false;
    changed.push_back(n);
  }
  stairs_nodes_.clear();
  std::sort(tread_regions_.begin(), tread_regions_.end());
  tread_regions_.erase(std::unique(tread_regions_.begin(), tread_regions_.end()),
                       tread_regions_.end());
  std::erase_if(tread_regions_, [&](uint32_t r) { return !regions_[r].tread; });

  // Rise links: a tread polygon and a level polygon of another region, horizontally within the
  // search radius (plus a cell) and a rise apart, up or down. Only treads are searched from:
  // floors are large, treads few. Flights are the regions the links join.
  const double reach_m = lc.stairs_search_radius_m + config_.cell_size_m;
  std::unordered_map<uint32_t, uint32_t> position;  // linked region -> its index in `linked`
  std::vector<uint32_t> linked;
  UnionFind flights;
  auto position_of = [&](uint32_t region) {
    const auto [it, inserted] = position.try_emplace(region, static_cast<uint32_t>(linked.size()));
    if (inserted) linked.push_back(region), flights.add();
    return it->second;
  };
  for (const uint32_t t : tread_regions_) {
    for (const uint32_t r : membersOf(t)) {
      const Node& tread = nodes_[r];
      forEachLevelNodeInColumns(tread.cell, rise_reach_columns_, [&](uint32_t q) {
        const Node& other = nodes_[q];
        if (other.region < 0 || other.region == static_cast<int32_t>(t)) return;
        const double rise_m = std::abs(other.centroid_W.z() - tread.centroid_W.z());
        if (rise_m < lc.stairs_min_rise_m || rise_m > lc.stairs_max_rise_m) return;
        if ((other.centroid_W.head<2>() - tread.centroid_W.head<2>()).norm() > reach_m) return;
        const uint32_t a = position_of(t), b = position_of(static_cast<uint32_t>(other.region));
        flights.unite(a, b);
      });
    }
  }
  std::map<uint32_t, std::vector<uint32_t>> flight_regions;  // root -> its regions
  for (uint32_t i = 0; i < linked.size(); ++i) flight_regions[flights.find(i)].push_back(linked[i]);

  struct Found {
    StairsFlight flight;
    Eigen::Vector2d direction;     // horizontal, bottom to top
    std::vector<uint32_t> treads;  // nodes
  };
  std::vector<Found> found;
  for (auto& [root, list] : flight_regions) {
    for (const uint32_t g : list) {
      if (!regions_[g].measured) measureRegion(g, cells);
    }
    size_t treads = 0;
    for (const uint32_t g : list) treads += regions_[g].tread ? 1 : 0;
    if (static_cast<int>(treads) < lc.stairs_min_steps) continue;
    // By height, and regions of one height by their first polygon id, whatever the history.
    std::unordered_map<uint32_t, uint64_t> first_id;
    for (const uint32_t g : list) {
      uint64_t id = std::numeric_limits<uint64_t>::max();
      for (const uint32_t m : membersOf(g)) id = std::min(id, nodes_[m].polygon_id);
      first_id[g] = id;
    }
    std::sort(list.begin(), list.end(), [&](uint32_t a, uint32_t b) {
      return std::pair(regions_[a].z_m, first_id[a]) < std::pair(regions_[b].z_m, first_id[b]);
    });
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
    for (const uint32_t g : list) {
      const Region& r = regions_[g];
      if (levels.empty() || r.z_m - level_base_z >= lc.stairs_min_rise_m) {
        levels.emplace_back();
        level_base_z = r.z_m;
      }
      Level& level = levels.back();
      level.z_sum += r.area_m2 * r.z_m;
      level.area_m2 += r.area_m2;
      if (r.tread) {
        level.tread_center_sum += r.area_m2 * r.center_W;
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
    Found f;
    f.flight.steps = static_cast<int>(heights.size()) - 1;
    f.flight.rise_m = (heights.back() - heights.front()) / f.flight.steps;
    const Eigen::Vector2d along =
        tread_centers.size() >= 2 ? Eigen::Vector2d(tread_centers.back() - tread_centers.front())
                                  : Eigen::Vector2d::Zero();
    f.flight.run_m = tread_centers.size() >= 2
                         ? along.norm() / static_cast<double>(tread_centers.size() - 1)
                         : 0;
    f.direction = along.norm() > 0 ? Eigen::Vector2d(along.normalized()) : Eigen::Vector2d::Zero();
    for (const uint32_t g : list) {
      if (!regions_[g].tread) continue;
      std::vector<uint32_t> members = membersOf(g);
      std::sort(members.begin(), members.end(), [&](uint32_t a, uint32_t b) {
        return nodes_[a].polygon_id < nodes_[b].polygon_id;
      });
      for (const uint32_t r : members) {
        nodes_[r].stairs = true;
        stairs_nodes_.push_back(r);
        f.flight.tread_ids.push_back(nodes_[r].polygon_id);
        f.treads.push_back(r);
      }
    }
    found.push_back(std::move(f));
  }
  // Risers: vertical polygons facing along a flight (not its side walls) within the search
  // radius of one of its treads; searched from the treads, which are few.
  const double riser_alignment = std::cos(30.0 * kDegToRad);
  for (const Found& f : found) {
    for (const uint32_t t : f.treads) {
      forEachInBox(nodes_[t].cell, riser_box_, [&](uint32_t r) {
        Node& riser = nodes_[r];
        if (riser.angle_class != Label::kVertical || riser.stairs) return;
        if ((nodes_[t].centroid_W - riser.centroid_W).norm() > lc.stairs_search_radius_m) return;
        if (std::abs(f.direction.dot(riser.up_normal_W.head<2>())) <= riser_alignment) return;
        riser.stairs = true;
        stairs_nodes_.push_back(r);
      });
    }
  }
  changed.insert(changed.end(), stairs_nodes_.begin(), stairs_nodes_.end());
  // Flights in the order of their first polygon ids, whatever the history of the map.
  std::sort(found.begin(), found.end(),
            [](const Found& a, const Found& b) { return a.flight.tread_ids < b.flight.tread_ids; });
  stairs_.clear();
  for (Found& f : found) stairs_.push_back(std::move(f.flight));
}

int32_t LabelGraph::SlotIndex::find(const CellKey& key) const {
  if (key.inPackableRange()) return packed_.find(key.packed());
  const auto it = far_.find(key);
  return it == far_.end() ? -1 : static_cast<int32_t>(it->second);
}

int32_t LabelGraph::SlotIndex::findOrInsert(const CellKey& key, int32_t next) {
  if (key.inPackableRange()) return packed_.insert(key.packed(), next).first;
  return static_cast<int32_t>(far_.try_emplace(key, next).first->second);
}

size_t LabelGraph::SlotIndex::memoryBytes() const {
  // A far key's hash node holds the key, the slot and a next pointer (plus the cached hash).
  return packed_.memoryBytes() + far_.bucket_count() * sizeof(void*) +
         far_.size() * (sizeof(std::pair<const CellKey, uint32_t>) + 2 * sizeof(void*));
}

const std::vector<uint32_t>* LabelGraph::nodesOf(const CellKey& key) const {
  const int32_t slot = cell_slot_of_.find(key);
  return slot < 0 ? nullptr : &cell_slots_[static_cast<size_t>(slot)].nodes;
}

std::vector<uint32_t>& LabelGraph::nodesFor(const CellKey& key) {
  const auto next = static_cast<int32_t>(cell_slots_.size());
  const int32_t slot = cell_slot_of_.findOrInsert(key, next);
  if (slot == next) cell_slots_.push_back({key, {}});
  return cell_slots_[static_cast<size_t>(slot)].nodes;
}

void LabelGraph::addToColumn(uint32_t n) {
  const auto next = static_cast<int32_t>(column_nodes_.size());
  const int32_t slot = column_slot_of_.findOrInsert(columnOf(nodes_[n].cell), next);
  if (slot == next) column_nodes_.emplace_back();
  column_nodes_[static_cast<size_t>(slot)].push_back(n);
}

void LabelGraph::removeFromColumn(uint32_t n) {
  const int32_t slot = column_slot_of_.find(columnOf(nodes_[n].cell));
  FLATLAND_CHECK(slot >= 0, "a level node outside the column index");
  std::erase(column_nodes_[static_cast<size_t>(slot)], n);
}

template <typename Fn>
void LabelGraph::forEachLevelNodeInColumns(const CellKey& key, int32_t reach, Fn&& fn) const {
  auto visit = [&](int32_t slot) {
    if (slot < 0) return;
    for (const uint32_t n : column_nodes_[static_cast<size_t>(slot)]) fn(n);
  };
  // Well inside the packable range a column's packed key is the key's plus an offset, as in
  // forEachCellInBox.
  auto deep = [&](int32_t v) { return std::abs(v) + reach < CellKey::kMaxAbsCoordinate; };
  const bool fast = deep(key.x) && deep(key.y);
  const uint64_t packed = fast ? columnOf(key).packed() : 0;
  for (int32_t dx = -reach; dx <= reach; ++dx) {
    for (int32_t dy = -reach; dy <= reach; ++dy) {
      visit(fast ? column_slot_of_.findPacked(packed + CellKey::packedOffset(dx, dy, 0))
                 : column_slot_of_.find(columnOf(key.offset(dx, dy, 0))));
    }
  }
}

template <typename Fn>
void LabelGraph::forEachCellInBox(const CellKey& key, const Box& box, Fn&& fn) const {
  // Well inside the packable range, a box cell's packed key is the key's plus its offset.
  auto deep = [&](int32_t v) { return std::abs(v) + box.reach < CellKey::kMaxAbsCoordinate; };
  if (deep(key.x) && deep(key.y) && deep(key.z)) {
    const uint64_t packed = key.packed();
    for (const BoxCell& c : box.cells) {
      const int32_t slot = cell_slot_of_.findPacked(packed + c.packed_offset);
      if (slot < 0 || cell_slots_[static_cast<size_t>(slot)].nodes.empty()) continue;
      fn(key.offset(c.dx, c.dy, c.dz), cell_slots_[static_cast<size_t>(slot)].nodes);
    }
    return;
  }
  for (const BoxCell& c : box.cells) {
    const CellKey cell = key.offset(c.dx, c.dy, c.dz);
    const std::vector<uint32_t>* nodes = nodesOf(cell);
    if (nodes && !nodes->empty()) fn(cell, *nodes);
  }
}

template <typename Fn>
void LabelGraph::forEachInBox(const CellKey& key, const Box& box, Fn&& fn) const {
  forEachCellInBox(key, box, [&](const CellKey&, const std::vector<uint32_t>& nodes) {
    for (const uint32_t n : nodes) fn(n);
  });
}

const MapPolygon& LabelGraph::polygonOf(uint32_t n, const CellMap& cells) const {
  const auto cell = cells.find(nodes_[n].cell);
  FLATLAND_CHECK(cell != cells.end(), "labels out of step with the map");
  const std::vector<MapPolygon>& polygons = cell->second.polygons;
  const auto it = std::find_if(polygons.begin(), polygons.end(),
                               [&](const MapPolygon& p) { return p.id == nodes_[n].polygon_id; });
  FLATLAND_CHECK(it != polygons.end(), "labels out of step with the map");
  return *it;
}

Label LabelGraph::labelOf(const Node& node) const {
  if (node.stairs) return Label::kStairs;
  if (node.angle_class == Label::kLevel && node.ground) return Label::kGround;
  return node.angle_class;
}

size_t LabelGraph::memoryBytes() const {
  size_t bytes = nodes_.capacity() * sizeof(Node) + marks_.capacity() * sizeof(uint32_t) +
                 (free_nodes_.capacity() + free_regions_.capacity() + tread_regions_.capacity() +
                  stairs_nodes_.capacity()) *
                     sizeof(uint32_t) +
                 regions_.capacity() * sizeof(Region);
  for (const Node& node : nodes_)
    bytes += (node.ground_links.capacity() + node.region_links.capacity()) * sizeof(uint32_t);
  for (const Region& region : regions_) bytes += region.members.capacity() * sizeof(uint32_t);
  bytes += cell_slots_.capacity() * sizeof(CellNodes) + cell_slot_of_.memoryBytes();
  for (const CellNodes& slot : cell_slots_) bytes += slot.nodes.capacity() * sizeof(uint32_t);
  bytes += column_nodes_.capacity() * sizeof(column_nodes_[0]) + column_slot_of_.memoryBytes();
  for (const auto& column : column_nodes_) bytes += column.capacity() * sizeof(uint32_t);
  return bytes;
}

}  // namespace flatland::mapping
