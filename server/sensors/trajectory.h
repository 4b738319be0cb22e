// The robot's motion through a synthetic world: a Catmull-Rom spline through the waypoints,
// travelled at constant nominal speed, the base heading along the path (yaw only, z up).
// Gives T_W_B at any time and the ideal IMU readings (in the base frame B) derived from it.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/pose.h"
#include "sensors/frame.h"
#include "sensors/synthetic_world.h"

namespace flatland::sensors {

class Trajectory {
 public:
  explicit Trajectory(const TrajectorySpec& spec);

  double duration_s() const { return duration_s_; }
  double length_m() const { return total_length_m_; }
  Pose T_W_B(double t_s) const;
  // Noise-free IMU in B at t_s, as one that averages over its sample period (t_s - period_s,
  // t_s]: angular rate, and specific force a - g (g = -9.80665 z).
  ImuSample idealImu(double t_s, double period_s) const;

 private:
  Eigen::Vector3d position(double t_s) const;
  Eigen::Vector3d velocity(double t_s) const;
  double yaw(double t_s) const;

  std::vector<Eigen::Vector3d> points_;
  std::vector<double> cumulative_m_;  // arc length (chord) at each waypoint
  double total_length_m_ = 0, duration_s_ = 0, speed_m_s_ = 0, static_yaw_rad_ = 0;
  bool closed_ = false;
};

}  // namespace flatland::sensors
