#include "sensors/internal/mat_images.h"

#include <limits>
#include <opencv2/imgproc.hpp>

namespace flatland::sensors::internal {

GrayImage grayFromMat(const cv::Mat& mat) {
  GrayImage image(mat.cols, mat.rows);
  cv::Mat wrapped(mat.rows, mat.cols, CV_8UC1, image.data());
  mat.copyTo(wrapped);  // same size and type: copies into our buffer
  return image;
}

ColorImage colorFromBgr(const cv::Mat& mat) {
  ColorImage image(mat.cols, mat.rows);
  cv::cvtColor(mat, cv::Mat(mat.rows, mat.cols, CV_8UC3, image.data()), cv::COLOR_BGR2RGB);
  return image;
}

StatusOr<DepthImage> depthFromMat(const cv::Mat& mat, double units_per_metre,
                                  const std::string& what) {
  if (mat.type() != CV_16UC1) {
    return invalidArgument(what + ": depth image must be 16-bit single channel");
  }
  DepthImage depth(mat.cols, mat.rows);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < mat.rows; ++y) {
    const uint16_t* row = mat.ptr<uint16_t>(y);
    for (int x = 0; x < mat.cols; ++x) {
      depth.at(x, y) = row[x] == 0 ? nan : static_cast<float>(row[x] / units_per_metre);
    }
  }
  return depth;
}

}  // namespace flatland::sensors::internal
