#include "mapping/map_journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/log.h"
#include "core/text_file.h"
#include "core/threads.h"
#include "mapping/internal/stored_cell.h"
#include "mapping/map_file.h"

namespace flatland::mapping {
namespace {

namespace fs = std::filesystem;
using internal::appendLittleEndian;
using internal::readLittleEndian;

constexpr char kMagic[8] = {'F', 'L', 'J', 'R', 'N', 'L', '\r', '\n'};
constexpr uint32_t kJournalFormatVersion = 1;
constexpr size_t kHeaderBytes = sizeof kMagic + 4;
constexpr size_t kRecordHeaderBytes = 8;  // length, CRC-32
constexpr const char* kSnapshotName = "map.flmap";
constexpr const char* kJournalName = "journal.fljournal";

std::string header() {
  std::string bytes(kMagic, sizeof kMagic);
  appendLittleEndian<uint32_t>(bytes, kJournalFormatVersion);
  return bytes;
}

std::string framed(const std::string& record) {
  std::string bytes;
  appendLittleEndian<uint32_t>(bytes, static_cast<uint32_t>(record.size()));
  appendLittleEndian<uint32_t>(bytes, internal::crc32(record));
  return bytes + record;
}

void setPosition(v1::JournalRecord& record, const MapJournal::Position& p) {
  record.set_keyframe_id(p.keyframe_id);
  record.set_frame_index(p.frame_index);
  const Eigen::Vector3d& t = p.T_W_C.translation();
  const Eigen::Quaterniond& q = p.T_W_C.rotation();
  for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) record.add_t_w_c(v);
}

StatusOr<MapJournal::Position> positionOf(const v1::JournalRecord& record,
                                          const std::string& path) {
  if (record.t_w_c_size() != 7) return dataLoss(path + ": a record has no keyframe pose");
  const auto& v = record.t_w_c();
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (!(std::abs(q.norm() - 1) < 1e-6)) return dataLoss(path + ": a record's pose is not a pose");
  return MapJournal::Position{record.keyframe_id(), record.frame_index(),
                              Pose(q, Eigen::Vector3d(v[0], v[1], v[2]))};
}

std::string errnoText() { return std::strerror(errno); }

}  // namespace

MapJournal::MapJournal(std::string dir, SnapshotPolicy snapshots, double cell_size_m,
                       metrics::Counter* write_errors)
    : dir_(std::move(dir)),
      snapshots_(snapshots),
      cell_size_m_(cell_size_m),
      write_errors_(write_errors) {}

MapJournal::~MapJournal() {
  writes_.close();  // the writer finishes what is pending
  if (writer_.joinable()) writer_.join();
  if (fd_ >= 0) ::close(fd_);
}

