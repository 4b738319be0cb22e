// libFuzzer target: geometry chunks as a client (flatland-cli, the client library) decodes
// them from a server: any bytes as a GeometryChunk, then decodeChunk. A chunk that decodes must
// hold what its header declares, every vertex and point finite.
#include "flatland/v1/flatland.pb.h"
#include "fuzz_support.h"
#include "protocol/geometry_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  flatland::v1::GeometryChunk chunk;
  if (!chunk.ParseFromArray(data, static_cast<int>(size))) return 0;
  auto decoded = flatland::protocol::decodeChunk(chunk);
  if (!decoded.ok()) return 0;
  if (decoded->points.size() != chunk.point_count() ||
      decoded->polygons.size() != chunk.polygon_count())
    __builtin_trap();
  for (const auto& point : decoded->points)
    if (!point.position_W.allFinite()) __builtin_trap();
  for (const auto& polygon : decoded->polygons)
    for (const auto& v : polygon.vertices_W)
      if (!v.allFinite()) __builtin_trap();
  return 0;
}
