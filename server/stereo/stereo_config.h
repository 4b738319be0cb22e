// Configuration of stereo matching (OpenCV StereoSGBM / StereoBM) and disparity to depth.
#pragma once

#include <string>

#include "core/status.h"

namespace flatland::stereo {

struct StereoConfig {
  std::string algorithm = "sgbm_3way";  // sgbm | sgbm_3way | hh | bm
  int min_disparity = 0;
  int num_disparities = 128;  // multiple of 16
  int block_size = 5;         // odd
  int p1 = 0;                 // 0: 8 * block_size^2 (OpenCV's recommendation)
  int p2 = 0;                 // 0: 32 * block_size^2
  int disp12_max_diff = 1;
  int pre_filter_cap = 63;
  int uniqueness_ratio = 10;
  int speckle_window_size = 100;
  int speckle_range = 2;
  double max_depth_m = 30.0;
  bool fill_holes = true;  // occluded / rejected pixels take the background neighbour
  // Matches at 1/downsample of the resolution (1, 2 or 4; the disparity range shrinks alike)
  // and scales the disparity back to full size: about downsample^3 times less work, for
  // depth steps downsample times coarser.
  int downsample = 1;
  // Searches, in each of up to coarse_range_bands bands of rows, only the disparities that a
  // match at a quarter of the resolution finds there, widened by the margin (full-size
  // pixels), leaving out clusters of its matches apart from the rest that hold at most the
  // outlier fraction of the band's (its mismatches): for most scenes a fraction of the range,
  // and fewer far mismatches.
  bool coarse_range = true;
  int coarse_range_bands = 4;
  int coarse_range_margin_px = 8;
  double coarse_range_outlier_fraction = 0.005;

  template <typename F>
  void fields(F& f) {
    f("algorithm", algorithm);
    f("min_disparity", min_disparity);
    f("num_disparities", num_disparities);
    f("block_size", block_size);
    f("p1", p1);
    f("p2", p2);
    f("disp12_max_diff", disp12_max_diff);
    f("pre_filter_cap", pre_filter_cap);
    f("uniqueness_ratio", uniqueness_ratio);
    f("speckle_window_size", speckle_window_size);
    f("speckle_range", speckle_range);
    f("max_depth_m", max_depth_m);
    f("fill_holes", fill_holes);
    f("downsample", downsample);
    f("coarse_range", coarse_range);
    f("coarse_range_bands", coarse_range_bands);
    f("coarse_range_margin_px", coarse_range_margin_px);
    f("coarse_range_outlier_fraction", coarse_range_outlier_fraction);
  }
  Status validate() const;
};

}  // namespace flatland::stereo
