#include "odometry/gravity_tilt_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace flatland::odometry {
namespace {
// Frames averaged for each end's velocity: one frame's position noise would swamp it.
constexpr size_t kVelocityFrames = 6;
// A measured up this far from gravity's magnitude, or this far turned, is a bad estimate
// (the odometry's velocity jumped), not tilt.
constexpr double kMaxForceDeviation_m_s2 = 0.5;
constexpr double kMaxTiltRad = 5 * M_PI / 180;
}  // namespace

GravityTiltFilter::GravityTiltFilter(double window_s, double time_constant_s)
    : window_s_(window_s), time_constant_s_(time_constant_s) {}

void GravityTiltFilter::reset() {
  records_.clear();
  previous_R_W_I_ = Eigen::Quaterniond::Identity();
  previous_sample_t_s_ = std::numeric_limits<double>::quiet_NaN();
}

Eigen::Quaterniond GravityTiltFilter::update(double t_s, const Pose& T_W_C,
                                             std::span<const sensors::ImuSample> imu,
                                             const Pose& T_C_I) {
  const Pose T_W_I = T_W_C * T_C_I;
  const Eigen::Quaterniond R_W_I = T_W_I.rotation();
  const bool first = records_.empty();
  Eigen::Vector3d force_dt_W = Eigen::Vector3d::Zero();
  for (const sensors::ImuSample& sample : imu) {
    // Each sample stands for the interval since the one before it.
    const double dt_s = std::isnan(previous_sample_t_s_)
                            ? (imu.size() > 1 ? imu[1].timestamp_s - imu[0].timestamp_s : 0)
                            : sample.timestamp_s - previous_sample_t_s_;
    previous_sample_t_s_ = sample.timestamp_s;
    // The rotation at the sample, between the previous frame's and this one's.
    const double span = t_s - previous_t_s_;
    const double s =
        span > 0 ? std::clamp((sample.timestamp_s - previous_t_s_) / span, 0.0, 1.0) : 1.0;
    const Eigen::Quaterniond R = previous_R_W_I_.slerp(s, R_W_I);
    force_dt_W += R * sample.accel_m_s2 * dt_s;
  }
  previous_R_W_I_ = R_W_I;
  previous_t_s_ = t_s;
  if (first || imu.empty()) {
    // Without samples the window would integrate a gap: start again from here.
    records_.clear();
    records_.push_back({t_s, T_W_I.translation(), Eigen::Vector3d::Zero()});
    return Eigen::Quaterniond::Identity();
  }
  records_.push_back({t_s, T_W_I.translation(), force_dt_W});
  while (records_.size() > 2 && t_s - records_[1].t_s >= window_s_) records_.pop_front();
  const size_t n = records_.size();
  if (t_s - records_.front().t_s < window_s_ || n < 2 * kVelocityFrames + 2)
    return Eigen::Quaterniond::Identity();

  // Mean velocities over the first and the last kVelocityFrames intervals, and the force
  // integrated between their mid-times.
  const size_t k = kVelocityFrames, half = k / 2;
  const Record &a0 = records_[0], &a1 = records_[k], &b0 = records_[n - 1 - k],
               &b1 = records_[n - 1];
  const Eigen::Vector3d dv_W =
      (b1.p_W - b0.p_W) / (b1.t_s - b0.t_s) - (a1.p_W - a0.p_W) / (a1.t_s - a0.t_s);
  Eigen::Vector3d force_W = Eigen::Vector3d::Zero();
  for (size_t j = half + 1; j <= n - 1 - half; ++j) force_W += records_[j].force_dt_W;
  const double duration_s = records_[n - 1 - half].t_s - records_[half].t_s;
  const Eigen::Vector3d up_W = (force_W - dv_W) / duration_s;  // = -g in W when the tilt is right
  if (std::abs(up_W.norm() - sensors::kStandardGravity_m_s2) > kMaxForceDeviation_m_s2)
    return Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond error =
      Eigen::Quaterniond::FromTwoVectors(up_W.normalized(), Eigen::Vector3d::UnitZ());
  if (Eigen::AngleAxisd(error).angle() > kMaxTiltRad) return Eigen::Quaterniond::Identity();
  const double gain = std::min(1.0, (t_s - records_[n - 2].t_s) / time_constant_s_);
  const Eigen::Quaterniond correction = Eigen::Quaterniond::Identity().slerp(gain, error);
  // The window's records as if they had been corrected too, so the same error is not
  // removed twice.
  const Eigen::Vector3d pivot_W = T_W_C.translation();
  for (Record& r : records_) {
    r.force_dt_W = correction * r.force_dt_W;
    r.p_W = correction * (r.p_W - pivot_W) + pivot_W;
  }
  previous_R_W_I_ = correction * previous_R_W_I_;
  return correction;
}

}  // namespace flatland::odometry
