// OpenCV matrices to the project's images, shared by the file readers (dataset_io.h) and the
// in-memory codecs (image_codec.h).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/image.h"
#include "core/status.h"

namespace flatland::sensors::internal {

// An 8-bit single-channel matrix.
GrayImage grayFromMat(const cv::Mat& mat);
// An 8-bit BGR matrix (as OpenCV decodes colour).
ColorImage colorFromBgr(const cv::Mat& mat);
// A 16-bit single-channel matrix to metres: value / `units_per_metre`; 0 = no measurement
// (NaN). InvalidArgument naming `what` for another type.
StatusOr<DepthImage> depthFromMat(const cv::Mat& mat, double units_per_metre,
                                  const std::string& what);

}  // namespace flatland::sensors::internal
