// Stored maps and exports. A .flmap file holds the whole PolygonMap (cells, polygons, labels,
// surfels, versions); it is written to a temporary file, fsynced and renamed, so a crash
// leaves either the old or the new file. PLY exports the labelled polygons for MeshLab,
// Blender or Open3D.
#pragma once

#include <string>
#include <string_view>

#include "core/status.h"
#include "mapping/polygon_map.h"

namespace flatland::mapping {

inline constexpr uint32_t kMapFormatVersion = 1;

// `source`: what the map was made from (flatland-server's source.uri), stored with it.
Status saveMap(const PolygonMap& map, const std::string& path, const std::string& source = {});

// Fails with NotFound (no file), DataLoss (bad magic, truncated body, checksum mismatch,
// undecodable body) or InvalidArgument (other format version, cell size differing from
// `config`), each naming the file.
StatusOr<PolygonMap> loadMap(const std::string& path, const MappingConfig& config);
// The source a stored map was made from; empty when the file does not record one. Errors as
// loadMap's.
StatusOr<std::string> storedMapSource(const std::string& path);

// Binary little-endian PLY: one face per polygon, vertices with position, colour (the
// paper's label colours) and a `label` property (flatland.v1.Label numbers).
Status exportPly(const PolygonMap& map, const std::string& path);

// The map as the bytes of a file: "flmap" (what saveMap writes), "ply" (what exportPly
// writes) or "glb" (glTF 2.0 binary: the polygons as a triangle mesh in the label colours, y
// up, for three.js and Blender). InvalidArgument for another format.
StatusOr<std::string> mapBytes(const PolygonMap& map, std::string_view format);

}  // namespace flatland::mapping
