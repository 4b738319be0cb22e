// The onboard pipeline of flatland-server (docs/design.md, "Data flow and threads"): a source
// thread reads frames (at the recorded rate unless headless), a frontend thread turns them into
// depth and organized clouds, tracks the camera (visual odometry, or the source's ground truth
// with odometry.pose_source) and gates keyframes, a mapper thread integrates keyframes into
// the polygon map. Every queue is bounded, drops its oldest item and counts it. The world
// frame starts at the first ground-truth pose when the source has one, else at the floor
// found in the first frame. With visual odometry and loop_closure.enabled, a loop-closure thread
// beside the mapper receives every keyframe, closes loops and optimises the pose graph; the
// mapper then re-poses the cells anchored to the keyframes that moved (ordinary changed cells
// for viewers and the planner) and poses later keyframes in the corrected world, as do the
// robot pose and --trajectory. Stage timings and counters go to the metrics registry.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>
#include <unordered_map>

#include "app/app_config.h"
#include "app/frame_trace.h"
#include "core/bounded_queue.h"
#include "core/metrics.h"
#include "mapping/map_journal.h"
#include "mapping/polygon_map.h"
#include "odometry/keyframe_gate.h"
#include "odometry/loop_closure.h"
#include "odometry/visual_odometry.h"
#include "planning/terrain.h"
#include "sensors/frame_source.h"
#include "stereo/stereo_matcher.h"
#include "streaming/map_streamer.h"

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
  struct StampedPose {
    double timestamp_s;
    Pose T_W_C;
  };
  std::vector<StampedPose> groundTruth() const;
  // The estimated T_W_C of every processed frame, for --trajectory.
  std::vector<StampedPose> trajectory() const;
  // Where the first error occurred, if any (a corrupt frame ends the source).
  Status sourceStatus() const;
  nlohmann::json statusJson() const;
  const sensors::SourceInfo& sourceInfo() const { return source_->info(); }
  // Before start(): `terrain` gets the map's polygons after every keyframe and `map` the cells
  // it changed (mapper thread); `robot` gets the robot base's pose T_W_B after every frame
  // when the source knows the camera mount (frontend thread); `loop_closure` gets the loops a
  // keyframe closed before the mapper gets the correction (loop-closure thread, so a slow
  // listener delays only loop closure). Any may be empty.
  struct Listeners {
    std::function<void(std::shared_ptr<const std::vector<planning::TerrainPolygon>>,
                       uint64_t version)>
        terrain;
    std::function<void(uint64_t version, std::vector<streaming::CellChange> changed)> map;
    std::function<void(const Pose& T_W_B)> robot;
    std::function<void(const std::vector<odometry::LoopClosure>& closures)> loop_closure;
  };
  void setListeners(Listeners listeners);
  // Before start(): records every frame's stage times, latency and memory into `trace`
  // (which must outlive the pipeline's threads).
  void setTrace(FrameTrace* trace) { trace_ = trace; }
  // Starts from a stored map instead of an empty one (after open(), before start(); not
  // with a state folder, which holds the map).
  Status loadMap(const std::string& path);
  // Writes the current map (after waitUntilDone() or stop()).
  Status saveMap(const std::string& path) const;

 private:
  void sourceLoop(bool realtime);
  void frontendLoop();
  void mapperLoop();
  void loopClosureLoop();
  // The pose of frame `f` from the configured pose source, or nullopt when it has none.
  std::optional<Pose> estimatePose(const sensors::Frame& f, const sensors::PointCloud& cloud);
  // Moves the frame's ground truth into the level world when the source's ground-truth frame
  // is not level (its gravity is not -z, as in 7-Scenes): the world is that frame turned to
  // put gravity along -z and shifted to put the floor under the first camera at z = 0.
  void levelGroundTruth(sensors::Frame& f, const sensors::PointCloud& cloud);

  struct KeyframeItem {
    uint64_t id;
    Pose T_W_C;
    sensors::PointCloud cloud;
  };
  // The loop closer's optimised keyframe poses, for the mapper (latest wins).
  struct PoseCorrection {
    std::vector<std::pair<uint64_t, Pose>> T_W_C_by_keyframe;
    Pose odometry_to_world;  // T_W_C = odometry_to_world * T_W_C (odometry), newest keyframe
  };
  // Applies a pending correction to the map (mapper thread); true when the map changed.
  bool applyPoseCorrection(std::unordered_map<uint64_t, Pose>& integrated_T_W_C);
  // Mapper thread: after a few keyframes that left the map empty, says which setting dropped
  // their points.
  void warnIfNothingMapped(const std::vector<Eigen::Vector3f>& points_C);
  // The map's figures as /api/v1/status reports them (the mapper thread, or before start()).
  void recordMapStatus(size_t map_bytes);
  static constexpr int kKeyframesBeforeEmptyMapWarning = 5;
  int keyframes_without_cells_ = 0;  // mapper thread
  std::string loaded_map_source_;    // the source recorded in a --load-map file
  // Restores the state folder's map; resumes a recorded source after its last keyframe.
  Status openState();
  // Keyframe ids of this session start past every anchor of the map (loaded or restored).
  void startKeyframeIdsAfterMap();
  // A keyframe for loop closure: its odometry pose and images.
  struct LoopItem {
    uint64_t id;
    Pose T_W_C_odometry;
    GrayImage gray;
    DepthImage depth;
  };

  AppConfig config_;
  metrics::Registry& registry_;
  std::unique_ptr<sensors::FrameSource> source_;
  std::unique_ptr<stereo::StereoMatcher> matcher_;
  BoundedQueue<std::shared_ptr<sensors::Frame>> frames_{4};
  // Keyframes for the mapper in the odometry's frame; a null item only wakes the mapper for a
  // pending pose correction.
  BoundedQueue<std::shared_ptr<KeyframeItem>> keyframes_{8};
  std::unique_ptr<mapping::PolygonMap> map_;
  std::unique_ptr<mapping::MapJournal> journal_;  // appended to by the mapper thread
  std::optional<Pose> resume_T_W_C_;              // a resumed replay's last persisted keyframe pose
  std::optional<int64_t> resume_reference_frame_;  // ... and its frame, read again first
  odometry::KeyframeGate gate_;
  std::unique_ptr<odometry::VisualOdometry> odometry_;
  std::unique_ptr<odometry::LoopCloser> loop_closer_;  // owned by the loop-closure thread
  BoundedQueue<std::shared_ptr<LoopItem>> loop_keyframes_{8};
  std::optional<Pose> T_W_C_;           // the frontend's latest pose
  bool warned_unposed_clouds_ = false;  // point clouds after the first: said once
  bool ground_truth_levelled_ = false;  // T_W_G_ is decided (at the first posed cloud)
  std::optional<Pose> T_W_G_;           // the level world from a tilted ground-truth frame G
  Listeners listeners_;
  FrameTrace* trace_ = nullptr;
  std::vector<StampedPose> trajectory_;
  // For re-posing the trajectory after loop closure: per frame, the keyframes gated before it
  // (so the newest is the one it follows); per keyframe, its odometry and optimised pose.
  std::vector<size_t> trajectory_keyframes_;
  std::vector<uint64_t> keyframe_ids_;  // increasing
  std::vector<Pose> keyframe_odometry_, keyframe_optimised_;
  odometry::LoopClosureStats loop_stats_;
  std::shared_ptr<const PoseCorrection> pending_correction_;
  Pose odometry_to_world_;         // the correction the map follows (robot pose, new keyframes)
  uint64_t keyframe_id_base_ = 0;  // keyframe id = base + frame index (base: after a loaded map)
  std::thread source_thread_, frontend_thread_, mapper_thread_, loop_thread_;
  std::atomic<bool> stopping_{false};
  bool realtime_ = true;  // live pacing: full queues drop; replays wait instead
  mutable std::mutex mutex_;
  std::vector<StampedPose> ground_truth_;
  Status source_status_;
  int64_t frames_read_ = 0, frames_processed_ = 0, keyframes_gated_ = 0, keyframes_mapped_ = 0;
  uint64_t map_version_ = 0;
  size_t map_cells_ = 0, map_polygons_ = 0, map_stairs_ = 0, map_bytes_ = 0, map_points_ = 0;
  int64_t resumed_at_frame_ = -1;
  metrics::Counter& frames_read_counter_;
  metrics::Counter& frames_processed_counter_;
  metrics::Counter& frames_dropped_counter_;
  metrics::Gauge& valid_depth_gauge_;
  metrics::Counter& keyframes_counter_;
  metrics::Counter& keyframes_dropped_counter_;
  metrics::Counter& unposed_frames_counter_;
  metrics::Gauge& map_polygons_gauge_;
  metrics::Counter& vo_failures_counter_;
  metrics::Counter& imu_fill_in_counter_;
  metrics::Counter& loop_closures_counter_;
  metrics::Counter& loop_rejections_counter_;
  metrics::Counter& map_reposes_counter_;
  metrics::Counter& journal_errors_counter_;
};

// Writes poses as TUM lines "timestamp tx ty tz qx qy qz qw" (atomic: temp file + rename).
Status writeTumTrajectory(const std::string& path, const std::vector<Pipeline::StampedPose>& poses);

}  // namespace flatland::app
