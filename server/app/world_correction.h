// The loop closer's corrections of the odometry's world, from the loop-closure stage to the
// mapper (which re-poses the map) and on to the frontend (robot pose) and new keyframes.
#pragma once

#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "core/pose.h"

namespace flatland::app {

struct PoseCorrection {
  // Optimised T_W_C per loop-closure keyframe id.
  std::vector<std::pair<uint64_t, Pose>> T_W_C_by_keyframe;
  Pose odometry_to_world;  // T_W_C = odometry_to_world * T_W_C (odometry), newest keyframe
};

class WorldCorrection {
 public:
  // Loop-closure stage: a newer correction replaces one the mapper has not taken yet.
  void post(std::shared_ptr<const PoseCorrection> correction);
  // Mapper stage: the pending correction (or null), which from now on poses new keyframes.
  std::shared_ptr<const PoseCorrection> take();
  // The correction the map follows: T_W_C = odometryToWorld() * T_W_C (odometry).
  Pose odometryToWorld() const;

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const PoseCorrection> pending_;
  Pose odometry_to_world_;
};

}  // namespace flatland::app
