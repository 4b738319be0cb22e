#include "app/trajectory_log.h"

#include <algorithm>

#include "core/check.h"
#include "odometry/loop_closure.h"

namespace flatland::app {

void TrajectoryLog::addFrame(double timestamp_s, const Pose& T_W_C_odometry) {
  std::lock_guard lock(mutex_);
  frames_.push_back({timestamp_s, T_W_C_odometry});
  frame_keyframes_.push_back(keyframe_odometry_.size());
}

void TrajectoryLog::addKeyframe(uint64_t id, const Pose& T_W_C_odometry) {
  std::lock_guard lock(mutex_);
  FLATLAND_CHECK(!frames_.empty(), "a keyframe after its frame");
  keyframe_ids_.push_back(id);
  keyframe_odometry_.push_back(T_W_C_odometry);
  keyframe_optimised_.push_back(T_W_C_odometry);
  frame_keyframes_.back() = keyframe_odometry_.size();
}

void TrajectoryLog::setOptimised(uint64_t id, const Pose& T_W_C) {
  std::lock_guard lock(mutex_);
  const auto at = std::lower_bound(keyframe_ids_.begin(), keyframe_ids_.end(), id);
  FLATLAND_CHECK(at != keyframe_ids_.end() && *at == id, "an optimised pose of a known keyframe");
  keyframe_optimised_[at - keyframe_ids_.begin()] = T_W_C;
}

void TrajectoryLog::addGroundTruth(double timestamp_s, const Pose& T_W_C) {
  std::lock_guard lock(mutex_);
  ground_truth_.push_back({timestamp_s, T_W_C});
}

std::vector<StampedPose> TrajectoryLog::trajectory() const {
  std::lock_guard lock(mutex_);
  std::vector<StampedPose> corrected = frames_;
  for (size_t i = 0; i < corrected.size(); ++i) {
    const size_t keyframes = frame_keyframes_[i];
    if (keyframes == 0) continue;
    const size_t k = keyframes - 1;
    corrected[i].T_W_C =
        odometry::followKeyframe(keyframe_optimised_[k], keyframe_odometry_[k], frames_[i].T_W_C);
  }
  return corrected;
}

std::vector<StampedPose> TrajectoryLog::groundTruth() const {
  std::lock_guard lock(mutex_);
  return ground_truth_;
}

}  // namespace flatland::app
