#include "streaming/map_streamer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace flatland::streaming {
namespace {

// The burst a budgeted client may receive at once, and the size of one budgeted delta.
constexpr double kBurstSeconds = 0.25;

protocol::WirePolygon wirePolygon(const mapping::MapPolygon& polygon) {
  protocol::WirePolygon wire;
  wire.id = static_cast<uint32_t>(polygon.id);
  wire.label = polygon.label;
  for (const Eigen::Vector3d& v : polygon.polygon.vertices3d())
    wire.vertices_W.push_back(v.cast<float>());
  return wire;
}

bool polygonShown(const mapping::MapPolygon& polygon, v1::ViewMode mode,
                  const std::vector<Label>& polygon_labels) {
  if (mode == v1::VIEW_MODE_ACTUAL) return false;
  return mode == v1::VIEW_MODE_SCHEMATIC || std::find(polygon_labels.begin(), polygon_labels.end(),
                                                      polygon.label) != polygon_labels.end();
}

// Whether cellContent() of the cell in `mode` has anything.
bool shows(const mapping::MapCell& cell, v1::ViewMode mode,
           const std::vector<Label>& polygon_labels) {
  for (const mapping::MapPolygon& polygon : cell.polygons)
    if (polygonShown(polygon, mode, polygon_labels)) return true;
  return mode != v1::VIEW_MODE_SCHEMATIC && !cell.surfels.empty();
}

constexpr std::array<v1::ViewMode, 3> kViewModes = {v1::VIEW_MODE_SCHEMATIC, v1::VIEW_MODE_ACTUAL,
                                                    v1::VIEW_MODE_HYBRID};

}  // namespace

protocol::CellContent cellContent(const CellKey& key, const mapping::MapCell& cell,
                                  v1::ViewMode mode, const std::vector<Label>& polygon_labels) {
  protocol::CellContent content;
  content.key = key;
  for (const mapping::MapPolygon& polygon : cell.polygons)
    if (polygonShown(polygon, mode, polygon_labels))
      content.polygons.push_back(wirePolygon(polygon));
  if (mode == v1::VIEW_MODE_SCHEMATIC || !content.polygons.empty()) return content;
  Label label = Label::kUnknown;
  int64_t best_support = -1;
  for (const mapping::MapPolygon& polygon : cell.polygons) {
    if (polygon.support > best_support) {
      best_support = polygon.support;
      label = polygon.label;
    }
  }
  content.points.reserve(cell.surfels.size());
  for (const mapping::Surfel& surfel : cell.surfels) {
    const Eigen::Vector3f rgb = surfel.color.cwiseMax(0.f).cwiseMin(255.f);
    content.points.push_back(
        {surfel.position_W,
         {static_cast<uint8_t>(std::lround(rgb.x())), static_cast<uint8_t>(std::lround(rgb.y())),
          static_cast<uint8_t>(std::lround(rgb.z()))},
         label});
  }
  return content;
}

MapStreamer::MapStreamer(StreamingConfig config, double cell_size_m,
                         std::vector<Label> polygon_labels)
    : config_(std::move(config)),
      cell_size_m_(cell_size_m),
      polygon_labels_(std::move(polygon_labels)) {}

CellKey MapStreamer::blockOf(const CellKey& cell) const {
  return protocol::blockOf(cell, config_.chunk_block_cells);
}

Eigen::Vector3d MapStreamer::blockCenterW(const CellKey& block) const {
  return block.center(cell_size_m_ * config_.chunk_block_cells);
}

void MapStreamer::publish(uint64_t version, std::vector<CellChange> changed) {
  std::lock_guard lock(mutex_);
  version_ = std::max(version_, version);
  for (auto& [key, cell] : changed) {
    CellEntry& entry = cells_[key];
    const bool is_new = entry.version == 0;
    entry.cell = cell && !cell->empty() ? std::move(cell) : nullptr;
    entry.version = version;
    for (const v1::ViewMode mode : kViewModes) {
      const bool shown = entry.cell && shows(*entry.cell, mode, polygon_labels_);
      if (entry.shown[mode] && !shown) entry.hidden_since[mode] = version;
      entry.shown[mode] = shown;
    }
    BlockEntry& block = blocks_[blockOf(key)];
    block.version = version;
    if (is_new) block.cells.push_back(key);
  }
}

