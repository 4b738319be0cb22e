// Configuration of visual odometry, IMU fill-in, the keyframe gate, RGBD-ICP and loop closure.
#pragma once

#include <string>

#include "core/status.h"

namespace flatland::odometry {

struct OdometryConfig {
  // Where keyframe poses come from: visual odometry, or the source's ground truth (to judge
  // the map alone).
  std::string pose_source = "visual";  // visual | ground_truth
  std::string detector = "fast";       // fast | orb | gftt
  int max_features = 1000;
  int fast_threshold = 20;
  int klt_window_px = 21;
  int klt_pyramid_levels = 3;
  int ransac_iterations = 200;
  double ransac_inlier_px = 1.0;
  int min_inliers = 15;
  bool refine_nonlinear = true;
  // Frames are tracked against a keyframe: a frame becomes the new one when fewer than this
  // fraction of the keyframe's features are its inliers. 1 (the default): a keyframe stays only
  // while every feature is an inlier, in practice frame to frame. Below 1 the keyframe's 3D
  // points serve many frames: 0.85 tracks 7-Scenes better
  // (chosen on the first half of its dev clip) but does worse on two_level.
  double keyframe_min_inlier_fraction = 1;
  double keyframe_translation_m = 0.1;  // JFR 2009 section 4
  double keyframe_rotation_rad = 0.1;   // JFR 2009 section 4
  bool imu_fill_in = true;              // JFR 2009 section 4
  // Roll and pitch held to the accelerometer's gravity (GravityTiltFilter): a tilt error is
  // removed with this time constant (0: off), measured over this window.
  double imu_tilt_time_constant_s = 1;
  double imu_tilt_window_s = 2;
  // RGBD-ICP, Henry et al. 2010 section III-B
  double icp_alpha = 0.5;  // 0 = ICP only, 1 = RANSAC only
  int icp_iterations = 5;
  double icp_downsample_m = 0.02;
  double icp_max_correspondence_m = 0.05;
  double icp_outlier_fraction = 0.1;
  bool icp_reject_boundary = true;

  template <typename F>
  void fields(F& f) {
    f("pose_source", pose_source);
    f("detector", detector);
    f("max_features", max_features);
    f("fast_threshold", fast_threshold);
    f("klt_window_px", klt_window_px);
    f("klt_pyramid_levels", klt_pyramid_levels);
    f("ransac_iterations", ransac_iterations);
    f("ransac_inlier_px", ransac_inlier_px);
    f("min_inliers", min_inliers);
    f("refine_nonlinear", refine_nonlinear);
    f("keyframe_min_inlier_fraction", keyframe_min_inlier_fraction);
    f("keyframe_translation_m", keyframe_translation_m);
    f("keyframe_rotation_rad", keyframe_rotation_rad);
    f("imu_fill_in", imu_fill_in);
    f("imu_tilt_time_constant_s", imu_tilt_time_constant_s);
    f("imu_tilt_window_s", imu_tilt_window_s);
    f("icp_alpha", icp_alpha);
    f("icp_iterations", icp_iterations);
    f("icp_downsample_m", icp_downsample_m);
    f("icp_max_correspondence_m", icp_max_correspondence_m);
    f("icp_outlier_fraction", icp_outlier_fraction);
    f("icp_reject_boundary", icp_reject_boundary);
  }
  Status validate() const;
};

struct LoopClosureConfig {
  bool enabled = true;
  double candidate_radius_m = 2.0;  // keyframes with a similar estimated pose
  int min_keyframe_gap = 30;        // do not match against the most recent keyframes
  int max_candidates = 3;           // verified per keyframe: nearest by pose, then by appearance
  int vocabulary_words = 256;       // bag of ORB words for place recognition
  int min_inliers = 40;             // Henry et al. 2010: a minimum RANSAC inlier count
  double max_inlier_rms_m = 0.03;   // 3D distance of the inliers after RGBD-ICP, at 1 m range
  double loop_sigma_m = 0.02;       // std dev of a verified loop constraint (m; rad alike)
  double odometry_drift_fraction = 0.02;  // std dev of odometry per metre travelled
  double huber_scale = 1.0;               // robust loss of the pose graph, in std devs
  // Its thread's nice value: on a saturated machine the mapper comes first (CFS weight a
  // tenth at 10); 0 competes evenly, so closures keep coming while other work hogs the CPU.
  int thread_nice = 10;

  template <typename F>
  void fields(F& f) {
    f("enabled", enabled);
    f("candidate_radius_m", candidate_radius_m);
    f("min_keyframe_gap", min_keyframe_gap);
    f("max_candidates", max_candidates);
    f("vocabulary_words", vocabulary_words);
    f("min_inliers", min_inliers);
    f("max_inlier_rms_m", max_inlier_rms_m);
    f("loop_sigma_m", loop_sigma_m);
    f("odometry_drift_fraction", odometry_drift_fraction);
    f("huber_scale", huber_scale);
    f("thread_nice", thread_nice);
  }
  Status validate() const;
};

}  // namespace flatland::odometry
