#include "sensors/trajectory.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace flatland::sensors {
namespace {
constexpr double kDerivativeStep_s = 1e-3;
}  // namespace

Trajectory::Trajectory(const TrajectorySpec& spec)
    : speed_m_s_(spec.speed_m_s),
      static_yaw_rad_(spec.static_yaw_deg * M_PI / 180.0),
      closed_(spec.closed) {
  for (const auto& w : spec.waypoints) points_.emplace_back(w[0], w[1], w[2]);
  if (closed_ && points_.size() > 1) {
    // Lap after lap: the waypoint sequence stays periodic, so the spline wraps as for one lap.
    const size_t per_lap = points_.size();
    for (int lap = 1; lap < spec.laps; ++lap) {
      for (size_t i = 0; i < per_lap; ++i) points_.push_back(points_[i]);
    }
    points_.push_back(points_.front());
  }
  cumulative_m_.push_back(0);
  for (size_t i = 1; i < points_.size(); ++i) {
    cumulative_m_.push_back(cumulative_m_.back() + (points_[i] - points_[i - 1]).norm());
  }
  total_length_m_ = cumulative_m_.back();
  // A single waypoint: stand still for static_frames frames (the caller limits the count);
  // give it a nominal duration so time still advances.
  duration_s_ = points_.size() > 1 ? total_length_m_ / speed_m_s_ : 1e9;
}

Eigen::Vector3d Trajectory::position(double t_s) const {
  if (points_.size() == 1) return points_[0];
  const double s = std::clamp(t_s * speed_m_s_, 0.0, total_length_m_);
  const size_t n = points_.size();
  size_t i =
      std::upper_bound(cumulative_m_.begin(), cumulative_m_.end(), s) - cumulative_m_.begin();
  i = std::clamp<size_t>(i, 1, n - 1) - 1;  // segment [i, i+1]
  const double segment = cumulative_m_[i + 1] - cumulative_m_[i];
  const double u = segment > 0 ? (s - cumulative_m_[i]) / segment : 0;
  auto at = [&](long k) -> const Eigen::Vector3d& {
    if (closed_) return points_[((k % static_cast<long>(n - 1)) + (n - 1)) % (n - 1)];
    return points_[std::clamp<long>(k, 0, static_cast<long>(n) - 1)];
  };
  const long k = static_cast<long>(i);
  const Eigen::Vector3d &p0 = at(k - 1), &p1 = at(k), &p2 = at(k + 1), &p3 = at(k + 2);
  const double u2 = u * u, u3 = u2 * u;
  return 0.5 * ((2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u2 +
                (-p0 + 3 * p1 - 3 * p2 + p3) * u3);
}

double Trajectory::yaw(double t_s) const {
  if (points_.size() == 1) return static_yaw_rad_;
  // Heading of the path tangent; at the very end, the tangent just before it.
  const double t = std::clamp(t_s, kDerivativeStep_s, duration_s_ - kDerivativeStep_s);
  const Eigen::Vector3d d = position(t + kDerivativeStep_s) - position(t - kDerivativeStep_s);
  return std::atan2(d.y(), d.x());
}

Pose Trajectory::T_W_B(double t_s) const {
  return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(yaw(t_s), Eigen::Vector3d::UnitZ())),
              position(t_s));
}

Eigen::Vector3d Trajectory::velocity(double t_s) const {
  // Inside the path, so that a difference across its start or end does not halve the speed.
  const double t = std::clamp(t_s, kDerivativeStep_s,
                              std::max(kDerivativeStep_s, duration_s_ - kDerivativeStep_s));
  return (position(t + kDerivativeStep_s) - position(t - kDerivativeStep_s)) /
         (2 * kDerivativeStep_s);
}

ImuSample Trajectory::idealImu(double t_s, double period_s) const {
  // Means over the period, so that the samples integrate to the trajectory's velocity and
  // heading changes, its steps at the waypoints included.
  const Eigen::Vector3d a_W = (velocity(t_s) - velocity(t_s - period_s)) / period_s;
  const double turn = std::remainder(yaw(t_s) - yaw(t_s - period_s), 2 * M_PI);
  const Pose T = T_W_B(t_s - period_s / 2);
  ImuSample sample;
  sample.timestamp_s = t_s;
  sample.gyro_rad_s = Eigen::Vector3d(0, 0, turn / period_s);  // yaw-only motion: rate about z
  sample.accel_m_s2 =
      T.rotation().conjugate() * (a_W + Eigen::Vector3d(0, 0, kStandardGravity_m_s2));
  return sample;
}

}  // namespace flatland::sensors
