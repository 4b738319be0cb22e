#include "protocol/map_replica.h"

#include <string>

namespace flatland::protocol {

Status MapReplica::apply(const v1::MapDelta& delta) {
  if (!delta.full_snapshot() && delta.from_version() != version_) {
    return failedPrecondition("map delta from version " + std::to_string(delta.from_version()) +
                              " does not follow the replica's version " + std::to_string(version_));
  }
  if (delta.to_version() < delta.from_version()) {
    return dataLoss("map delta goes back from version " + std::to_string(delta.from_version()) +
                    " to " + std::to_string(delta.to_version()));
  }
  std::vector<DecodedChunk> decoded;
  decoded.reserve(delta.chunks_size());
  for (const v1::GeometryChunk& chunk : delta.chunks()) {
    auto one = decodeChunk(chunk);
    if (!one.ok()) return one.status();
    decoded.push_back(std::move(*one));
  }
  if (delta.full_snapshot()) {
    chunks_.clear();
    chunk_of_cell_.clear();
  }
  for (const DecodedChunk& chunk : decoded)
    for (const CellKey& key : chunk.cells) drop(key);
  for (const v1::CellId& id : delta.removed_cells()) drop({id.x(), id.y(), id.z()});
  for (DecodedChunk& chunk : decoded) {
    const uint64_t id = next_chunk_id_++;
    for (const CellKey& key : chunk.cells) chunk_of_cell_[key] = id;
    chunks_.emplace(id, std::move(chunk));
  }
  complete_ = !delta.more_follows();
  // A cut sequence keeps from_version until its last delta, which completes to_version.
  version_ = complete_ ? delta.to_version() : delta.from_version();
  return okStatus();
}

// Drops the whole chunk holding `key`: the server sends whole blocks, so the chunks of the
// same delta name every other cell of that chunk again.
void MapReplica::drop(const CellKey& key) {
  const auto held = chunk_of_cell_.find(key);
  if (held == chunk_of_cell_.end()) return;
  const auto chunk = chunks_.find(held->second);
  for (const CellKey& cell : chunk->second.cells) chunk_of_cell_.erase(cell);
  chunks_.erase(chunk);
}

std::vector<CellKey> MapReplica::cells() const {
  std::vector<CellKey> keys;
  keys.reserve(chunk_of_cell_.size());
  for (const auto& [key, chunk] : chunk_of_cell_) keys.push_back(key);
  return keys;
}

std::vector<const WirePolygon*> MapReplica::polygons() const {
  std::vector<const WirePolygon*> all;
  for (const auto& [id, chunk] : chunks_)
    for (const WirePolygon& polygon : chunk.polygons) all.push_back(&polygon);
  return all;
}

std::vector<const WirePoint*> MapReplica::points() const {
  std::vector<const WirePoint*> all;
  for (const auto& [id, chunk] : chunks_)
    for (const WirePoint& point : chunk.points) all.push_back(&point);
  return all;
}

}  // namespace flatland::protocol
