// The simulated robot's IMU (docs/design.md, "The simulated robot"): the ideal samples of the
// base's motion, on the IMU clock, with the IMU at the base origin (frame I = B). Between two
// poses the body turns at a constant rate and moves at a constant velocity, changed at the
// interval's start: the gyro reads that rate, the accelerometer gravity and, in its first
// sample, that change of velocity.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/pose.h"
#include "sensors/frame.h"

namespace flatland::app {

class SimImu {
 public:
  // Standing at `T_W_B` at time `t_s`, its samples every 1 / `rate_hz` seconds.
  SimImu(double rate_hz, const Pose& T_W_B, double t_s);

  // The samples in (the previous time, `t_s`] of the motion to `T_W_B`.
  std::vector<sensors::ImuSample> advance(const Pose& T_W_B, double t_s);

 private:
  double period_s_;
  Pose T_W_B_;
  double t_s_;
  Eigen::Vector3d velocity_W_m_s_ = Eigen::Vector3d::Zero();
};

}  // namespace flatland::app
