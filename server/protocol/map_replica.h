// A client's copy of the server's map, built by applying flatland.v1.MapDelta messages in
// order: each chunk replaces everything the replica holds for the cells it names, and the
// delta's removed cells lose their content. Used by the client library, the CLI and the
// streaming tests; the browser UI implements the same rule in TypeScript.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "core/cell_key.h"
#include "core/status.h"
#include "flatland/v1/flatland.pb.h"
#include "protocol/geometry_codec.h"

namespace flatland::protocol {

class MapReplica {
 public:
  // Applies one delta atomically. FailedPrecondition when it does not follow this replica
  // (from_version differs from version() and it is not a full snapshot); DataLoss when a chunk
  // does not decode. On error the replica is unchanged.
  Status apply(const v1::MapDelta& delta);

  // The map version the replica is complete at (0 before the first complete delta).
  uint64_t version() const { return version_; }
  // False while a delta sequence cut by the byte budget is still arriving.
  bool complete() const { return complete_; }

  // The cells with content, and their polygons and points.
  size_t cellCount() const { return chunk_of_cell_.size(); }
  std::vector<CellKey> cells() const;
  std::vector<const WirePolygon*> polygons() const;
  std::vector<const WirePoint*> points() const;

 private:
  void drop(const CellKey& key);

  std::unordered_map<uint64_t, DecodedChunk> chunks_;  // by local chunk id
  std::unordered_map<CellKey, uint64_t, CellKeyHash> chunk_of_cell_;
  uint64_t next_chunk_id_ = 0;
  uint64_t version_ = 0;
  bool complete_ = true;
};

}  // namespace flatland::protocol
