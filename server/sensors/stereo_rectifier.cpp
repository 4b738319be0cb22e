#include "sensors/stereo_rectifier.h"

#include <Eigen/Core>  // before opencv2/core/eigen.hpp, which needs it
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <tuple>

namespace flatland::sensors {
namespace {

cv::Mat intrinsicsOf(const PinholeCamera& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

}  // namespace

struct StereoRectifier::Maps {
  cv::Mat left_x, left_y, right_x, right_y;
};

StereoRectifier::StereoRectifier(const StereoCalibration& calibration) {
  const PinholeCamera& left = calibration.left;
  const PinholeCamera& right = calibration.right;
  const cv::Size size(left.width, left.height);
  cv::Mat R, T, R_left, R_right, P_left, P_right, Q;
  cv::eigen2cv(calibration.R_R_L, R);
  cv::eigen2cv(calibration.t_R_L_m, T);
  const cv::Mat D_left(left.distortion), D_right(right.distortion);
  cv::stereoRectify(intrinsicsOf(left), D_left, intrinsicsOf(right), D_right, size, R, T, R_left,
                    R_right, P_left, P_right, Q, cv::CALIB_ZERO_DISPARITY, 0);
  auto maps = std::make_shared<Maps>();
  cv::initUndistortRectifyMap(intrinsicsOf(left), D_left, R_left, P_left, size, CV_32FC1,
                              maps->left_x, maps->left_y);
  cv::initUndistortRectifyMap(intrinsicsOf(right), D_right, R_right, P_right, size, CV_32FC1,
                              maps->right_x, maps->right_y);
  maps_ = std::move(maps);
  camera_ = {size.width,
             size.height,
             P_left.at<double>(0, 0),
             P_left.at<double>(1, 1),
             P_left.at<double>(0, 2),
             P_left.at<double>(1, 2),
             {}};
  baseline_m_ = -P_right.at<double>(0, 3) / P_right.at<double>(0, 0);
  // R_left turns the raw left camera into the rectified one: p_R = R_left p_L.
  Eigen::Matrix3d R_R_L;
  cv::cv2eigen(R_left, R_R_L);
  T_L_R_ = Pose(Eigen::Matrix3d(R_R_L.transpose()), Eigen::Vector3d::Zero());
}

void StereoRectifier::apply(GrayImage& left, GrayImage& right) const {
  for (auto [image, map_x, map_y] : {std::tuple{&left, &maps_->left_x, &maps_->left_y},
                                     std::tuple{&right, &maps_->right_x, &maps_->right_y}}) {
    GrayImage out(image->width(), image->height());
    cv::remap(cv::Mat(image->height(), image->width(), CV_8UC1, image->data()),
              cv::Mat(out.height(), out.width(), CV_8UC1, out.data()), *map_x, *map_y,
              cv::INTER_LINEAR);
    *image = std::move(out);
  }
}

}  // namespace flatland::sensors
