// Map streaming (docs/design.md, "Data flow and threads"): the mapper publishes the cells each
// keyframe changed; every client pulls deltas from the version it has, block by block (cubes of
// `chunk_block_cells` cells, the unit of a geometry chunk), nearest to the robot and its
// planned path first, under its byte budget. A block's chunks are cached per block version
// and shared by every viewer, and by the view modes that show the same cells alike (hybrid
// shares its polygons with schematic and its points with actual), so each cell's polygons
// and points are encoded once per version. Applying the deltas in order with
// protocol::MapReplica reproduces the map.
#pragma once

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/cell_key.h"
#include "core/label.h"
#include "flatland/v1/flatland.pb.h"
#include "mapping/polygon_map.h"
#include "protocol/geometry_codec.h"
#include "streaming/block_source.h"
#include "streaming/streaming_config.h"

namespace flatland::streaming {

using Clock = std::chrono::steady_clock;
using CellChange = mapping::CellSnapshot;  // null: gone
using mapping::changedCells;               // what the mapper publishes to the streamer

// What a cell shows in a view mode: schematic = its polygons, actual = its surfels, hybrid =
// polygons of `polygon_labels` or else surfels (JFR 2009 section 5.5). Points take the label
// of the cell's best-supported polygon.
protocol::CellContent cellContent(const CellKey& key, const mapping::MapCell& cell,
                                  v1::ViewMode mode, const std::vector<Label>& polygon_labels);

class MapStreamer : public BlockSource {
 public:
  MapStreamer(StreamingConfig config, double cell_size_m, std::vector<Label> polygon_labels);

  // The cells map version `version` changed (mapper thread). Versions only increase.
  void publish(uint64_t version, std::vector<CellChange> changed);
  uint64_t version() const override;
  double cellSizeM() const override { return cell_size_m_; }
  const StreamingConfig& config() const override { return config_; }

  // Every cell with content at version() (for exports), and that version.
  std::pair<uint64_t, std::vector<CellChange>> snapshot() const;

  BlockChanges changedBlocks(uint64_t since) const override;
  // Encodes or returns the cached encoding.
  StatusOr<std::shared_ptr<const EncodedBlock>> block(const CellKey& block,
                                                      v1::ViewMode mode) override;

  // What one block's cells show in `mode` now, unencoded (cells showing nothing left out),
  // and the block's version (0: no such block).
  struct BlockContent {
    uint64_t version = 0;
    std::vector<protocol::CellContent> cells;
  };
  BlockContent blockContent(const CellKey& block, v1::ViewMode mode) const;

  CellKey blockOf(const CellKey& cell) const;

 private:
  struct CellEntry {
    std::shared_ptr<const mapping::MapCell> cell;  // null: empty since `version`
    uint64_t version = 0;
    // By view mode: whether the cell shows anything, and since which version it has not
    // (0: never shown, so no client holds it).
    std::array<bool, 4> shown{};
    std::array<uint64_t, 4> hidden_since{};
  };
  struct BlockEntry {
    uint64_t version = 0;
    std::vector<CellKey> cells;  // every cell ever seen in the block
  };
  struct CacheEntry {
    uint64_t version = 0;
    std::shared_ptr<const EncodedBlock> encoded;
  };
  // One chunk of a block's cells of one kind (see kParts in the .cpp), null when it has none.
  struct PartEntry {
    uint64_t version = 0;
    std::shared_ptr<const v1::GeometryChunk> chunk;
  };
  static constexpr int kPartCount = 5;

  StreamingConfig config_;
  double cell_size_m_;
  std::vector<Label> polygon_labels_;
  mutable std::mutex mutex_;
  uint64_t version_ = 0;
  std::unordered_map<CellKey, CellEntry, CellKeyHash> cells_;
  std::unordered_map<CellKey, BlockEntry, CellKeyHash> blocks_;
  std::array<std::unordered_map<CellKey, CacheEntry, CellKeyHash>, 4> cache_;  // by view mode
  std::array<std::unordered_map<CellKey, PartEntry, CellKeyHash>, kPartCount> parts_;
};

// One client's stream (used from that client's strand only): which blocks it still lacks,
// its byte budget as a token bucket, and the version it is complete at.
class ClientStream {
 public:
  // `have_version` 0 or newer than the streamer's: a full snapshot. `budget_bytes_per_s` 0:
  // unlimited (bounded only by `max_delta_bytes` per message and the caller's send queue).
  ClientStream(BlockSource& source, v1::ViewMode mode, uint64_t budget_bytes_per_s,
               uint64_t have_version, size_t max_delta_bytes, Clock::time_point now);

  // The next delta to send at `now`, if the budget allows one and anything is pending:
  // whole blocks, nearest to `focus_W` (robot, plan waypoints) first. Internal when encoding
  // fails.
  StatusOr<std::optional<v1::MapDelta>> next(Clock::time_point now,
                                             const std::vector<Eigen::Vector3d>& focus_W);
  // Every byte sent to the client counts against its budget (poses, plans, stats too).
  void onSent(size_t bytes, Clock::time_point now);
  // Whether the budget allows another message now (always when unlimited): poses, plans and
  // stats for an overdrawn client wait, the newest of each kind, until it does.
  bool withinBudget(Clock::time_point now);
  // Whether a message other than the map (a pose, stats, another client's plan) may go now:
  // within the budget and, while map blocks are pending, within kExtrasShare of it, so that a
  // low budget is never all spent on poses and plans while the map waits.
  bool extrasWithinBudget(Clock::time_point now);
  // Such a message was sent (besides onSent when it is written).
  void onExtraSent(size_t bytes, Clock::time_point now);
  static constexpr double kExtrasShare = 0.5;
  // The token bucket holds at most this many seconds of the budget: a client may receive
  // budget x T + this burst + one message (a block goes whole) over any T seconds.
  static constexpr double kBurstSeconds = 0.25;

  v1::ViewMode mode() const { return mode_; }

 private:
  void refill(Clock::time_point now);

  BlockSource& source_;
  v1::ViewMode mode_;
  uint64_t budget_bytes_per_s_;
  size_t max_delta_bytes_;
  double tokens_bytes_ = 0;
  double extras_tokens_bytes_ = 0;  // the share of the budget for other messages
  Clock::time_point refilled_;
  uint64_t complete_version_ = 0;  // the client holds this version in full
  uint64_t target_version_ = 0;    // pending brings it to this version
  bool full_snapshot_pending_ = false;
  std::unordered_set<CellKey, CellKeyHash> pending_;
};

}  // namespace flatland::streaming
