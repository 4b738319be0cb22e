// Visual odometry for frames with depth (RGB-D, or stereo after disparity), after JFR 2009
// section 4: each frame is tracked against a keyframe (the previous frame by default, see
// OdometryConfig::keyframe_min_inlier_fraction): the keyframe's corners tracked with pyramidal
// KLT from where the constant-velocity motion puts them, 3D from depth, RANSAC over
// three-point absolute-orientation hypotheses scored by reprojection error, the winner
// refined by Gauss-Newton on reprojection error, then jointly with dense point-to-plane ICP
// (RGBD-ICP, Henry et al. 2010, weighted by icp_alpha). When vision fails (too few inliers) the
// rotation comes from the integrated gyro and the velocity is kept (IMU fill-in). With an
// accelerometer, roll and pitch are held to gravity (GravityTiltFilter).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/pose.h"
#include "odometry/odometry_config.h"
#include "sensors/camera.h"
#include "sensors/frame.h"

namespace flatland::odometry {

struct VoResult {
  Pose T_W_C;
  bool visual_ok = false;    // the pose comes from vision
  bool imu_fill_in = false;  // vision failed; rotation from the gyro
  int tracked = 0;           // features tracked from the previous frame
  int inliers = 0;
  double rms_reprojection_px = 0;
  int icp_pairs = 0;  // dense RGBD-ICP correspondences (0 when alpha is 1)
  double icp_rms_m = 0;
  std::string failure;  // why vision failed, empty if it did not
};

class VisualOdometry {
 public:
  VisualOdometry(const OdometryConfig& config, const sensors::PinholeCamera& camera);
  ~VisualOdometry();

  // The first frame's pose; later poses follow from tracking.
  void initialise(const Pose& T_W_C0);
  // Tracks one frame (grey image and registered depth in metres, NaN = none). `imu` are the
  // samples since the previous frame, in frame I with `T_C_I` (both optional).
  VoResult track(const GrayImage& gray, const DepthImage& depth, double timestamp_s,
                 const std::vector<sensors::ImuSample>& imu, const std::optional<Pose>& T_C_I);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flatland::odometry
