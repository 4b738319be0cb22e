#include "relay/replicated_map.h"

#include <algorithm>

#include "flatland/nats/v1/relay.pb.h"

namespace flatland::relay {

ReplicatedMap::ReplicatedMap(streaming::StreamingConfig config) : config_(std::move(config)) {}

Status ReplicatedMap::apply(std::string_view key, std::string_view value) {
  return key.ends_with(".head") ? applyHead(value) : applyBlock(value);
}

Status ReplicatedMap::applyHead(std::string_view value) {
  nats::v1::MapHead head;
  if (!head.ParseFromArray(value.data(), static_cast<int>(value.size())))
    return invalidArgument("relay: a map head that is not a MapHead");
  if (!(head.cell_size_m() > 0) || head.block_cells() == 0)
    return invalidArgument("relay: a map head without cell size or block cells");
  std::lock_guard lock(mutex_);
  if (has_head_ && (head.cell_size_m() != cell_size_m_ ||
                    static_cast<int>(head.block_cells()) != config_.chunk_block_cells))
    return invalidArgument(
        "relay: the robot's map changed its cells (" + std::to_string(head.cell_size_m()) + " m, " +
        std::to_string(head.block_cells()) + " per block); restart the relay to serve the new map");
  if (!has_head_) {
    cell_size_m_ = head.cell_size_m();
    config_.chunk_block_cells = static_cast<int>(head.block_cells());
    has_head_ = true;
  }
  // Versions only increase: a head older than the one held (a bucket caught up anew) waits
  // for its newer blocks, which come with a newer head.
  version_ = std::max(version_, head.map_version());
  server_version_ = head.server_version();
  return okStatus();
}

Status ReplicatedMap::applyBlock(std::string_view value) {
  nats::v1::BlockRecord record;
  if (!record.ParseFromArray(value.data(), static_cast<int>(value.size())))
    return invalidArgument("relay: a block that is not a BlockRecord");
  const v1::ViewMode mode = record.mode();
  if (mode != v1::VIEW_MODE_SCHEMATIC && mode != v1::VIEW_MODE_ACTUAL &&
      mode != v1::VIEW_MODE_HYBRID)
    return invalidArgument("relay: a block record of view mode " + std::to_string(mode));
  auto encoded = std::make_shared<streaming::EncodedBlock>();
  for (v1::GeometryChunk& chunk : *record.mutable_chunks()) {
    encoded->bytes += chunk.ByteSizeLong();
    encoded->polygons += chunk.polygon_count();
    encoded->points += chunk.point_count();
    encoded->chunks.push_back(std::make_shared<const v1::GeometryChunk>(std::move(chunk)));
  }
  for (const nats::v1::EmptyCell& empty : record.empty_cells())
    encoded->empty_cells.emplace_back(CellKey{empty.cell().x(), empty.cell().y(), empty.cell().z()},
                                      empty.hidden_since());
  const CellKey key{record.block().x(), record.block().y(), record.block().z()};
  std::lock_guard lock(mutex_);
  Block& block = blocks_[key];
  block.version = std::max(block.version, record.map_version());
  block.by_mode[mode] = std::move(encoded);
  return okStatus();
}

bool ReplicatedMap::hasHead() const {
  std::lock_guard lock(mutex_);
  return has_head_;
}

std::string ReplicatedMap::serverVersion() const {
  std::lock_guard lock(mutex_);
  return server_version_;
}

size_t ReplicatedMap::blockCount() const {
  std::lock_guard lock(mutex_);
  return blocks_.size();
}

uint64_t ReplicatedMap::version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

double ReplicatedMap::cellSizeM() const {
  std::lock_guard lock(mutex_);
  return cell_size_m_;
}

streaming::BlockChanges ReplicatedMap::changedBlocks(uint64_t since) const {
  std::lock_guard lock(mutex_);
  streaming::BlockChanges changes;
  changes.version = version_;
  for (const auto& [key, block] : blocks_)
    if (block.version > since) changes.blocks.push_back(key);
  return changes;
}

StatusOr<std::shared_ptr<const streaming::EncodedBlock>> ReplicatedMap::block(const CellKey& key,
                                                                              v1::ViewMode mode) {
  std::lock_guard lock(mutex_);
  const auto found = blocks_.find(key);
  if (found == blocks_.end() || !found->second.by_mode[mode])
    return std::make_shared<const streaming::EncodedBlock>();
  return found->second.by_mode[mode];
}

}  // namespace flatland::relay
