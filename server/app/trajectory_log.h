// The camera's estimated trajectory (for --trajectory) and its ground truth (--ground-truth),
// written by the frontend and the loop-closure stage, read by anyone (thread-safe). After a
// loop closure each frame follows the newest keyframe gated before it to that keyframe's
// optimised pose.
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

#include "core/pose.h"

namespace flatland::app {

struct StampedPose {
  double timestamp_s;
  Pose T_W_C;
};

class TrajectoryLog {
 public:
  void addFrame(double timestamp_s, const Pose& T_W_C_odometry);
  // A keyframe for loop closure, gated at the last added frame (ids increase).
  void addKeyframe(uint64_t id, const Pose& T_W_C_odometry);
  // The loop closer's pose of keyframe `id` (one added before).
  void setOptimised(uint64_t id, const Pose& T_W_C);
  void addGroundTruth(double timestamp_s, const Pose& T_W_C);

  std::vector<StampedPose> trajectory() const;
  std::vector<StampedPose> groundTruth() const;

 private:
  mutable std::mutex mutex_;
  std::vector<StampedPose> frames_;
  // Per frame, the keyframes gated before it (so the newest is the one it follows).
  std::vector<size_t> frame_keyframes_;
  std::vector<uint64_t> keyframe_ids_;  // increasing
  std::vector<Pose> keyframe_odometry_, keyframe_optimised_;
  std::vector<StampedPose> ground_truth_;
};

}  // namespace flatland::app
