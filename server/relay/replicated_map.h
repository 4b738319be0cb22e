// A relay's copy of one robot's map, filled from the NATS bucket (relay/server_relay.h) and
// streamed to the relay's viewers like the server's own (streaming::BlockSource): the
// blocks as the server encoded them, in every view mode, at the version of the newest head.
#pragma once

#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>

#include "streaming/block_source.h"

namespace flatland::relay {

class ReplicatedMap : public streaming::BlockSource {
 public:
  // `config`: the relay's budgets and rates; chunk_block_cells comes with the first head.
  explicit ReplicatedMap(streaming::StreamingConfig config);

  // A value of the robot's key `key` (NAME.head or NAME.MODE.X.Y.Z). InvalidArgument for a
  // value that does not parse or a head whose cells differ from the first one's.
  Status apply(std::string_view key, std::string_view value);
  // Whether a head has come (before it the map has no cell size, nothing to serve).
  bool hasHead() const;
  std::string serverVersion() const;
  size_t blockCount() const;

  uint64_t version() const override;
  double cellSizeM() const override;
  const streaming::StreamingConfig& config() const override { return config_; }
  streaming::BlockChanges changedBlocks(uint64_t since) const override;
  StatusOr<std::shared_ptr<const streaming::EncodedBlock>> block(const CellKey& block,
                                                                 v1::ViewMode mode) override;

 private:
  struct Block {
    uint64_t version = 0;  // the newest record's map version, of any mode
    std::array<std::shared_ptr<const streaming::EncodedBlock>, 4> by_mode;
  };
  Status applyHead(std::string_view value);
  Status applyBlock(std::string_view value);

  streaming::StreamingConfig config_;  // chunk_block_cells fixed by the first head
  mutable std::mutex mutex_;
  bool has_head_ = false;
  uint64_t version_ = 0;
  double cell_size_m_ = 0;
  std::string server_version_;
  std::unordered_map<CellKey, Block, CellKeyHash> blocks_;
};

}  // namespace flatland::relay
