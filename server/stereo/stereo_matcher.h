// Dense disparity from a rectified grey stereo pair (OpenCV StereoSGBM / StereoBM behind
// this interface), with left-right consistency, speckle filtering and optional hole filling,
// and the conversions disparity -> depth -> organized point cloud in the camera frame C.
#pragma once

#include <memory>

#include "core/image.h"
#include "core/status.h"
#include "sensors/camera.h"
#include "sensors/frame.h"
#include "stereo/stereo_config.h"

namespace flatland::stereo {

using DisparityImage = Image<float>;  // pixels, NaN = no estimate

// Not thread-safe: OpenCV's matcher inside keeps its buffers and its range between calls.
class StereoMatcher {
 public:
  // The config must be valid (StereoConfig::validate).
  explicit StereoMatcher(const StereoConfig& config);
  ~StereoMatcher();
  StereoMatcher(StereoMatcher&&) noexcept;
  StereoMatcher& operator=(StereoMatcher&&) noexcept;

  // Left-image disparity. Fails with InvalidArgument when the images are empty or differ in
  // size, or are narrower than the disparity range.
  StatusOr<DisparityImage> compute(const GrayImage& left, const GrayImage& right) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Fills invalid disparities along each row with the smaller (farther, background) of the
// nearest valid neighbours left and right: occlusions belong to the background.
void fillHoles(DisparityImage& disparity);

// depth = f * baseline / (disparity + offset); NaN where the disparity is invalid, the
// depth is non-positive or farther than max_depth_m.
DepthImage disparityToDepth(const DisparityImage& disparity, double fx, double baseline_m,
                            double offset_px, double max_depth_m);

// Organized cloud in C (one point per pixel, NaN where depth is invalid), coloured when
// `color` matches the depth size.
sensors::PointCloud depthToCloud(const DepthImage& depth, const sensors::PinholeCamera& camera,
                                 const ColorImage& color = {});

// Share of the pixels with known truth whose estimate is missing or off by more than
// `threshold_px` (Middlebury's bad-2.0 for threshold 2), and the share of them estimated.
struct DisparityError {
  double bad_fraction = 0;
  double density = 0;
  int64_t evaluated_pixels = 0;
};
DisparityError evaluateDisparity(const DisparityImage& estimate, const Image<float>& truth,
                                 double threshold_px);

}  // namespace flatland::stereo
