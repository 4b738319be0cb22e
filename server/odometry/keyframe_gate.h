// The keyframe gate of JFR 2009 section 4: a frame becomes a keyframe for the mapper only
// when the camera moved at least a distance or turned at least an angle since the last one
// (both 0: every frame, e.g. to measure the map's growth with the number of frames).
#pragma once

#include <optional>

#include "core/pose.h"

namespace flatland::odometry {

class KeyframeGate {
 public:
  KeyframeGate(double min_translation_m, double min_rotation_rad)
      : min_translation_m_(min_translation_m), min_rotation_rad_(min_rotation_rad) {}

  // True (and remembers the pose) for the first frame and whenever T_W_C moved far enough.
  bool accept(const Pose& T_W_C) {
    if (last_) {
      const Pose delta = last_->inverse() * T_W_C;
      if (delta.translation().norm() < min_translation_m_ && delta.angle() < min_rotation_rad_) {
        return false;
      }
    }
    last_ = T_W_C;
    return true;
  }

 private:
  double min_translation_m_, min_rotation_rad_;
  std::optional<Pose> last_;
};

}  // namespace flatland::odometry
