// A calibrated stereo pair: the raw cameras (with their radial-tangential distortion) and the
// right camera's pose relative to the left, as OpenCV's stereoCalibrate finds it from
// chessboard pairs (`flatland-calibrate stereo`) and as the stereo sources that rectify raw
// pairs read it (docs/sensors.md, "Stereo calibration files").
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "core/image.h"
#include "core/status.h"
#include "sensors/camera.h"

namespace flatland::sensors {

struct StereoCalibration {
  PinholeCamera left, right;  // raw: with distortion
  // A point in the left camera's frame in the right's: p_R = R_R_L p_L + t_R_L_m.
  Eigen::Matrix3d R_R_L = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_R_L_m = Eigen::Vector3d::Zero();
  double rms_reprojection_px = 0;  // of the calibration that found it
  int pairs_used = 0;
};

// The chessboard of a calibration: inner corners across and down, square edge in metres.
struct Chessboard {
  int columns = 9, rows = 6;
  double square_m = 0.025;
};

// Calibrates from left/right images of `board` (same size, the board seen whole in both);
// pairs where either image shows no board are skipped and named in `skipped`. Needs at
// least three usable pairs.
StatusOr<StereoCalibration> calibrateStereo(
    const std::vector<std::pair<GrayImage, GrayImage>>& pairs, const Chessboard& board,
    std::vector<int>* skipped = nullptr);

Status writeStereoCalibration(const StereoCalibration& calibration, const std::string& path);
// Refuses unknown keys, missing ones and bad values, naming them with the file.
StatusOr<StereoCalibration> readStereoCalibration(const std::string& path);

}  // namespace flatland::sensors
