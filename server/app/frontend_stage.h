// The frontend thread: turns each frame into depth (stereo matching when the source has no
// depth) and an organized cloud, poses it (visual odometry, or the source's ground truth with
// odometry.pose_source), and sends the keyframes its gate accepts to the mapper and to loop
// closure. The world frame starts at the first ground-truth pose when the source has one,
// else at the floor found in the first frame.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>

#include "app/app_config.h"
#include "app/frame_trace.h"
#include "app/pipeline_items.h"
#include "app/trajectory_log.h"
#include "app/world_correction.h"
#include "core/bounded_queue.h"
#include "core/metrics.h"
#include "mapping/map_journal.h"
#include "odometry/keyframe_gate.h"
#include "odometry/visual_odometry.h"
#include "sensors/frame_source.h"
#include "stereo/stereo_matcher.h"

namespace flatland::app {

class FrontendStage {
 public:
  // `info` must outlive the stage (a live source completes it before its first frame);
  // `correction` poses the robot in the corrected world.
  FrontendStage(const AppConfig& config, const sensors::SourceInfo& info, TrajectoryLog& trajectory,
                const WorldCorrection& correction, metrics::Registry& registry);

  // Before run(): keyframe ids are `base` + frame index (after the anchors of a stored map).
  void setKeyframeIdBase(uint64_t base) { keyframe_id_base_ = base; }
  // Before run(): a replay resumed after the state folder's last keyframe, whose frame is read
  // again as the odometry's first image (it is in the map already).
  void resumeAfter(const mapping::MapJournal::Position& keyframe);

  struct Outputs {
    BoundedQueue<std::shared_ptr<KeyframeItem>>& keyframes;
    BoundedQueue<std::shared_ptr<LoopItem>>* loop_keyframes;  // null: no loop closure
    // The robot base's pose T_W_B after every posed frame (of source time stamp_s), when the
    // source knows the mount.
    std::function<void(const Pose& T_W_B, double stamp_s)> robot;
    // Every frame as it arrives, before it is processed (the robot camera's live view).
    std::function<void(const sensors::Frame& frame)> frame;
    // Once, before the first frame is processed: the source's sensors (a live source has
    // completed them by then).
    std::function<void(const sensors::SourceInfo& info)> sensors;
  };
  // The thread's body, until `frames` is closed and empty. `realtime`: full output queues
  // drop their oldest item.
  void run(BoundedQueue<std::shared_ptr<sensors::Frame>>& frames, const Outputs& outputs,
           bool realtime, FrameTrace* trace);

  int64_t framesProcessed() const { return frames_processed_.load(); }
  int64_t keyframesGated() const { return keyframes_gated_.load(); }

 private:
  // Depth and the cloud of frame `f`, when it has either.
  std::optional<sensors::PointCloud> cloudOf(sensors::Frame& f, FrameTrace* trace);
  // The pose of frame `f` from the configured pose source, or nullopt when it has none.
  std::optional<Pose> estimatePose(const sensors::Frame& f, const sensors::PointCloud& cloud,
                                   FrameTrace* trace);
  // The world frame of visual odometry, decided at its first frame.
  Pose initialPose(const sensors::Frame& f, const sensors::PointCloud& cloud) const;
  // Moves the frame's ground truth into the level world when the source's ground-truth frame
  // is not level (its gravity is not -z, as in 7-Scenes): the world is that frame turned to
  // put gravity along -z and shifted to put the floor under the first camera at z = 0.
  void levelGroundTruth(sensors::Frame& f, const sensors::PointCloud& cloud);
  void sendKeyframe(sensors::Frame& f, const Pose& T_W_C, sensors::PointCloud cloud,
                    const Outputs& outputs, bool realtime);

  // Creates the stereo matcher and the odometry the source's info asks for.
  void configure();

  const sensors::SourceInfo& info_;
  stereo::StereoConfig stereo_config_;
  odometry::OdometryConfig odometry_config_;
  bool configured_ = false;
  TrajectoryLog& trajectory_;
  const WorldCorrection& correction_;
  std::unique_ptr<stereo::StereoMatcher> matcher_;
  std::unique_ptr<odometry::VisualOdometry> odometry_;
  odometry::KeyframeGate gate_;
  uint64_t keyframe_id_base_ = 0;
  std::optional<Pose> resume_T_W_C_;               // a resumed replay's last keyframe pose
  std::optional<int64_t> resume_reference_frame_;  // ... and its frame, read again first
  std::optional<Pose> T_W_C_;                      // the latest pose
  bool warned_unposed_clouds_ = false;             // point clouds after the first: said once
  bool ground_truth_levelled_ = false;             // T_W_G_ is decided (at the first posed cloud)
  std::optional<Pose> T_W_G_;  // the level world from a tilted ground-truth frame G
  std::atomic<int64_t> frames_processed_{0}, keyframes_gated_{0};
  metrics::Histogram& depth_timer_;
  metrics::Histogram& odometry_timer_;
  metrics::Counter& frames_processed_counter_;
  metrics::Gauge& valid_depth_gauge_;
  metrics::Counter& unposed_frames_counter_;
  metrics::Counter& keyframes_dropped_counter_;
  metrics::Counter& vo_failures_counter_;
  metrics::Counter& imu_fill_in_counter_;
};

}  // namespace flatland::app
