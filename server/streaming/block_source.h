// What the map streams to a client from (ClientStream, the /ws sessions): the map version,
// the blocks changed after a version, and each block's encoded chunks in a view mode. The
// server's own MapStreamer is one; a relay's copy of a robot's map (relay/replicated_map.h),
// filled from NATS, is another.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <utility>
#include <vector>

#include "core/cell_key.h"
#include "core/status.h"
#include "flatland/v1/flatland.pb.h"
#include "streaming/streaming_config.h"

namespace flatland::streaming {

// The blocks changed after a version, at the source's version then.
struct BlockChanges {
  uint64_t version = 0;
  std::vector<CellKey> blocks;
};

// One block in one view mode at its current version: its chunks and the cells that show
// nothing in that mode now, each with the version it stopped showing anything at (0: never
// shown).
struct EncodedBlock {
  std::vector<std::shared_ptr<const v1::GeometryChunk>> chunks;
  std::vector<std::pair<CellKey, uint64_t>> empty_cells;
  size_t bytes = 0;  // serialized size of the chunks
  uint32_t polygons = 0, points = 0;
};

class BlockSource {
 public:
  virtual ~BlockSource() = default;

  virtual uint64_t version() const = 0;
  virtual double cellSizeM() const = 0;
  // Budgets, rates and chunk_block_cells for the clients.
  virtual const StreamingConfig& config() const = 0;
  // The blocks changed after `since` (every block when since is 0).
  virtual BlockChanges changedBlocks(uint64_t since) const = 0;
  // `block` in `mode` now (no chunks when the source has no such block). Internal when
  // encoding fails.
  virtual StatusOr<std::shared_ptr<const EncodedBlock>> block(const CellKey& block,
                                                              v1::ViewMode mode) = 0;

  Eigen::Vector3d blockCenterW(const CellKey& block) const {
    return block.center(cellSizeM() * config().chunk_block_cells);
  }
};

}  // namespace flatland::streaming