StatusOr<std::unique_ptr<MapJournal>> MapJournal::open(const std::string& dir,
                                                       SnapshotPolicy snapshots, PolygonMap& map,
                                                       metrics::Counter* write_errors) {
  if (snapshots.every_records < 1)
    return invalidArgument("a snapshot every " + std::to_string(snapshots.every_records) +
                           " records: must be at least 1");
  if (snapshots.every_journal_bytes < 1)
    return invalidArgument("a snapshot every " + std::to_string(snapshots.every_journal_bytes) +
                           " journal bytes: must be at least 1");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return unavailable("cannot create the state folder " + dir + ": " + ec.message());
  std::unique_ptr<MapJournal> journal(
      new MapJournal(dir, snapshots, map.config().cell_size_m, write_errors));
  const std::string snapshot_path = (fs::path(dir) / kSnapshotName).string();
  const std::string journal_path = (fs::path(dir) / kJournalName).string();

  // The snapshot, then every complete record after it.
  std::unordered_map<CellKey, MapCell, CellKeyHash> cells;
  uint64_t version = 0, next_polygon_id = 0;
  if (fs::exists(snapshot_path)) {
    ASSIGN_OR_RETURN(PolygonMap snapshot, loadMap(snapshot_path, map.config()));
    cells = snapshot.cells();
    version = snapshot.version();
    next_polygon_id = snapshot.nextPolygonId();
  }
  if (fs::exists(journal_path)) {
    std::ifstream in(journal_path, std::ios::binary);
    std::stringstream buffer;
    buffer << in.rdbuf();
    const std::string bytes = buffer.str();
    if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
      return dataLoss(journal_path + ": not a Flatland map journal (bad magic)");
    if (const uint32_t format = readLittleEndian<uint32_t>(bytes.data() + sizeof kMagic);
        format != kJournalFormatVersion) {
      return invalidArgument(journal_path + ": journal format version " + std::to_string(format) +
                             ", this build reads version " + std::to_string(kJournalFormatVersion));
    }
    size_t at = kHeaderBytes;
    while (bytes.size() - at >= kRecordHeaderBytes) {
      const uint32_t length = readLittleEndian<uint32_t>(bytes.data() + at);
      const uint32_t crc = readLittleEndian<uint32_t>(bytes.data() + at + 4);
      if (bytes.size() - at - kRecordHeaderBytes < length) break;  // torn by a crash
      const std::string_view body(bytes.data() + at + kRecordHeaderBytes, length);
      v1::JournalRecord record;
      if (internal::crc32(body) != crc ||
          !record.ParseFromArray(body.data(), static_cast<int>(body.size())))
        break;  // torn: the crash left part of the last record
      ASSIGN_OR_RETURN(journal->position_, positionOf(record, journal_path));
      // Records the snapshot already holds (a crash between snapshot and new journal) only
      // carry the position.
      if (record.map_version() > version) {
        for (const v1::StoredCell& c : record.cells()) {
          ASSIGN_OR_RETURN(cells[internal::keyOf(c)], internal::decodeCell(c, journal_path));
        }
        for (const v1::StoredCell& c : record.removed()) cells.erase(internal::keyOf(c));
        version = record.map_version();
        next_polygon_id = record.next_polygon_id();
      }
      ++journal->records_restored_;
      at += kRecordHeaderBytes + length;
    }
    journal->torn_bytes_ = static_cast<int64_t>(bytes.size() - at);
    journal->journal_bytes_ = static_cast<int64_t>(at);
    if (journal->torn_bytes_ > 0 && ::truncate(journal_path.c_str(), static_cast<off_t>(at)) != 0)
      return unavailable("cannot cut the torn record off " + journal_path + ": " + errnoText());
    journal->fd_ = ::open(journal_path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (journal->fd_ < 0) return unavailable("cannot open " + journal_path + ": " + errnoText());
  }
  map.restore(std::move(cells), version, next_polygon_id);
  for (const auto& [key, cell] : map.cells())
    journal->cells_.emplace(key, std::make_shared<const MapCell>(cell));
  journal->appended_version_ = map.version();
  journal->persisted_version_ = map.version();
  if (journal->fd_ < 0) {
    RETURN_IF_ERROR(journal->replaceJournal(
        freshJournal(map.version(), map.nextPolygonId(), journal->position_)));
  }
  journal->writer_ = std::thread([raw = journal.get()] { raw->writeLoop(); });
  return journal;
}

void MapJournal::append(uint64_t version, uint64_t next_polygon_id,
                        std::vector<CellSnapshot> changed, const Position& keyframe) {
  if (version <= appended_version_) return;  // e.g. a restored map published again
  appended_version_ = version;
  position_ = keyframe;
  const bool snapshot = ++records_since_snapshot_ >= snapshots_.every_records;
  if (snapshot) {
    records_since_snapshot_ = 0;
    ++snapshots_requested_;
  }
  writes_.pushWait(Write{version, next_polygon_id, std::move(changed), keyframe, snapshot});
}

Status MapJournal::write(const Write& w) {
  for (const auto& [key, cell] : w.changed) {
    if (cell) {
      cells_[key] = cell;
    } else {
      cells_.erase(key);
    }
  }
  const bool by_size = !w.snapshot && journal_bytes_ >= snapshots_.every_journal_bytes;
  if (by_size) snapshots_by_size_.fetch_add(1);
  if (w.snapshot || by_size) {
    v1::MapFile file;
    file.set_cell_size_m(cell_size_m_);
    file.set_map_version(w.version);
    file.set_created_by("flatland");
    file.set_next_polygon_id(w.next_polygon_id);
    for (const auto& [key, cell] : cells_) internal::encodeCell(key, *cell, *file.add_cells());
    RETURN_IF_ERROR(writeFileAtomically((fs::path(dir_) / kSnapshotName).string(),
                                        internal::mapFileBytes(file)));
    return replaceJournal(freshJournal(w.version, w.next_polygon_id, w.position));
  }
  v1::JournalRecord record;
  record.set_map_version(w.version);
  record.set_next_polygon_id(w.next_polygon_id);
  setPosition(record, w.position);
  for (const auto& [key, cell] : w.changed)
    internal::encodeCell(key, cell ? *cell : MapCell{},
                         cell ? *record.add_cells() : *record.add_removed());
  return appendToJournal(framed(record.SerializeAsString()));
}

void MapJournal::writeLoop() {
  nameThisThread("fl-journal");
  while (auto w = writes_.pop()) {
    if (Status status = write(*w); !status.ok()) {
      if (write_errors_) write_errors_->increment();
      log::error("map journal: {}", status.message());
      continue;
    }
    persisted_version_ = w->version;
    log::debug("map version {} persisted (keyframe {}, frame {})", w->version,
               w->position.keyframe_id, w->position.frame_index);
  }
}

Status MapJournal::appendToJournal(const std::string& bytes) {
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      return unavailable("cannot append to the map journal in " + dir_ + ": " + errnoText());
    written += static_cast<size_t>(n);
    journal_bytes_ += n;
  }
  if (::fdatasync(fd_) != 0)
    return unavailable("cannot sync the map journal in " + dir_ + ": " + errnoText());
  return okStatus();
}

std::string MapJournal::freshJournal(uint64_t version, uint64_t next_polygon_id,
                                     const std::optional<Position>& position) {
  // It begins with the snapshot's position, so a restart right after a snapshot still knows
  // where the replay stood.
  std::string bytes = header();
  if (position) {
    v1::JournalRecord record;
    record.set_map_version(version);
    record.set_next_polygon_id(next_polygon_id);
    setPosition(record, *position);
    bytes += framed(record.SerializeAsString());
  }
  return bytes;
}

Status MapJournal::replaceJournal(const std::string& bytes) {
  // One rename (fsynced file and folder) replaces the old journal.
  const std::string path = (fs::path(dir_) / kJournalName).string();
  RETURN_IF_ERROR(writeFileAtomically(path, bytes));
  journal_bytes_ = static_cast<int64_t>(bytes.size());
  if (fd_ >= 0) ::close(fd_);
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) return unavailable("cannot open " + path + ": " + errnoText());
  return okStatus();
}

}  // namespace flatland::mapping
