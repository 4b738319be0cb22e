#include "app/sim_imu.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

namespace flatland::app {

SimImu::SimImu(double rate_hz, const Pose& T_W_B, double t_s)
    : period_s_(1 / rate_hz), T_W_B_(T_W_B), t_s_(t_s) {}

std::vector<sensors::ImuSample> SimImu::advance(const Pose& T_W_B, double t_s) {
  std::vector<sensors::ImuSample> samples;
  const double dt_s = t_s - t_s_;
  if (dt_s <= 0) return samples;
  const Eigen::Quaterniond q0 = T_W_B_.rotation(), q1 = T_W_B.rotation();
  const Eigen::Vector3d velocity_W = (T_W_B.translation() - T_W_B_.translation()) / dt_s;
  const Eigen::AngleAxisd turn_B(q0.conjugate() * q1);
  const Eigen::Vector3d rate_B = turn_B.angle() * turn_B.axis() / dt_s;
  const Eigen::Vector3d up_W(0, 0, sensors::kStandardGravity_m_s2);
  bool first = true;
  for (auto j = static_cast<int64_t>(std::floor(t_s_ / period_s_ + 1e-9)) + 1;
       j * period_s_ <= t_s + 1e-9; ++j, first = false) {
    const double at_s = j * period_s_;
    // The change of velocity falls in the first sample's period, as an IMU that averages
    // over its period measures a step in velocity.
    const Eigen::Vector3d acceleration_W =
        first ? Eigen::Vector3d((velocity_W - velocity_W_m_s_) / period_s_)
              : Eigen::Vector3d::Zero();
    sensors::ImuSample sample;
    sample.timestamp_s = at_s;
    sample.gyro_rad_s = rate_B;
    sample.accel_m_s2 = q0.slerp((at_s - t_s_) / dt_s, q1).conjugate() * (acceleration_W + up_W);
    samples.push_back(sample);
  }
  // With no sample in the interval, its change of velocity falls in the next one.
  if (samples.empty()) return samples;
  T_W_B_ = T_W_B;
  t_s_ = t_s;
  velocity_W_m_s_ = velocity_W;
  return samples;
}

}  // namespace flatland::app
