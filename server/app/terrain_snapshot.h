// The map as the planner sees it: every polygon of the polygonal map with its id and label.
#pragma once

#include <vector>

#include "mapping/polygon_map.h"
#include "planning/terrain.h"

namespace flatland::app {

std::vector<planning::TerrainPolygon> terrainOf(const mapping::PolygonMap& map);

}  // namespace flatland::app
