// Crash-safe persistence of the map in a state folder: the snapshot map.flmap plus the
// append-only journal.fljournal, one fsynced record per keyframe holding every cell it changed
// (format in proto/flatland/v1/map_file.proto). Every `SnapshotPolicy::every_records` records,
// or once the journal holds `every_journal_bytes`, the map is written as a new snapshot
// (atomically) and the journal starts afresh, so the folder stays within about a snapshot and
// that many bytes. After a crash, kill -9
// included, open() restores the map as of the last complete record: a record the crash tore
// is cut off, so a version persistedVersion() reported is never lost.
//
// append() takes the changed cells as shared snapshots (the ones the streamer gets) and
// returns; a writer thread encodes, writes and fsyncs the records in order, and builds the
// snapshots from its own copy of the map, so neither encoding nor the disk stalls mapping
// (append() waits only when four writes are pending). The destructor writes what is pending.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "core/bounded_queue.h"
#include "core/metrics.h"
#include "core/pose.h"
#include "core/status.h"
#include "mapping/polygon_map.h"

namespace flatland::mapping {

// When a new snapshot replaces the journal.
struct SnapshotPolicy {
  int every_records = 100;
  int64_t every_journal_bytes = int64_t{64} << 20;
};

class MapJournal {
 public:
  // Where the keyframe of a record stood in the replay, for resuming after a restart.
  struct Position {
    uint64_t keyframe_id = 0;
    int64_t frame_index = 0;
    Pose T_W_C;
  };

  // Opens `dir` (creating it) and restores the map it holds into `map` (which stays empty for
  // a new folder). DataLoss or InvalidArgument name the file when the snapshot or the
  // journal's header cannot be read. Failed writes later are logged and counted in
  // `write_errors` (if given).
  static StatusOr<std::unique_ptr<MapJournal>> open(const std::string& dir,
                                                    SnapshotPolicy snapshots, PolygonMap& map,
                                                    metrics::Counter* write_errors = nullptr);
  ~MapJournal();
  MapJournal(const MapJournal&) = delete;
  MapJournal& operator=(const MapJournal&) = delete;

  // Persists map version `version`: the cells changed since the last call (`changed`,
  // changedCells() of the map), made by the keyframe at `keyframe`, as one record (or, by the
  // snapshot policy, a snapshot). A version not newer than the last is ignored. One thread.
  void append(uint64_t version, uint64_t next_polygon_id, std::vector<CellSnapshot> changed,
              const Position& keyframe);

  // The position of the last record restored or appended; none for a new folder.
  const std::optional<Position>& position() const { return position_; }
  // The newest map version on disk (fsynced); any thread.
  uint64_t persistedVersion() const { return persisted_version_.load(); }
  // Snapshots by the record count (mapper thread) and by the journal's size (any thread).
  int64_t snapshotsRequested() const { return snapshots_requested_; }
  int64_t snapshotsBySize() const { return snapshots_by_size_.load(); }
  int64_t recordsRestored() const { return records_restored_; }
  // Bytes of a torn last record that open() cut off (0 after a clean stop).
  int64_t tornBytes() const { return torn_bytes_; }

 private:
  // One append() for the writer: a record, or a snapshot when `snapshot`.
  struct Write {
    uint64_t version = 0, next_polygon_id = 0;
    std::vector<CellSnapshot> changed;
    Position position;
    bool snapshot = false;
  };
  MapJournal(std::string dir, SnapshotPolicy snapshots, double cell_size_m,
             metrics::Counter* write_errors);
  // The journal that follows a snapshot at `version`: header and the position record.
  static std::string freshJournal(uint64_t version, uint64_t next_polygon_id,
                                  const std::optional<Position>& position);
  Status write(const Write& write);  // writer thread
  Status replaceJournal(const std::string& bytes);
  Status appendToJournal(const std::string& bytes);
  void writeLoop();

  std::string dir_;
  SnapshotPolicy snapshots_;
  double cell_size_m_;
  metrics::Counter* write_errors_;
  int fd_ = -1;                // the journal, opened for appending (writer thread once started)
  int64_t journal_bytes_ = 0;  // its size (writer thread once started)
  // The map as persisted, for the snapshots (writer thread once started).
  std::unordered_map<CellKey, std::shared_ptr<const MapCell>, CellKeyHash> cells_;
  std::optional<Position> position_;
  uint64_t appended_version_ = 0;
  std::atomic<uint64_t> persisted_version_{0};
  int records_since_snapshot_ = 0;
  int64_t snapshots_requested_ = 0, records_restored_ = 0, torn_bytes_ = 0;
  std::atomic<int64_t> snapshots_by_size_{0};
  BoundedQueue<Write> writes_{4};
  std::thread writer_;
};

}  // namespace flatland::mapping
