// The state folder (persistence.state_dir): restores the map it holds, then journals every
// keyframe's changed cells (the map journal's own writer thread does the disk work).
#pragma once

#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "app/app_config.h"
#include "app/frame_trace.h"
#include "core/metrics.h"
#include "mapping/map_journal.h"
#include "mapping/polygon_map.h"

namespace flatland::app {

class PersistenceStage {
 public:
  // Checks the folder was made from this source and mapping configuration, and restores its
  // map into `map`.
  static StatusOr<std::unique_ptr<PersistenceStage>> open(const AppConfig& config,
                                                          mapping::PolygonMap& map,
                                                          metrics::Registry& registry);

  // The last keyframe the folder holds: where a replay resumes (none for a new folder).
  const std::optional<mapping::MapJournal::Position>& lastKeyframe() const {
    return journal_->position();
  }
  // A replay resumes at this frame (statusJson reports it).
  void resumedAt(int64_t frame_index) { resumed_at_frame_ = frame_index; }
  // Mapper thread: journals the cells `changed` up to `map`'s version; `keyframe` is the last
  // one mapped. `frame`: the frame index the trace books the time to (-1: none).
  void record(const mapping::PolygonMap& map, std::vector<mapping::CellSnapshot> changed,
              const mapping::MapJournal::Position& keyframe, FrameTrace* trace, int64_t frame);
  nlohmann::json statusJson() const;

 private:
  PersistenceStage(std::string state_dir, std::unique_ptr<mapping::MapJournal> journal,
                   metrics::Registry& registry);

  std::string state_dir_;
  std::unique_ptr<mapping::MapJournal> journal_;
  std::atomic<int64_t> resumed_at_frame_{-1};
  metrics::Histogram& timer_;
};

}  // namespace flatland::app
