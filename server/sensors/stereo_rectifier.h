// Rectification of a calibrated raw stereo pair with OpenCV (stereoRectify, zero disparity at
// infinity, only valid pixels; then initUndistortRectifyMap and remap): undistorted images
// whose epipolar lines are rows, and the rectified left camera they are seen by.
#pragma once

#include <memory>

#include "core/image.h"
#include "core/pose.h"
#include "sensors/camera.h"
#include "sensors/stereo_calibration.h"

namespace flatland::sensors {

class StereoRectifier {
 public:
  explicit StereoRectifier(const StereoCalibration& calibration);

  // The rectified left camera (no distortion) and the pair's baseline in metres.
  const PinholeCamera& camera() const { return camera_; }
  double baselineM() const { return baseline_m_; }
  // The rectified left camera R in the raw left camera L's frame (a pure rotation).
  const Pose& T_L_R() const { return T_L_R_; }

  // Rectifies a raw pair of the calibration's size in place.
  void apply(GrayImage& left, GrayImage& right) const;

 private:
  PinholeCamera camera_;
  double baseline_m_ = 0;
  Pose T_L_R_;
  struct Maps;  // OpenCV's remap tables, kept out of this header
  std::shared_ptr<const Maps> maps_;
};

}  // namespace flatland::sensors
