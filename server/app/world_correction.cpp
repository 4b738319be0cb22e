#include "app/world_correction.h"

namespace flatland::app {

void WorldCorrection::post(std::shared_ptr<const PoseCorrection> correction) {
  std::lock_guard lock(mutex_);
  pending_ = std::move(correction);
}

std::shared_ptr<const PoseCorrection> WorldCorrection::take() {
  std::lock_guard lock(mutex_);
  if (pending_) odometry_to_world_ = pending_->odometry_to_world;
  return std::move(pending_);
}

Pose WorldCorrection::odometryToWorld() const {
  std::lock_guard lock(mutex_);
  return odometry_to_world_;
}

}  // namespace flatland::app
