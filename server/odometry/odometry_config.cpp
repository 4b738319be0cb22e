#include "odometry/odometry_config.h"

#include "core/config.h"

namespace flatland::odometry {

using namespace config;  // NOLINT: the require* checks

Status OdometryConfig::validate() const {
  return firstError(
      {requireOneOf("pose_source", pose_source, {"visual", "ground_truth"}),
       requireOneOf("detector", detector, {"fast", "orb", "gftt"}),
       requirePositive("max_features", max_features),
       requirePositive("fast_threshold", fast_threshold),
       requirePositive("klt_window_px", klt_window_px),
       requirePositive("klt_pyramid_levels", klt_pyramid_levels),
       requirePositive("ransac_iterations", ransac_iterations),
       requirePositive("ransac_inlier_px", ransac_inlier_px),
       requireInRange("min_inliers", min_inliers, 3, 1e6),
       requireInRange("keyframe_min_inlier_fraction", keyframe_min_inlier_fraction, 0, 1),
       requireNonNegative("keyframe_translation_m", keyframe_translation_m),
       requireNonNegative("keyframe_rotation_rad", keyframe_rotation_rad),
       requireNonNegative("imu_tilt_time_constant_s", imu_tilt_time_constant_s),
       requirePositive("imu_tilt_window_s", imu_tilt_window_s),
       requireInRange("icp_alpha", icp_alpha, 0, 1),
       requireNonNegative("icp_iterations", icp_iterations),
       requirePositive("icp_downsample_m", icp_downsample_m),
       requirePositive("icp_max_correspondence_m", icp_max_correspondence_m),
       requireInRange("icp_outlier_fraction", icp_outlier_fraction, 0, 0.9)});
}

Status LoopClosureConfig::validate() const {
  return firstError({requirePositive("candidate_radius_m", candidate_radius_m),
                     requireNonNegative("min_keyframe_gap", min_keyframe_gap),
                     requireNonNegative("max_candidates", max_candidates),
                     requireInRange("vocabulary_words", vocabulary_words, 16, 65536),
                     requireInRange("min_inliers", min_inliers, 3, 1e6),
                     requirePositive("max_inlier_rms_m", max_inlier_rms_m),
                     requirePositive("loop_sigma_m", loop_sigma_m),
                     requirePositive("odometry_drift_fraction", odometry_drift_fraction),
                     requirePositive("huber_scale", huber_scale),
                     requireInRange("thread_nice", thread_nice, 0, 19)});
}

}  // namespace flatland::odometry
