#include "app/terrain_snapshot.h"

namespace flatland::app {

std::vector<planning::TerrainPolygon> terrainOf(const mapping::PolygonMap& map) {
  std::vector<planning::TerrainPolygon> out;
  out.reserve(map.polygonCount());
  for (const auto& [key, cell] : map.cells()) {
    for (const auto& p : cell.polygons) out.push_back({p.id, p.label, p.polygon});
  }
  return out;
}

}  // namespace flatland::app
