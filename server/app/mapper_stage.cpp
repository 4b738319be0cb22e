#include "app/mapper_stage.h"

#include "app/pipeline_metrics.h"
#include "app/terrain_snapshot.h"
#include "core/log.h"
#include "core/threads.h"

namespace flatland::app {
namespace {
// Keyframes that moved less than this since the map integrated them are not re-posed (under
// half the 1 cm wire step and its angle at 3 m); their moves add up until they count.
constexpr double kMinReposeM = 0.005;
constexpr double kMinReposeRad = 0.005 / 3.0;
}  // namespace

MapperStage::MapperStage(const AppConfig& config, WorldCorrection& correction,
                         metrics::Registry& registry)
    : max_range_m_(config.mapping.max_range_m),
      cell_size_m_(config.mapping.cell_size_m),
      map_(config.mapping),
      correction_(correction),
      timer_(stageHistogram(registry, "mapper")),
      publish_timer_(stageHistogram(registry, "publish")),
      keyframes_counter_(registry.counter("keyframes_mapped", "Keyframes integrated into the map")),
      map_polygons_gauge_(registry.gauge("map_polygons", "Polygons in the map")),
      map_reposes_counter_(registry.counter(
          "map_reposes", "Map updates that re-posed cells after a loop closure")) {}

void MapperStage::run(const Listeners& listeners, bool loop_closure, FrameTrace* trace) {
  nameThisThread("fl-mapper");
  if (map_.version() > 0) publish(listeners, trace, -1);  // a loaded or restored map
  while (auto item = keyframes_.pop()) {
    if (applyPoseCorrection()) publish(listeners, trace, -1);
    if (!*item) continue;  // only a wake-up for the correction
    const KeyframeItem& kf = **item;
    Pose T_W_C;
    {
      StageTimer t(timer_, trace, kf.frame_index, &FrameRecord::mapper_ms);
      T_W_C = correction_.odometryToWorld() * kf.T_W_C;
      map_.integrate(mapping::Keyframe{kf.id, T_W_C, kf.cloud.points_C, kf.cloud.colors,
                                       kf.cloud.organized() ? kf.cloud.width : 0});
      if (loop_closure) integrated_T_W_C_[kf.id] = T_W_C;
    }
    keyframes_counter_.increment();
    if (map_.cells().empty()) warnIfNothingMapped(kf.cloud.points_C);
    last_keyframe_ = {kf.id, kf.frame_index, T_W_C};
    publish(listeners, trace, kf.frame_index);
    recordMapStatus();
    if (trace) {
      std::lock_guard lock(mutex_);
      trace->mapped(kf.frame_index, static_cast<int64_t>(map_bytes_),
                    static_cast<int64_t>(map_polygons_), static_cast<int64_t>(map_cells_));
    }
    std::lock_guard lock(mutex_);
    ++keyframes_mapped_;
  }
  if (applyPoseCorrection()) publish(listeners, trace, -1);  // the last loop closure
}

void MapperStage::publish(const Listeners& listeners, FrameTrace* trace, int64_t frame) {
  const bool journal = persistence_ && last_keyframe_;
  std::vector<mapping::CellSnapshot> changed;
  {
    StageTimer t(publish_timer_, trace, frame, &FrameRecord::publish_ms);
    if (listeners.terrain) {
      listeners.terrain(
          std::make_shared<const std::vector<planning::TerrainPolygon>>(terrainOf(map_)),
          map_.version());
    }
    if (listeners.map || journal) changed = mapping::changedCells(map_, published_version_);
    if (listeners.map) listeners.map(map_.version(), changed);
  }
  if (journal) persistence_->record(map_, std::move(changed), *last_keyframe_, trace, frame);
  published_version_ = map_.version();
}

bool MapperStage::applyPoseCorrection() {
  const std::shared_ptr<const PoseCorrection> correction = correction_.take();
  if (!correction) return false;
  std::unordered_map<uint64_t, Pose> moves;  // T_W'_W per keyframe
  for (const auto& [id, T_W_C] : correction->T_W_C_by_keyframe) {
    const auto it = integrated_T_W_C_.find(id);
    if (it == integrated_T_W_C_.end()) continue;
    const Pose move = T_W_C * it->second.inverse();
    if (move.translation().norm() < kMinReposeM && move.angle() < kMinReposeRad) continue;
    moves.emplace(id, move);
    it->second = T_W_C;
  }
  if (moves.empty()) return false;
  const mapping::UpdateStats stats = map_.repose(moves);
  map_reposes_counter_.increment();
  log::info("map re-posed after loop closure: {} keyframes moved, {} cells changed", moves.size(),
            stats.cells_changed);
  return true;
}

void MapperStage::warnIfNothingMapped(const std::vector<Eigen::Vector3f>& points_C) {
  ++keyframes_without_cells_;
  if (keyframes_without_cells_ != kKeyframesBeforeEmptyMapWarning) return;
  size_t finite = 0, beyond = 0;
  for (const Eigen::Vector3f& p : points_C) {
    if (!p.allFinite()) continue;
    ++finite;
    beyond += p.squaredNorm() > max_range_m_ * max_range_m_;
  }
  if (finite == 0) {
    log::warn("{} keyframes mapped into no cells: their clouds hold no valid depth",
              keyframes_without_cells_);
  } else {
    log::warn(
        "{} keyframes mapped into no cells: {:.0f} % of the last one's points lie beyond "
        "mapping.max_range_m ({} m){}",
        keyframes_without_cells_, 100.0 * beyond / finite, max_range_m_,
        stereo_source_ ? " (a street seen in stereo: --config config/street.yaml)" : "");
  }
}

void MapperStage::recordMapStatus() {
  const size_t map_bytes = map_.memoryBytes();
  map_polygons_gauge_.set(static_cast<double>(map_.polygonCount()));
  std::lock_guard lock(mutex_);
  map_version_ = map_.version();
  map_cells_ = map_.cells().size();
  map_polygons_ = map_.polygonCount();
  map_stairs_ = map_.stairs().size();
  map_bytes_ = map_bytes;
  map_points_ = map_.surfelCount();
}

nlohmann::json MapperStage::statusJson() const {
  std::lock_guard lock(mutex_);
  return {{"version", map_version_},
          {"cells", map_cells_},
          {"polygons", map_polygons_},
          {"stairs_flights", map_stairs_},
          {"memory_bytes", map_bytes_},
          // The mapped surface, as the occupied cells' cross-section.
          {"surface_m2", static_cast<double>(map_cells_) * cell_size_m_ * cell_size_m_},
          {"points", map_points_},
          {"keyframes", keyframes_mapped_}};
}

}  // namespace flatland::app