uint64_t MapStreamer::version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

std::pair<uint64_t, std::vector<CellChange>> MapStreamer::snapshot() const {
  std::lock_guard lock(mutex_);
  std::vector<CellChange> cells;
  cells.reserve(cells_.size());
  for (const auto& [key, entry] : cells_)
    if (entry.cell) cells.emplace_back(key, entry.cell);
  return {version_, std::move(cells)};
}

MapStreamer::Changes MapStreamer::changedBlocks(uint64_t since) const {
  std::lock_guard lock(mutex_);
  Changes changes;
  changes.version = version_;
  for (const auto& [key, block] : blocks_)
    if (block.version > since) changes.blocks.push_back(key);
  return changes;
}

StatusOr<std::shared_ptr<const MapStreamer::EncodedBlock>> MapStreamer::block(
    const CellKey& block_key, v1::ViewMode mode) {
  std::vector<CellEntry> cells;
  std::vector<CellKey> keys;
  uint64_t block_version = 0;
  const int mode_index = static_cast<int>(mode);
  {
    std::lock_guard lock(mutex_);
    const auto block = blocks_.find(block_key);
    if (block == blocks_.end()) return std::make_shared<const EncodedBlock>();
    block_version = block->second.version;
    const auto cached = cache_[mode_index].find(block_key);
    if (cached != cache_[mode_index].end() && cached->second.version == block_version)
      return cached->second.encoded;
    keys = block->second.cells;
    for (const CellKey& key : keys) cells.push_back(cells_.at(key));
  }
  // Encode outside the lock: the mapper never waits on a client's encoding work.
  auto encoded = std::make_shared<EncodedBlock>();
  std::vector<protocol::CellContent> with_polygons, with_points;
  for (size_t i = 0; i < keys.size(); ++i) {
    protocol::CellContent content;
    if (cells[i].cell) content = cellContent(keys[i], *cells[i].cell, mode, polygon_labels_);
    if (!content.polygons.empty()) {
      with_polygons.push_back(std::move(content));
    } else if (!content.points.empty()) {
      with_points.push_back(std::move(content));
    } else {
      encoded->empty_cells.emplace_back(keys[i], cells[i].hidden_since[mode_index]);
    }
  }
  const protocol::CodecOptions options = config_.codecOptions(cell_size_m_);
  if (!with_polygons.empty()) {
    auto chunk =
        protocol::encodePolygonChunk(block_key, config_.chunk_block_cells, with_polygons, options);
    if (!chunk.ok()) return chunk.status();
    encoded->polygons = chunk->polygon_count();
    encoded->chunks.push_back(std::move(*chunk));
  }
  if (!with_points.empty()) {
    auto chunk =
        protocol::encodePointChunk(block_key, config_.chunk_block_cells, with_points, options);
    if (!chunk.ok()) return chunk.status();
    encoded->points = chunk->point_count();
    encoded->chunks.push_back(std::move(*chunk));
  }
  for (const v1::GeometryChunk& chunk : encoded->chunks) encoded->bytes += chunk.ByteSizeLong();
  std::lock_guard lock(mutex_);
  CacheEntry& entry = cache_[mode_index][block_key];
  if (entry.version <= block_version) entry = {block_version, encoded};
  return std::shared_ptr<const EncodedBlock>(encoded);
}

ClientStream::ClientStream(MapStreamer& streamer, v1::ViewMode mode, uint64_t budget_bytes_per_s,
                           uint64_t have_version, size_t max_delta_bytes, Clock::time_point now)
    : streamer_(streamer),
      mode_(mode),
      budget_bytes_per_s_(budget_bytes_per_s),
      max_delta_bytes_(max_delta_bytes),
      refilled_(now) {
  const uint64_t server_version = streamer.version();
  full_snapshot_pending_ = have_version == 0 || have_version > server_version;
  complete_version_ = full_snapshot_pending_ ? 0 : have_version;
  target_version_ = complete_version_;
}

