// What a FrameSource yields: one time step of a camera (grey/colour, right image or depth or
// a point cloud), the IMU samples since the previous frame, and ground truth when known.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/label.h"
#include "core/pose.h"
#include "sensors/camera.h"

namespace flatland::sensors {

constexpr double kStandardGravity_m_s2 = 9.80665;

// One IMU reading in the IMU frame I: angular rate (rad/s) and specific force (m/s^2,
// gravity included: at rest the accelerometer reads +9.81 upwards).
struct ImuSample {
  double timestamp_s = 0;
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_m_s2 = Eigen::Vector3d::Zero();
};

// A point cloud in the camera frame C (metres). Organized when width * height == size,
// row-major like an image; invalid organized points are NaN.
struct PointCloud {
  std::vector<Eigen::Vector3f> points_C;
  std::vector<Rgb8> colors;  // empty or one per point
  int width = 0, height = 0;
  bool organized() const {
    return width > 0 && height > 1 && static_cast<size_t>(width) * height == points_C.size();
  }
};

struct Frame {
  int64_t index = 0;               // 0, 1, 2, ... in source order
  double timestamp_s = 0;          // source clock, strictly increasing
  GrayImage gray;                  // left (or only) camera; empty for point-cloud sources
  ColorImage color;                // empty when the source has no colour
  GrayImage right_gray;            // rectified right image of a stereo pair, else empty
  DepthImage depth;                // depth registered to `gray` (RGB-D, synthetic), else empty
  PointCloud cloud;                // point-cloud sources only
  std::vector<ImuSample> imu;      // samples with previous frame's time < t <= this frame's time
  std::optional<Pose> T_W_C_true;  // ground truth, in the source's own world frame
  // Synthetic worlds only: per pixel the surface id (0 = none) and its ground-truth label.
  Image<uint16_t> surface_id;
  Image<Label> label;
  // Ground-truth left disparity in pixels (NaN = unknown), where the dataset has one.
  Image<float> disparity_true_px;
};

// What a source is, known before the first frame.
struct SourceInfo {
  // "synthetic", "7scenes", "tum", "kitti", "euroc", "middlebury", "pcd", "none"
  std::string kind;
  std::string path;
  PinholeCamera camera;              // of `gray` (rectified for stereo sources)
  std::optional<double> baseline_m;  // stereo sources
  bool has_color = false, has_depth = false, has_right = false, has_cloud = false;
  bool has_imu = false, has_ground_truth = false;
  double disparity_offset_px = 0;  // depth = f * baseline / (disparity + offset) (Middlebury)
  bool has_disparity_truth = false;
  // What Frame::T_W_C_true describes when it is not exactly the camera (e.g. "INS pose:
  // use the translation only"); empty when it is the camera pose.
  std::string ground_truth_note;
  std::optional<Eigen::Vector3d> gravity_W;  // unit vector, in the ground-truth world frame
  std::optional<Pose> T_C_I;                 // IMU frame to camera frame
  std::optional<Pose> T_B_C;                 // camera mount on the robot base
  double nominal_rate_hz = 0;
  std::optional<int64_t> frame_count;
  // Frames arrive as they happen (a robot): never paced, and info() is complete only once
  // the first frame is out (the robot declares its sensors when it connects).
  bool live = false;
};

}  // namespace flatland::sensors
