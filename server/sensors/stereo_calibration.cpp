#include "sensors/stereo_calibration.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>  // before opencv2/core/eigen.hpp, which needs it
#include <cmath>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

namespace flatland::sensors {
namespace {

cv::Mat matOf(const GrayImage& image) {
  return cv::Mat(image.height(), image.width(), CV_8UC1, const_cast<uint8_t*>(image.data()));
}

// The board's inner corners in `image`, refined to a tenth of a pixel; empty when not seen.
std::vector<cv::Point2f> cornersIn(const GrayImage& image, const Chessboard& board) {
  std::vector<cv::Point2f> corners;
  const cv::Mat mat = matOf(image);
  if (!cv::findChessboardCorners(mat, cv::Size(board.columns, board.rows), corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
    return {};
  cv::cornerSubPix(mat, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
  return corners;
}

PinholeCamera cameraOf(const cv::Mat& K, const cv::Mat& D, const cv::Size& size) {
  PinholeCamera camera{
      size.width,         size.height, K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
      K.at<double>(1, 2), {}};
  for (int i = 0; i < static_cast<int>(D.total()); ++i)
    camera.distortion.push_back(D.at<double>(i));
  return camera;
}

void emitCamera(YAML::Emitter& out, const char* key, const PinholeCamera& c) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "fx" << YAML::Value << c.fx << YAML::Key << "fy" << YAML::Value << c.fy;
  out << YAML::Key << "cx" << YAML::Value << c.cx << YAML::Key << "cy" << YAML::Value << c.cy;
  out << YAML::Key << "distortion" << YAML::Value << YAML::Flow << c.distortion;
  out << YAML::EndMap;
}

// The keys of `node`, each of `allowed` at most once, all of `required`.
Status checkKeys(const YAML::Node& node, const std::set<std::string>& allowed,
                 const std::string& where) {
  if (!node.IsMap()) return invalidArgument(where + ": expected a map");
  for (const auto& entry : node) {
    const std::string key = entry.first.as<std::string>();
    if (!allowed.contains(key)) {
      std::string names;
      for (const std::string& a : allowed) names += (names.empty() ? "" : ", ") + a;
      return invalidArgument(where + ": unknown key '" + key + "' (expected " + names + ")");
    }
  }
  for (const std::string& key : allowed)
    if (!node[key]) return invalidArgument(where + ": missing '" + key + "'");
  return okStatus();
}

StatusOr<PinholeCamera> readCamera(const YAML::Node& node, int width, int height,
                                   const std::string& where) {
  RETURN_IF_ERROR(checkKeys(node, {"fx", "fy", "cx", "cy", "distortion"}, where));
  PinholeCamera camera{width,
                       height,
                       node["fx"].as<double>(),
                       node["fy"].as<double>(),
                       node["cx"].as<double>(),
                       node["cy"].as<double>(),
                       node["distortion"].as<std::vector<double>>()};
  if (camera.distortion.size() != 4 && camera.distortion.size() != 5)
    return invalidArgument(where + ".distortion: 4 or 5 numbers (k1 k2 p1 p2 [k3]), got " +
                           std::to_string(camera.distortion.size()));
  RETURN_IF_ERROR(camera.validate().withContext(where));
  return camera;
}

}  // namespace

StatusOr<StereoCalibration> calibrateStereo(
    const std::vector<std::pair<GrayImage, GrayImage>>& pairs, const Chessboard& board,
    std::vector<int>* skipped) {
  if (board.columns < 2 || board.rows < 2 || !(board.square_m > 0))
    return invalidArgument("calibration board: needs at least 2x2 inner corners and a square > 0");
  if (pairs.empty()) return invalidArgument("calibration: no image pairs");
  const cv::Size size(pairs.front().first.width(), pairs.front().first.height());
  std::vector<cv::Point3f> board_points;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.columns; ++c)
      board_points.emplace_back(static_cast<float>(c * board.square_m),
                                static_cast<float>(r * board.square_m), 0.0f);
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> left, right;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const auto& [l, r] = pairs[i];
    if (l.width() != size.width || l.height() != size.height || r.width() != size.width ||
        r.height() != size.height)
      return invalidArgument("calibration pair " + std::to_string(i + 1) + ": " +
                             std::to_string(l.width()) + "x" + std::to_string(l.height()) +
                             " and " + std::to_string(r.width()) + "x" +
                             std::to_string(r.height()) + ", the first pair's left is " +
                             std::to_string(size.width) + "x" + std::to_string(size.height));
    auto corners_left = cornersIn(l, board), corners_right = cornersIn(r, board);
    if (corners_left.empty() || corners_right.empty()) {
      if (skipped) skipped->push_back(static_cast<int>(i));
      continue;
    }
    object.push_back(board_points);
    left.push_back(std::move(corners_left));
    right.push_back(std::move(corners_right));
  }
  if (object.size() < 3)
    return invalidArgument("calibration: the " + std::to_string(board.columns) + "x" +
                           std::to_string(board.rows) + " board was found in both images of " +
                           std::to_string(object.size()) + " pairs; at least 3 are needed");
  // Each camera alone first: stereoCalibrate from scratch converges badly.
  cv::Mat K_left, D_left, K_right, D_right, R, T, E, F;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::calibrateCamera(object, left, size, K_left, D_left, rvecs, tvecs);
  cv::calibrateCamera(object, right, size, K_right, D_right, rvecs, tvecs);
  StereoCalibration out;
  out.rms_reprojection_px = cv::stereoCalibrate(
      object, left, right, K_left, D_left, K_right, D_right, size, R, T, E, F,
      cv::CALIB_USE_INTRINSIC_GUESS,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-6));
  out.left = cameraOf(K_left, D_left, size);
  out.right = cameraOf(K_right, D_right, size);
  cv::cv2eigen(R, out.R_R_L);
  cv::cv2eigen(T, out.t_R_L_m);
  out.pairs_used = static_cast<int>(object.size());
  return out;
}

