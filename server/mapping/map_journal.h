// Crash-safe persistence of the map in a state folder: the snapshot map.flmap plus the
// append-only journal.fljournal, one fsynced record per keyframe holding every cell it changed
// (format in proto/flatland/v1/map_file.proto). Every `snapshot_every` records the map is
// written as a new snapshot (atomically) and the journal starts afresh. After a crash, kill -9
// included, open() restores the map as of the last complete record: a record the crash tore
// is cut off, so what append() acknowledged is never lost.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/pose.h"
#include "core/status.h"
#include "mapping/polygon_map.h"

namespace flatland::mapping {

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
  // journal's header cannot be read.
  static StatusOr<std::unique_ptr<MapJournal>> open(const std::string& dir, int snapshot_every,
                                                    PolygonMap& map);
  ~MapJournal();
  MapJournal(const MapJournal&) = delete;
  MapJournal& operator=(const MapJournal&) = delete;

  // Persists the changes `map` has made since the last call, made by the keyframe at
  // `keyframe`: appends one record and fsyncs it (or writes a snapshot, every snapshot_every).
  Status append(const PolygonMap& map, const Position& keyframe);

  // The position of the last record restored or appended; none for a new folder.
  const std::optional<Position>& position() const { return position_; }
  uint64_t persistedVersion() const { return persisted_version_; }
  int64_t recordsAppended() const { return records_appended_; }
  int64_t snapshotsWritten() const { return snapshots_written_; }
  int64_t recordsRestored() const { return records_restored_; }
  // Bytes of a torn last record that open() cut off (0 after a clean stop).
  int64_t tornBytes() const { return torn_bytes_; }

 private:
  MapJournal(std::string dir, int snapshot_every);
  Status startJournal(const PolygonMap& map);  // a fresh journal after a snapshot
  Status writeRecord(const std::string& record);

  std::string dir_;
  int snapshot_every_;
  int fd_ = -1;
  std::optional<Position> position_;
  uint64_t persisted_version_ = 0;
  int records_since_snapshot_ = 0;
  int64_t records_appended_ = 0, snapshots_written_ = 0, records_restored_ = 0, torn_bytes_ = 0;
};

}  // namespace flatland::mapping
