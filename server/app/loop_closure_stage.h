// The loop-closure thread, beside the mapper: receives every keyframe with an image, closes
// loops, optimises the pose graph, and posts the corrected keyframe poses for the mapper
// (which re-poses the map) and the trajectory. It runs at a lower priority, never in the
// mapper's way.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

#include "app/app_config.h"
#include "app/pipeline_items.h"
#include "app/trajectory_log.h"
#include "app/world_correction.h"
#include "core/bounded_queue.h"
#include "core/metrics.h"
#include "odometry/loop_closure.h"

namespace flatland::app {

class LoopClosureStage {
 public:
  // `info` must outlive the stage (a live source completes it before its first frame).
  LoopClosureStage(const AppConfig& config, const sensors::SourceInfo& info,
                   TrajectoryLog& trajectory, WorldCorrection& correction,
                   metrics::Registry& registry);

  // The frontend's keyframes for loop closure.
  BoundedQueue<std::shared_ptr<LoopItem>>& keyframes() { return keyframes_; }
  // The thread's body, until keyframes() is closed and empty. `closed` gets the loops a
  // keyframe closed (may be empty); `wake_mapper` is called after each correction is posted.
  void run(const std::function<void(const std::vector<odometry::LoopClosure>&)>& closed,
           const std::function<void()>& wake_mapper);
  nlohmann::json statusJson() const;
  // The same figures, all zero, when loop closure is off.
  static nlohmann::json disabledStatusJson();

 private:
  static nlohmann::json toJson(bool enabled, const odometry::LoopClosureStats& stats,
                               uint64_t keyframes_dropped);
  // The optimised poses of every keyframe after a closure.
  std::shared_ptr<PoseCorrection> correction() const;

  int thread_nice_;
  odometry::LoopClosureConfig loop_config_;
  odometry::OdometryConfig odometry_config_;
  const sensors::SourceInfo& info_;
  std::unique_ptr<odometry::LoopCloser> loop_closer_;  // the thread's own, from its first keyframe
  BoundedQueue<std::shared_ptr<LoopItem>> keyframes_{8};
  TrajectoryLog& trajectory_;
  WorldCorrection& correction_;
  mutable std::mutex mutex_;
  odometry::LoopClosureStats stats_;  // a copy of the loop closer's, for statusJson()
  metrics::Histogram& timer_;
  metrics::Counter& closures_counter_;
  metrics::Counter& rejections_counter_;
};

}  // namespace flatland::app
