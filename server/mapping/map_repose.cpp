// PolygonMap::repose: the map follows a loop closure's corrected keyframe poses.
#include <algorithm>

#include "mapping/polygon_map.h"

namespace flatland::mapping {
namespace {

StatusOr<ConvexPolygon> transformed(const ConvexPolygon& polygon, const Pose& T) {
  std::vector<Eigen::Vector3d> vertices;
  vertices.reserve(polygon.vertices3d().size());
  for (const Eigen::Vector3d& v : polygon.vertices3d()) vertices.push_back(T * v);
  const Eigen::Vector3d normal = T.rotation() * polygon.plane().normal();
  return ConvexPolygon::fromPoints(Plane::throughPoint(normal, vertices.front()), vertices);
}

}  // namespace

UpdateStats PolygonMap::repose(const std::unordered_map<uint64_t, Pose>& corrections) {
  UpdateStats stats;
  if (corrections.empty()) return stats;
  ++version_;
  auto correctionOf = [&](uint64_t keyframe_id) -> const Pose* {
    const auto it = corrections.find(keyframe_id);
    return it == corrections.end() ? nullptr : &it->second;
  };
  // Take out everything anchored to a moved keyframe first, so that nothing merges into a
  // polygon that is about to move itself.
  std::vector<std::pair<MapPolygon, const Pose*>> polygons;
  std::vector<std::pair<Surfel, const Pose*>> surfels;
  for (auto& [key, cell] : cells_) {
    const size_t before = cell.polygons.size() + cell.surfels.size();
    std::erase_if(cell.polygons, [&](MapPolygon& p) {
      const Pose* T = correctionOf(p.keyframe_id);
      if (T) polygons.emplace_back(std::move(p), T);
      return T != nullptr;
    });
    std::erase_if(cell.surfels, [&](const Surfel& s) {
      const Pose* T = correctionOf(s.keyframe_id);
      if (T) surfels.emplace_back(s, T);
      return T != nullptr;
    });
    if (cell.polygons.size() + cell.surfels.size() != before) touch(key, cell);
  }
  std::vector<CellKey> updated;
  for (auto& [polygon, T] : polygons) {
    auto moved = transformed(polygon.polygon, *T);
    if (!moved.ok()) continue;
    polygon.polygon = std::move(moved).value();
    const CellKey key = CellKey::fromPoint(polygon.polygon.centroid(), config_.cell_size_m);
    merge(key, std::move(polygon), stats);
    updated.push_back(key);
  }
  for (auto& [surfel, T] : surfels) {
    surfel.position_W = (*T * surfel.position_W.cast<double>()).cast<float>();
    surfel.normal_W = (T->rotation() * surfel.normal_W.cast<double>()).cast<float>();
    insertSurfel(surfel);
  }
  refine(updated, stats);
  relabel(changedSince(version_ - 1), stats);
  stats.cells_changed = changedSince(version_ - 1).size();
  return stats;
}

void PolygonMap::insertSurfel(const Surfel& surfel) {
  const CellKey key = CellKey::fromPoint(surfel.position_W.cast<double>(), config_.cell_size_m);
  MapCell& cell = cells_[key];
  const uint8_t index =
      subcellIndex(surfel.position_W - key.minCorner(config_.cell_size_m).cast<float>());
  const auto same = std::find_if(cell.surfels.begin(), cell.surfels.end(),
                                 [&](const Surfel& s) { return s.subcell == index; });
  if (same == cell.surfels.end()) {
    if (cell.surfels.size() >= static_cast<size_t>(config_.hybrid.max_points_per_cell)) return;
    cell.surfels.push_back(surfel);
    cell.surfels.back().subcell = index;
  } else {
    // Two running means of one point cell become one, weighted by their counts.
    const float w =
        static_cast<float>(surfel.count) / static_cast<float>(same->count + surfel.count);
    same->position_W += w * (surfel.position_W - same->position_W);
    same->color += w * (surfel.color - same->color);
    if (same->normal_W.isZero()) same->normal_W = surfel.normal_W;
    same->count += surfel.count;
  }
  touch(key, cell);
}

}  // namespace flatland::mapping