Status writeStereoCalibration(const StereoCalibration& calibration, const std::string& path) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap;
  out << YAML::Key << "image_size" << YAML::Value << YAML::Flow
      << std::vector<int>{calibration.left.width, calibration.left.height};
  emitCamera(out, "left", calibration.left);
  emitCamera(out, "right", calibration.right);
  std::vector<double> R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R.push_back(calibration.R_R_L(r, c));
  out << YAML::Key << "R_R_L" << YAML::Value << YAML::Flow << R;
  out << YAML::Key << "t_R_L_m" << YAML::Value << YAML::Flow
      << std::vector<double>{calibration.t_R_L_m.x(), calibration.t_R_L_m.y(),
                             calibration.t_R_L_m.z()};
  out << YAML::Key << "rms_reprojection_px" << YAML::Value << calibration.rms_reprojection_px;
  out << YAML::Key << "pairs_used" << YAML::Value << calibration.pairs_used;
  out << YAML::EndMap;
  std::ofstream file(path);
  file << "# Stereo calibration (flatland-calibrate stereo): raw cameras, p_R = R_R_L p_L + "
          "t_R_L_m\n"
       << out.c_str() << "\n";
  if (!file) return unavailable("cannot write " + path);
  return okStatus();
}

StatusOr<StereoCalibration> readStereoCalibration(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    return notFound("stereo calibration: no such file " + path);
  } catch (const YAML::Exception& e) {
    return invalidArgument(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  try {
    RETURN_IF_ERROR(checkKeys(
        root,
        {"image_size", "left", "right", "R_R_L", "t_R_L_m", "rms_reprojection_px", "pairs_used"},
        path));
    const auto size = root["image_size"].as<std::vector<int>>();
    const auto R = root["R_R_L"].as<std::vector<double>>();
    const auto t = root["t_R_L_m"].as<std::vector<double>>();
    if (size.size() != 2) return invalidArgument(path + ": image_size: [width, height]");
    if (R.size() != 9) return invalidArgument(path + ": R_R_L: 9 numbers, row-major");
    if (t.size() != 3) return invalidArgument(path + ": t_R_L_m: 3 numbers");
    StereoCalibration out;
    ASSIGN_OR_RETURN(out.left, readCamera(root["left"], size[0], size[1], path + ": left"));
    ASSIGN_OR_RETURN(out.right, readCamera(root["right"], size[0], size[1], path + ": right"));
    for (int i = 0; i < 9; ++i) out.R_R_L(i / 3, i % 3) = R[i];
    out.t_R_L_m = {t[0], t[1], t[2]};
    if (!((out.R_R_L * out.R_R_L.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6) ||
        !(std::abs(out.R_R_L.determinant() - 1) < 1e-6))
      return invalidArgument(path + ": R_R_L is not a rotation");
    if (!(out.t_R_L_m.norm() > 0) || !out.t_R_L_m.allFinite())
      return invalidArgument(path + ": t_R_L_m: the cameras are at the same place");
    out.rms_reprojection_px = root["rms_reprojection_px"].as<double>();
    out.pairs_used = root["pairs_used"].as<int>();
    return out;
  } catch (const YAML::Exception& e) {
    return invalidArgument(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

}  // namespace flatland::sensors
