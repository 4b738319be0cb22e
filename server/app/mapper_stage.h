// The mapper thread: integrates keyframes into the polygon map in the corrected world, re-poses
// the cells anchored to keyframes a loop closure moved, and publishes what changed to the
// planner's terrain, the viewers' stream and the state folder's journal.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <unordered_map>
#include <vector>

#include "app/app_config.h"
#include "app/frame_trace.h"
#include "app/persistence_stage.h"
#include "app/pipeline_items.h"
#include "app/world_correction.h"
#include "core/bounded_queue.h"
#include "core/metrics.h"
#include "mapping/polygon_map.h"
#include "planning/terrain.h"
#include "streaming/map_streamer.h"

namespace flatland::app {

class MapperStage {
 public:
  MapperStage(const AppConfig& config, WorldCorrection& correction, metrics::Registry& registry);

  // The map, to load or restore before run() and to save after it.
  mapping::PolygonMap& map() { return map_; }
  const mapping::PolygonMap& map() const { return map_; }
  // Before run(): the map's changes are journalled there.
  void setPersistence(PersistenceStage* persistence) { persistence_ = persistence; }
  // Before run(): the warning about an empty map then suggests the street profile.
  void setStereoSource(bool stereo) { stereo_source_ = stereo; }
  // The figures statusJson() reports, after the map was loaded or restored.
  void recordMapStatus();

  // The frontend's keyframes; a null item only wakes the mapper for a pending correction.
  BoundedQueue<std::shared_ptr<KeyframeItem>>& keyframes() { return keyframes_; }

  struct Listeners {
    std::function<void(std::shared_ptr<const std::vector<planning::TerrainPolygon>>,
                       uint64_t version)>
        terrain;
    std::function<void(uint64_t version, std::vector<streaming::CellChange> changed)> map;
  };
  // The thread's body, until keyframes() is closed and empty. `loop_closure`: keyframes are
  // re-posed by corrections (their integration poses are kept for that).
  void run(const Listeners& listeners, bool loop_closure, FrameTrace* trace);

  // {version, cells, polygons, stairs_flights, memory_bytes, surface_m2, points, keyframes}.
  nlohmann::json statusJson() const;

 private:
  // The cells changed since the last publication go to the listeners and the journal (a
  // loaded or restored map before any keyframe to the listeners only). `frame`: the
  // keyframe's frame index, for the trace (-1: not a keyframe's publication).
  void publish(const Listeners& listeners, FrameTrace* trace, int64_t frame);
  // Applies a pending correction to the map; true when the map changed.
  bool applyPoseCorrection();
  // After a few keyframes that left the map empty, says which setting dropped their points.
  void warnIfNothingMapped(const std::vector<Eigen::Vector3f>& points_C);

  static constexpr int kKeyframesBeforeEmptyMapWarning = 5;
  double max_range_m_;
  double cell_size_m_;
  bool stereo_source_ = false;
  mapping::PolygonMap map_;
  BoundedQueue<std::shared_ptr<KeyframeItem>> keyframes_{8};
  WorldCorrection& correction_;
  PersistenceStage* persistence_ = nullptr;
  // The mapper thread's own:
  uint64_t published_version_ = 0;
  std::optional<mapping::MapJournal::Position> last_keyframe_;  // of this session
  std::unordered_map<uint64_t, Pose> integrated_T_W_C_;  // keyframe id -> pose it was mapped at
  int keyframes_without_cells_ = 0;

  mutable std::mutex mutex_;  // the figures statusJson() reports
  uint64_t map_version_ = 0;
  size_t map_cells_ = 0, map_polygons_ = 0, map_stairs_ = 0, map_bytes_ = 0, map_points_ = 0;
  int64_t keyframes_mapped_ = 0;

  metrics::Histogram& timer_;
  metrics::Histogram& publish_timer_;
  metrics::Counter& keyframes_counter_;
  metrics::Gauge& map_polygons_gauge_;
  metrics::Counter& map_reposes_counter_;
};

}  // namespace flatland::app
