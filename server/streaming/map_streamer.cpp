#include "streaming/map_streamer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace flatland::streaming {
namespace {

// The burst a budgeted client may receive at once, and the size of one budgeted delta.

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

// A cell's polygons by label: hybrid shows them all (kPolygonCell), none (kPointCell: its
// points instead, as actual does) or some (kMixedCell, only with several polygons a cell).
enum class CellClass { kPolygonCell, kPointCell, kMixedCell };

CellClass classOf(const mapping::MapCell& cell, const std::vector<Label>& polygon_labels) {
  bool some = false, all = true;
  for (const mapping::MapPolygon& polygon : cell.polygons) {
    const bool shown = polygonShown(polygon, v1::VIEW_MODE_HYBRID, polygon_labels);
    some = some || shown;
    all = all && shown;
  }
  return !some ? CellClass::kPointCell : all ? CellClass::kPolygonCell : CellClass::kMixedCell;
}

// The chunks a block is made of: the cells of some classes as one view mode shows them. Every
// view mode shows each cell in one part, and a part two modes show alike is encoded once.
struct Part {
  v1::ViewMode content;         // the mode whose cellContent() the part holds
  std::array<bool, 3> classes;  // by CellClass
};
constexpr std::array<Part, 5> kParts = {{
    {v1::VIEW_MODE_SCHEMATIC, {true, false, false}},  // 0: schematic and hybrid
    {v1::VIEW_MODE_SCHEMATIC, {false, true, true}},   // 1: schematic
    {v1::VIEW_MODE_ACTUAL, {false, true, false}},     // 2: hybrid and actual
    {v1::VIEW_MODE_ACTUAL, {true, false, true}},      // 3: actual
    {v1::VIEW_MODE_HYBRID, {false, false, true}},     // 4: hybrid
}};
std::vector<int> partsOf(v1::ViewMode mode) {
  switch (mode) {
    case v1::VIEW_MODE_SCHEMATIC:
      return {0, 1};
    case v1::VIEW_MODE_HYBRID:
      return {0, 2, 4};
    case v1::VIEW_MODE_ACTUAL:
      return {2, 3};
    default:
      return {};
  }
}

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

BlockChanges MapStreamer::changedBlocks(uint64_t since) const {
  std::lock_guard lock(mutex_);
  BlockChanges changes;
  changes.version = version_;
  for (const auto& [key, block] : blocks_)
    if (block.version > since) changes.blocks.push_back(key);
  return changes;
}

MapStreamer::BlockContent MapStreamer::blockContent(const CellKey& block_key,
                                                    v1::ViewMode mode) const {
  BlockContent content;
  std::vector<std::pair<CellKey, std::shared_ptr<const mapping::MapCell>>> cells;
  {
    std::lock_guard lock(mutex_);
    const auto block = blocks_.find(block_key);
    if (block == blocks_.end()) return content;
    content.version = block->second.version;
    for (const CellKey& key : block->second.cells)
      if (const auto& cell = cells_.at(key).cell) cells.emplace_back(key, cell);
  }
  for (const auto& [key, cell] : cells) {
    protocol::CellContent shown = cellContent(key, *cell, mode, polygon_labels_);
    if (!shown.polygons.empty() || !shown.points.empty()) content.cells.push_back(std::move(shown));
  }
  return content;
}

StatusOr<std::shared_ptr<const EncodedBlock>> MapStreamer::block(const CellKey& block_key,
                                                                 v1::ViewMode mode) {
  static_assert(kParts.size() == kPartCount);
  std::vector<CellEntry> cells;
  std::vector<CellKey> keys;
  uint64_t block_version = 0;
  const int mode_index = static_cast<int>(mode);
  const std::vector<int> parts = partsOf(mode);
  std::vector<std::shared_ptr<const v1::GeometryChunk>> chunks(parts.size());
  std::vector<bool> encoded_now(parts.size(), true);
  {
    std::lock_guard lock(mutex_);
    const auto block = blocks_.find(block_key);
    if (block == blocks_.end()) return std::make_shared<const EncodedBlock>();
    block_version = block->second.version;
    const auto cached = cache_[mode_index].find(block_key);
    if (cached != cache_[mode_index].end() && cached->second.version == block_version)
      return cached->second.encoded;
    for (size_t i = 0; i < parts.size(); ++i) {
      const auto part = parts_[parts[i]].find(block_key);
      if (part == parts_[parts[i]].end() || part->second.version != block_version) continue;
      chunks[i] = part->second.chunk;
      encoded_now[i] = false;
    }
    keys = block->second.cells;
    for (const CellKey& key : keys) cells.push_back(cells_.at(key));
  }
  // Encode outside the lock: the mapper never waits on a client's encoding work.
  const protocol::CodecOptions options = config_.codecOptions(cell_size_m_);
  for (size_t i = 0; i < parts.size(); ++i) {
    if (!encoded_now[i]) continue;
    const Part& part = kParts[parts[i]];
    std::vector<protocol::CellContent> contents;
    for (size_t c = 0; c < keys.size(); ++c) {
      if (!cells[c].cell ||
          !part.classes[static_cast<int>(classOf(*cells[c].cell, polygon_labels_))])
        continue;
      protocol::CellContent content =
          cellContent(keys[c], *cells[c].cell, part.content, polygon_labels_);
      if (!content.polygons.empty() || !content.points.empty())
        contents.push_back(std::move(content));
    }
    if (contents.empty()) continue;
    // Actual shows points; schematic and a mixed cell's hybrid view, polygons.
    auto chunk =
        part.content == v1::VIEW_MODE_ACTUAL
            ? protocol::encodePointChunk(block_key, config_.chunk_block_cells, contents, options)
            : protocol::encodePolygonChunk(block_key, config_.chunk_block_cells, contents, options);
    if (!chunk.ok()) return chunk.status();
    chunks[i] = std::make_shared<const v1::GeometryChunk>(std::move(*chunk));
  }
  auto encoded = std::make_shared<EncodedBlock>();
  for (const auto& chunk : chunks) {
    if (!chunk) continue;
    encoded->chunks.push_back(chunk);
    encoded->bytes += chunk->ByteSizeLong();
    encoded->polygons += chunk->polygon_count();
    encoded->points += chunk->point_count();
  }
  for (size_t c = 0; c < keys.size(); ++c)
    if (!cells[c].shown[mode_index])
      encoded->empty_cells.emplace_back(keys[c], cells[c].hidden_since[mode_index]);
  std::lock_guard lock(mutex_);
  for (size_t i = 0; i < parts.size(); ++i) {
    PartEntry& entry = parts_[parts[i]][block_key];
    if (encoded_now[i] && entry.version <= block_version) entry = {block_version, chunks[i]};
  }
  CacheEntry& entry = cache_[mode_index][block_key];
  if (entry.version <= block_version) entry = {block_version, encoded};
  return std::shared_ptr<const EncodedBlock>(encoded);
}

ClientStream::ClientStream(BlockSource& source, v1::ViewMode mode, uint64_t budget_bytes_per_s,
                           uint64_t have_version, size_t max_delta_bytes, Clock::time_point now)
    : source_(source),
      mode_(mode),
      budget_bytes_per_s_(budget_bytes_per_s),
      max_delta_bytes_(max_delta_bytes),
      refilled_(now) {
  const uint64_t server_version = source.version();
  full_snapshot_pending_ = have_version == 0 || have_version > server_version;
  complete_version_ = full_snapshot_pending_ ? 0 : have_version;
  target_version_ = complete_version_;
}

void ClientStream::refill(Clock::time_point now) {
  if (budget_bytes_per_s_ == 0) return;
  const double elapsed_s = std::chrono::duration<double>(now - refilled_).count();
  refilled_ = now;
  const double capacity = ClientStream::kBurstSeconds * static_cast<double>(budget_bytes_per_s_);
  tokens_bytes_ =
      std::min(capacity, tokens_bytes_ + elapsed_s * static_cast<double>(budget_bytes_per_s_));
  extras_tokens_bytes_ = std::min(
      kExtrasShare * capacity,
      extras_tokens_bytes_ + kExtrasShare * elapsed_s * static_cast<double>(budget_bytes_per_s_));
}

bool ClientStream::extrasWithinBudget(Clock::time_point now) {
  if (!withinBudget(now)) return false;
  const bool map_pending =
      !pending_.empty() || full_snapshot_pending_ || source_.version() > target_version_;
  return budget_bytes_per_s_ == 0 || !map_pending || extras_tokens_bytes_ > 0;
}

void ClientStream::onExtraSent(size_t bytes, Clock::time_point now) {
  refill(now);
  if (budget_bytes_per_s_ > 0) extras_tokens_bytes_ -= static_cast<double>(bytes);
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
  if (source_.version() > target_version_ || (full_snapshot_pending_ && pending_.empty())) {
    const auto changes = source_.changedBlocks(full_snapshot_pending_ ? 0 : target_version_);
    pending_.insert(changes.blocks.begin(), changes.blocks.end());
    target_version_ = changes.version;
  }
  refill(now);
  if (pending_.empty() && !full_snapshot_pending_) return std::optional<v1::MapDelta>();
  if (budget_bytes_per_s_ > 0 && tokens_bytes_ <= 0) return std::optional<v1::MapDelta>();

  std::vector<std::pair<double, CellKey>> order;
  order.reserve(pending_.size());
  for (const CellKey& block : pending_) {
    const Eigen::Vector3d center = source_.blockCenterW(block);
    double nearest = focus_W.empty() ? center.norm() : std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& focus : focus_W)
      nearest = std::min(nearest, (center - focus).norm());
    order.emplace_back(nearest, block);
  }

  size_t cap = max_delta_bytes_;
  if (budget_bytes_per_s_ > 0)
    cap = std::min(cap, static_cast<size_t>(ClientStream::kBurstSeconds *
                                            static_cast<double>(budget_bytes_per_s_)));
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
    auto encoded = source_.block(block, mode_);
    if (!encoded.ok()) return encoded.status();
    const EncodedBlock& b = **encoded;
    if (bytes > 0 && bytes + b.bytes > cap) break;
    for (const auto& chunk : b.chunks) *delta.add_chunks() = *chunk;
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
