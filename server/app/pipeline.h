// The onboard pipeline of flatland-server (docs/design.md, "Data flow and threads"): it wires
// the stages, each on its own thread, through bounded queues that drop their oldest item and
// count it when paced live: the source (source_stage.h) reads frames, the frontend
// (frontend_stage.h) gives them depth and a pose and gates keyframes, the mapper
// (mapper_stage.h) integrates keyframes into the polygon map and publishes its changes, loop
// closure (loop_closure_stage.h, with visual odometry and loop_closure.enabled) corrects the
// keyframe poses beside it, and the state folder (persistence_stage.h) journals the map.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/app_config.h"
#include "app/frame_trace.h"
#include "app/frontend_stage.h"
#include "app/loop_closure_stage.h"
#include "app/mapper_stage.h"
#include "app/persistence_stage.h"
#include "app/robot_frame_source.h"
#include "app/source_stage.h"
#include "app/trajectory_log.h"
#include "app/world_correction.h"
#include "core/metrics.h"

namespace flatland::app {

class Pipeline {
 public:
  Pipeline(const AppConfig& config, metrics::Registry& registry);
  ~Pipeline();

  // Opens the source and, with persistence.state_dir, restores the map stored there (a
  // replay then resumes after its last persisted keyframe); errors name what is wrong.
  Status open();
  // Starts the threads. `realtime`: pace frames at the source's timestamps, and let full
  // queues drop their oldest item; otherwise replay as fast as possible and lose nothing.
  void start(bool realtime);
  // Blocks until the source is exhausted and every frame is processed.
  void waitUntilDone();
  // Stops early (idempotent).
  void stop();

  // Ground truth T_W_C of every processed frame, for --ground-truth.
  std::vector<StampedPose> groundTruth() const { return trajectory_.groundTruth(); }
  // The estimated T_W_C of every processed frame, for --trajectory.
  std::vector<StampedPose> trajectory() const { return trajectory_.trajectory(); }
  // Where the first error occurred, if any (a corrupt frame ends the source).
  Status sourceStatus() const { return source_->status(); }
  nlohmann::json statusJson() const;
  const sensors::SourceInfo& sourceInfo() const { return source_->info(); }
  // Before start(): `terrain` gets the map's polygons after every keyframe and `map` the cells
  // it changed (mapper thread); `robot` gets the robot base's pose T_W_B after every frame
  // when the source knows the camera mount, `frame` every frame as it arrives and `sensors`
  // the source's sensors once, before the first frame (frontend thread); `loop_closure` gets the
  // loops a keyframe closed before the mapper gets the correction (loop-closure thread, so a slow
  // listener delays only loop closure). Any may be empty.
  struct Listeners {
    MapperStage::Listeners mapper;
    std::function<void(const Pose& T_W_B, double stamp_s)> robot;
    std::function<void(const sensors::Frame& frame)> frame;
    std::function<void(const sensors::SourceInfo& info)> sensors;
    std::function<void(const std::vector<odometry::LoopClosure>& closures)> loop_closure;
  };
  void setListeners(Listeners listeners) { listeners_ = std::move(listeners); }
  // Before start(): records every frame's stage times, latency and memory into `trace`
  // (which must outlive the pipeline's threads).
  void setTrace(FrameTrace* trace) { trace_ = trace; }
  // Starts from a stored map instead of an empty one (after open(), before start(); not
  // with a state folder, which holds the map).
  Status loadMap(const std::string& path);
  // Writes the current map (after waitUntilDone() or stop()).
  Status saveMap(const std::string& path) const;
  // With --source robot (after open()): what /robot feeds; else null.
  service::RobotLink* robotLink() const { return robot_; }

 private:
  // Restores the state folder's map; resumes a recorded source after its last keyframe.
  Status openState();
  void logOpened(const sensors::SourceInfo& info);
  // Keyframe ids of this session start past every anchor of the map (loaded or restored).
  void startKeyframeIdsAfterMap();

  AppConfig config_;
  metrics::Registry& registry_;
  TrajectoryLog trajectory_;
  WorldCorrection correction_;
  MapperStage mapper_;
  std::unique_ptr<SourceStage> source_;
  RobotFrameSource* robot_ = nullptr;                        // the source, with --source robot
  std::unique_ptr<FrontendStage> frontend_;                  // none for source none
  std::unique_ptr<LoopClosureStage> loop_closure_;           // with loop closure only
  std::unique_ptr<PersistenceStage> persistence_;            // with a state folder only
  BoundedQueue<std::shared_ptr<sensors::Frame>> frames_{4};  // source -> frontend
  std::string loaded_map_source_;  // the source recorded in a --load-map file
  Listeners listeners_;
  FrameTrace* trace_ = nullptr;
  std::thread source_thread_, frontend_thread_, mapper_thread_, loop_thread_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> realtime_{true};  // live pacing: full queues drop; replays wait instead
};

// Writes poses as TUM lines "timestamp tx ty tz qx qy qz qw" (atomic: temp file + rename).
Status writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses);

}  // namespace flatland::app
