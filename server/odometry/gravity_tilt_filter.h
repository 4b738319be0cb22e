// Roll and pitch of the odometry held to gravity. Over a sliding window, the accelerometer's
// specific force turned into W by the odometry's rotation integrates to the velocity change
// (from the odometry's positions) plus gravity; the rotation that takes that measured up onto
// W's z is the odometry's tilt error. A fraction of it is applied each frame (a first-order
// filter with the configured time constant), so linear accelerations and noise average out
// while tilt drift cannot build up. Yaw and position are left to the odometry.
#pragma once

#include <deque>
#include <limits>
#include <span>

#include "core/pose.h"
#include "sensors/frame.h"

namespace flatland::odometry {

class GravityTiltFilter {
 public:
  // `window_s`: how long the specific force is integrated; `time_constant_s`: how fast a
  // measured tilt error is removed.
  GravityTiltFilter(double window_s, double time_constant_s);

  void reset();
  // One frame: the odometry's T_W_C at `t_s`, the IMU samples since the previous frame (in I,
  // with the camera-from-IMU `T_C_I`). Returns the rotation of W, about the camera, to
  // left-multiply onto the frame's rotation (identity until the window has filled).
  Eigen::Quaterniond update(double t_s, const Pose& T_W_C, std::span<const sensors::ImuSample> imu,
                            const Pose& T_C_I);

 private:
  struct Record {
    double t_s;
    Eigen::Vector3d p_W;         // the IMU's position
    Eigen::Vector3d force_dt_W;  // integral of the specific force since the previous frame
  };
  double window_s_, time_constant_s_;
  std::deque<Record> records_;
  Eigen::Quaterniond previous_R_W_I_ = Eigen::Quaterniond::Identity();
  double previous_t_s_ = 0;
  double previous_sample_t_s_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace flatland::odometry
