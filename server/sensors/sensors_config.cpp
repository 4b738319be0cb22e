#include "sensors/sensors_config.h"

#include "core/config.h"

namespace flatland::sensors {

using namespace config;  // NOLINT: the require* checks

Status SourceConfig::validate() const {
  if (uri != "none" && uri != "robot" && uri.find(':') == std::string::npos) {
    return fieldError(
        "uri", "expected KIND:PATH (e.g. synthetic:two_level), robot or none, got '" + uri + "'");
  }
  return firstError({requireNonNegative("max_frames", static_cast<double>(max_frames)),
                     requireNonNegative("first_frame", static_cast<double>(first_frame)),
                     requirePositive("playback_speed", playback_speed),
                     requireInRange("thread_nice", thread_nice, 0, 19)});
}

Status SyntheticNoiseConfig::validate() const {
  return firstError({requireOneOf("depth_model", depth_model, {"none", "stereo", "kinect"}),
                     requirePositive("max_depth_m", max_depth_m),
                     requireNonNegative("image_noise_sigma", image_noise_sigma),
                     requireNonNegative("stereo_disparity_sigma_px", stereo_disparity_sigma_px),
                     requireNonNegative("kinect_sigma_coefficient", kinect_sigma_coefficient),
                     requireInRange("hole_fraction", hole_fraction, 0, 0.9),
                     requireNonNegative("gyro_noise_rad_s", gyro_noise_rad_s),
                     requireNonNegative("gyro_bias_rad_s", gyro_bias_rad_s),
                     requireNonNegative("accel_noise_m_s2", accel_noise_m_s2),
                     requireNonNegative("accel_bias_m_s2", accel_bias_m_s2),
                     requirePositive("imu_rate_hz", imu_rate_hz)});
}

}  // namespace flatland::sensors
