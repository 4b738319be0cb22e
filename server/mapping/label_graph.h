// Semantic labels (JFR 2009 section 5.4), kept up to date from map update to map update:
// level / vertical / unknown by normal angle, ground by a wave from the seeds at z = 0, stairs
// by Algorithm 2 (level treads linked by a rise; open risers count too).
//
// The map grows without bound, so an update must not relabel all of it. The graph keeps, per
// polygon, its angle class and its links to the level polygons of the neighbouring cells. An
// update links again only the polygons of the cells it changed, and recomputes only the
// ground components and level regions those reach. Flights are found again from the treads,
// which are few. The labels are those a relabelling of the whole map gives.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "core/cell_key.h"
#include "core/flat_index.h"
#include "core/label.h"
#include "mapping/map_cell.h"
#include "mapping/mapping_config.h"

namespace flatland::mapping {

struct LabelChange {
  CellKey cell;
  uint64_t polygon_id = 0;
  Label label = Label::kUnknown;
};

class LabelGraph {
 public:
  explicit LabelGraph(const MappingConfig& config);

  // Brings the labels up to date with `cells` after the polygons of `changed_cells` were
  // added, merged, replaced or removed; every other cell's polygons must be as at the last
  // call (a cell touched in any way may be listed). Returns the polygons whose label changes:
  // the caller sets them.
  std::vector<LabelChange> update(const CellMap& cells, std::span<const CellKey> changed_cells);
  // Forgets every polygon: the next update lists all cells.
  void clear();

  const std::vector<StairsFlight>& stairs() const { return stairs_; }
  size_t memoryBytes() const;

 private:
  // The 2D scatter of a polygon's vertices (x and y in W) about their mean, which sums
  // polygon by polygon into a region's without the cancellation of raw moments.
  struct VertexScatter {
    double count = 0;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  };
  struct Node {  // one polygon of the map
    CellKey cell;
    uint64_t polygon_id = 0;
    int64_t support = 0;                  // the polygon's, when last seen: merging adds to it
    Label angle_class = Label::kUnknown;  // kLevel, kVertical, kRamp or kUnknown
    Label label = Label::kUnknown;        // as the map has it
    bool alive = false;
    bool ground = false;
    bool stairs = false;  // a tread of a flight, or a riser
    int32_t region = -1;  // level polygons: their level region
    Eigen::Vector3d centroid_W = Eigen::Vector3d::Zero();
    Eigen::Vector3d up_normal_W = Eigen::Vector3d::Zero();  // the normal, turned upwards
    double area_m2 = 0;
    VertexScatter vertices;
    // Level polygons: the level polygons of neighbouring cells the ground wave crosses to, and
    // those in the same level region (similar and close), both ways.
    std::vector<uint32_t> ground_links, region_links;
  };
  struct Region {                   // level polygons joined by region links
    std::vector<uint32_t> members;  // may still hold polygons that left it (see membersOf)
    uint32_t size = 0;              // polygons in it
    uint32_t ground_count = 0;      // of them, ground
    bool alive = false;
    bool tread = false;
    bool measured = false;        // its measures below are those of its polygons now
    double z_m = 0, area_m2 = 0;  // area-weighted
    Eigen::Vector2d center_W = Eigen::Vector2d::Zero();
  };
  struct BoxCell {
    int32_t dx, dy, dz;
    uint64_t packed_offset;  // CellKey::packedOffset(dx, dy, dz)
  };
  struct Box {
    std::vector<BoxCell> cells;
    int32_t reach = 0;  // cells, along any axis
  };

  // What one update works through.
  struct Work {
    // Nodes whose class, seed or links changed, and new ones: the components that changed are
    // those they reach.
    std::vector<uint32_t> dirty;
    // Groups of nodes that a lost link or polygon joined, which a region may no longer join:
    // group g is split_nodes[split_begins[g]] up to the next group's first.
    std::vector<uint32_t> split_nodes, split_begins;
    std::vector<std::pair<uint32_t, const MapPolygon*>> relink;  // new and changed polygons
    struct Before {  // a changed polygon's node as it was
      uint32_t node;
      Label angle_class;
      bool seed;
      std::vector<uint32_t> ground_links, region_links;
    };
    std::vector<Before> changed;
  };

