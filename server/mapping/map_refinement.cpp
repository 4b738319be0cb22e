// Refinement of updated cells (JFR 2009 section 5.3): lone polygons and duplicates are
// removed; the refined view replaces 2x2x2 blocks of mutually similar polygons by one.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <unordered_set>

#include "core/flat_index.h"
#include "mapping/polygon_map.h"

namespace flatland::mapping {

void PolygonMap::refine(const std::vector<CellKey>& updated, UpdateStats& stats) {
  std::unordered_set<CellKey, CellKeyHash> todo(updated.begin(), updated.end());
  // Each cell is found in the map's hash map once: an updated cell's neighbours are mostly
  // those of other updated cells too, and the map's nodes lie scattered through memory, a
  // cache miss or two each. Keys out of packable range (where packed() aliases) are found
  // every time.
  FlatIndex looked_up;  // packed key -> index in `found`
  looked_up.clear(4 * todo.size());
  std::vector<MapCell*> found;  // null: no such cell
  auto find = [&](const CellKey& key) -> MapCell* {
    auto in_map = [&] {
      const auto it = cells_.find(key);
      return it == cells_.end() ? nullptr : &it->second;
    };
    if (!key.inPackableRange()) return in_map();
    const auto [index, fresh] = looked_up.insert(key.packed(), static_cast<int32_t>(found.size()));
    if (fresh) found.push_back(in_map());
    return found[index];
  };
  // A cell's neighbours with polygons, looked up once for both tests below (erasing polygons
  // adds none).
  std::array<std::pair<CellKey, MapCell*>, 26> neighbours;
  for (const CellKey& key : todo) {
    MapCell& cell = cells_[key];
    if (cell.polygons.empty()) continue;
    size_t neighbour_count = 0;
    for (const CellKey& other_key : allNeighbours(key)) {
      MapCell* other = find(other_key);
      if (other != nullptr && !other->polygons.empty())
        neighbours[neighbour_count++] = {other_key, other};
    }
    if (config_.refine_remove_lone && neighbour_count == 0) {
      stats.removed_lone += cell.polygons.size();
      cell.polygons.clear();
      touch(key, cell);
      continue;
    }
    if (!config_.refine_remove_duplicates) continue;
    removeBoundaryGhosts(key, cell, stats);
    // A duplicate is the same surface seen in two neighbouring cells (e.g. a floor on a cell
    // boundary): similar, and one's centroid projects inside the other. The smaller support
    // goes. The centroid is tested first: most neighbours' polygons lie beside it, and the
    // test costs less than the polygons' distance.
    for (size_t k = 0; k < neighbour_count; ++k) {
      const auto& [other_key, other_cell] = neighbours[k];
      MapCell& other = *other_cell;
      for (size_t i = 0; i < cell.polygons.size(); ++i) {
        for (size_t j = 0; j < other.polygons.size(); ++j) {
          MapPolygon& a = cell.polygons[i];
          MapPolygon& b = other.polygons[j];
          const bool a_smaller = a.polygon.area() <= b.polygon.area();
          const ConvexPolygon& small = a_smaller ? a.polygon : b.polygon;
          const ConvexPolygon& large = a_smaller ? b.polygon : a.polygon;
          if (!large.containsProjection(small.centroid())) continue;
          if (!similar(a.polygon, b.polygon)) continue;
          ++stats.removed_duplicates;
          if (a.support < b.support) {
            cell.polygons.erase(cell.polygons.begin() + static_cast<long>(i));
            touch(key, cell);
            --i;
            break;
          }
          other.polygons.erase(other.polygons.begin() + static_cast<long>(j));
          touch(other_key, other);
          --j;
        }
      }
    }
  }
}

void PolygonMap::removeBoundaryGhosts(const CellKey& key, MapCell& cell, UpdateStats& stats) {
  // A polygon lying on a face of its cell, while the cell across that face holds a stronger
  // polygon reaching that face, is the noise tail of the neighbour's surface cut off by the
  // grid (or the same surface seen twice): it goes.
  const double cos_merge = std::cos(config_.merge_angle_deg * M_PI / 180.0);
  for (size_t i = 0; i < cell.polygons.size(); ++i) {
    const MapPolygon& p = cell.polygons[i];
    const Eigen::Vector3d n = p.polygon.plane().normal();
    const Eigen::Vector3d c = p.polygon.centroid();
    const Eigen::Vector3d lo = key.minCorner(config_.cell_size_m);
    bool ghost = false;
    for (int axis = 0; axis < 3 && !ghost; ++axis) {
      if (std::abs(n[axis]) < cos_merge) continue;  // not parallel to this axis' faces
      for (int side = 0; side < 2 && !ghost; ++side) {
        const double face = lo[axis] + side * config_.cell_size_m;
        if (std::abs(c[axis] - face) > config_.merge_distance_m) continue;
        const CellKey across =
            key.offset(axis == 0 ? 2 * side - 1 : 0, axis == 1 ? 2 * side - 1 : 0,
                       axis == 2 ? 2 * side - 1 : 0);
        const MapCell* other = this->cell(across);
        if (!other) continue;
        for (const MapPolygon& q : other->polygons) {
          if (q.support <= p.support) continue;
          for (const auto& v : q.polygon.vertices3d()) {
            if (std::abs(v[axis] - face) <= config_.merge_distance_m) ghost = true;
          }
        }
      }
    }
    if (!ghost) continue;
    cell.polygons.erase(cell.polygons.begin() + static_cast<long>(i));
    touch(key, cell);
    ++stats.removed_duplicates;
    --i;
  }
}

std::vector<MapPolygon> PolygonMap::refinedPolygons() const {
  auto block_of = [](const CellKey& k) {
    auto half = [](int32_t v) { return v >= 0 ? v / 2 : -((-v + 1) / 2); };  // floor(v / 2)
    return CellKey{half(k.x), half(k.y), half(k.z)};
  };
  std::map<CellKey, std::vector<const MapPolygon*>> blocks;
  for (const auto& [key, cell] : cells_) {
    for (const auto& p : cell.polygons) blocks[block_of(key)].push_back(&p);
  }
  std::vector<MapPolygon> out;
  for (const auto& [block, members] : blocks) {
    bool mutually_similar = config_.refine_super_polygons && members.size() >= 2;
    for (size_t i = 0; mutually_similar && i < members.size(); ++i) {
      for (size_t j = i + 1; mutually_similar && j < members.size(); ++j) {
        mutually_similar = similar(members[i]->polygon, members[j]->polygon) &&
                           members[i]->label == members[j]->label;
      }
    }
    std::optional<ConvexPolygon> super;
    if (mutually_similar) {
      std::vector<const ConvexPolygon*> polygons;
      std::vector<double> supports;
      for (const MapPolygon* m : members) {
        polygons.push_back(&m->polygon);
        supports.push_back(static_cast<double>(m->support));
      }
      if (auto average = weightedAverage(polygons, supports, config_.hull_tolerance_m);
          average.ok())
        super = std::move(*average);
    }
    if (!super) {
      for (const MapPolygon* m : members) out.push_back(*m);
      continue;
    }
    MapPolygon merged = *members[0];
    merged.polygon = std::move(*super);
    merged.support = 0;
    for (const MapPolygon* m : members) {
      merged.support += m->support;
      merged.id = std::min(merged.id, m->id);
      merged.version = std::max(merged.version, m->version);
    }
    out.push_back(std::move(merged));
  }
  return out;
}

}  // namespace flatland::mapping