void ClientStream::refill(Clock::time_point now) {
  if (budget_bytes_per_s_ == 0) return;
  const double elapsed_s = std::chrono::duration<double>(now - refilled_).count();
  refilled_ = now;
  const double capacity = kBurstSeconds * static_cast<double>(budget_bytes_per_s_);
  tokens_bytes_ =
      std::min(capacity, tokens_bytes_ + elapsed_s * static_cast<double>(budget_bytes_per_s_));
}

void ClientStream::onSent(size_t bytes, Clock::time_point now) {
  refill(now);
  if (budget_bytes_per_s_ > 0) tokens_bytes_ -= static_cast<double>(bytes);
}

bool ClientStream::withinBudget(Clock::time_point now) {
  refill(now);
  return budget_bytes_per_s_ == 0 || tokens_bytes_ > 0;
}

StatusOr<std::optional<v1::MapDelta>> ClientStream::next(
    Clock::time_point now, const std::vector<Eigen::Vector3d>& focus_W) {
  if (streamer_.version() > target_version_ || (full_snapshot_pending_ && pending_.empty())) {
    const auto changes = streamer_.changedBlocks(full_snapshot_pending_ ? 0 : target_version_);
    pending_.insert(changes.blocks.begin(), changes.blocks.end());
    target_version_ = changes.version;
  }
  refill(now);
  if (pending_.empty() && !full_snapshot_pending_) return std::optional<v1::MapDelta>();
  if (budget_bytes_per_s_ > 0 && tokens_bytes_ <= 0) return std::optional<v1::MapDelta>();

  std::vector<std::pair<double, CellKey>> order;
  order.reserve(pending_.size());
  for (const CellKey& block : pending_) {
    const Eigen::Vector3d center = streamer_.blockCenterW(block);
    double nearest = focus_W.empty() ? center.norm() : std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& focus : focus_W)
      nearest = std::min(nearest, (center - focus).norm());
    order.emplace_back(nearest, block);
  }

  size_t cap = max_delta_bytes_;
  if (budget_bytes_per_s_ > 0)
    cap = std::min(cap,
                   static_cast<size_t>(kBurstSeconds * static_cast<double>(budget_bytes_per_s_)));
  v1::MapDelta delta;
  delta.set_from_version(complete_version_);
  delta.set_to_version(target_version_);
  delta.set_full_snapshot(full_snapshot_pending_);
  size_t bytes = 0;
  // Only the nearest blocks fit under the cap: they are sorted a few at a time, as needed.
  constexpr size_t kSortedAtOnce = 32;
  for (size_t i = 0, sorted = 0; i < order.size(); ++i) {
    if (i == sorted) {
      sorted = std::min(order.size(), sorted + kSortedAtOnce);
      std::partial_sort(order.begin() + static_cast<std::ptrdiff_t>(i),
                        order.begin() + static_cast<std::ptrdiff_t>(sorted), order.end());
    }
    const CellKey block = order[i].second;
    auto encoded = streamer_.block(block, mode_);
    if (!encoded.ok()) return encoded.status();
    const MapStreamer::EncodedBlock& b = **encoded;
    if (bytes > 0 && bytes + b.bytes > cap) break;
    for (const v1::GeometryChunk& chunk : b.chunks) *delta.add_chunks() = chunk;
    for (const auto& [key, emptied] : b.empty_cells) {
      if (full_snapshot_pending_ || emptied <= complete_version_) continue;
      v1::CellId* id = delta.add_removed_cells();
      id->set_x(key.x);
      id->set_y(key.y);
      id->set_z(key.z);
    }
    bytes += b.bytes;
    pending_.erase(block);
  }
  full_snapshot_pending_ = false;
  delta.set_more_follows(!pending_.empty());
  if (pending_.empty()) complete_version_ = target_version_;
  return std::optional<v1::MapDelta>(std::move(delta));
}

}  // namespace flatland::streaming