  // Brings the cell's nodes in step with its polygons: new, changed (more support) and gone.
  void syncCell(const CellKey& key, const CellMap& cells, Work& work);
  uint32_t newNode();
  void setPolygon(uint32_t node, const CellKey& key, const MapPolygon& polygon);
  void removeNode(uint32_t node, Work& work);
  void link(std::span<const std::pair<uint32_t, const MapPolygon*>> nodes, const CellMap& cells);
  void compareLinks(Work::Before& before, Work& work);
  bool isSeed(const Node& node) const {
    return node.angle_class == Label::kLevel &&
           std::abs(node.centroid_W.z()) < config_.labels.ground_seed_height_m;
  }
  // Ground flags of the components reached from `dirty`; appends the nodes whose flag changed.
  void updateGround(std::span<const uint32_t> dirty, std::vector<uint32_t>& changed);
  // Regions follow the new and lost links: regions a new link joins merge (the smaller into
  // the larger), and a region that may have split is searched (splitCheck).
  void updateRegions(Work& work);
  // Searches the region links from every node of `group` at once, a node each in turn;
  // searches that meet join. Joined searches that run out have gone through a whole region,
  // which gets a region of its own. Stops when one set of searches is left running, and
  // returns a node of it (-1: none), which keeps its region.
  int64_t splitCheck(std::span<const uint32_t> group);
  uint32_t newRegion();
  void joinRegion(uint32_t node, uint32_t region);
  void leaveRegion(uint32_t node);
  void setGround(uint32_t node, bool ground);
  // The region's polygons, first dropping those that left it.
  const std::vector<uint32_t>& membersOf(uint32_t region);
  // Height, area and center; tread or not when it holds no ground.
  void measureRegion(uint32_t region, const CellMap& cells);
  // Stairs flags of all nodes, from the tread regions; appends the nodes whose flag may have
  // changed.
  void findFlights(const CellMap& cells, std::vector<uint32_t>& changed);
  // The cell's nodes (null: none ever); nodesFor makes its slot.
  const std::vector<uint32_t>* nodesOf(const CellKey& key) const;
  std::vector<uint32_t>& nodesFor(const CellKey& key);
  // Calls fn(cell, its nodes) for the cells of the box around `key` that have nodes.
  template <typename Fn>
  void forEachCellInBox(const CellKey& key, const Box& box, Fn&& fn) const;
  template <typename Fn>
  void forEachInBox(const CellKey& key, const Box& box, Fn&& fn) const;
  // The column index of level nodes follows a node's class and cell (setPolygon, removeNode).
  static CellKey columnOf(const CellKey& cell) { return {cell.x, cell.y, 0}; }
  void addToColumn(uint32_t node);
  void removeFromColumn(uint32_t node);
  // Calls fn(node) for the level nodes of the columns within `reach` columns of `key`'s.
  template <typename Fn>
  void forEachLevelNodeInColumns(const CellKey& key, int32_t reach, Fn&& fn) const;
  const MapPolygon& polygonOf(uint32_t node, const CellMap& cells) const;
  Label labelOf(const Node& node) const;
  // Marks `node` for the pass numbered `pass`; false when it already was.
  bool mark(uint32_t node, uint32_t pass) {
    if (marks_[node] == pass) return false;
    marks_[node] = pass;
    return true;
  }

  // Slots by cell key, which stay when they empty: keys in packable range find theirs by an
  // open-addressing index on packed keys, the others (far beyond any map, as a corrupt file
  // may hold) by a hash map.
  class SlotIndex {
   public:
    int32_t find(const CellKey& key) const;  // -1: none
    int32_t findPacked(uint64_t packed_key) const { return packed_.find(packed_key); }
    // The key's slot, which is `next` when it had none.
    int32_t findOrInsert(const CellKey& key, int32_t next);
    size_t memoryBytes() const;

   private:
    FlatIndex packed_;
    std::unordered_map<CellKey, uint32_t, CellKeyHash> far_;
  };

  MappingConfig config_;
  double level_cos_, vertical_cos_, ramp_min_cos_, ramp_max_cos_, grow_cos_, merge_cos_;
  Box neighbours_, riser_box_;
  int32_t rise_reach_columns_;  // a tread's rise links reach this many columns
  std::vector<Node> nodes_;
  std::vector<uint32_t> free_nodes_;
  // Per cell its nodes, in polygon order.
  struct CellNodes {
    CellKey key;
    std::vector<uint32_t> nodes;
  };
  std::vector<CellNodes> cell_slots_;
  SlotIndex cell_slot_of_;
  // Per column of cells (one x and y, every z) its level nodes: a tread's rise links are
  // sought in 7 x 7 columns instead of the 392 cells around it a rise away, each a probe.
  std::vector<std::vector<uint32_t>> column_nodes_;
  SlotIndex column_slot_of_;  // by columnOf(cell)
  std::vector<Region> regions_;
  std::vector<uint32_t> free_regions_;
  std::vector<uint32_t> tread_regions_;    // may hold dead or repeated entries until compacted
  std::vector<uint32_t> stairs_nodes_;     // those with the stairs flag at the last update
  std::vector<uint32_t> marks_;            // per node: the last pass that marked it
  std::vector<uint32_t> owner_;            // per node: the search that reached it (splitCheck)
  std::vector<uint32_t> changed_regions_;  // in this update: joined, left, moved or reground
  uint32_t pass_ = 0;
  std::vector<StairsFlight> stairs_;
};

}  // namespace flatland::mapping
