#include "stereo/stereo_config.h"

#include "core/config.h"

namespace flatland::stereo {

using namespace config;  // NOLINT: the require* checks

Status StereoConfig::validate() const {
  if (num_disparities <= 0 || num_disparities % 16 != 0) {
    return fieldError("num_disparities",
                      "must be a positive multiple of 16, got " + std::to_string(num_disparities));
  }
  if (block_size < 1 || block_size % 2 == 0) {
    return fieldError("block_size", "must be odd and >= 1, got " + std::to_string(block_size));
  }
  if (p2 != 0 && p2 <= p1) return fieldError("p2", "must be greater than p1 (or 0 for auto)");
  if (downsample != 1 && downsample != 2 && downsample != 4)
    return fieldError("downsample", "must be 1, 2 or 4, got " + std::to_string(downsample));
  if (num_disparities % (16 * downsample) != 0 || min_disparity % downsample != 0)
    return fieldError("num_disparities",
                      "with downsample " + std::to_string(downsample) +
                          " it must be a multiple of " + std::to_string(16 * downsample) +
                          " (and min_disparity of " + std::to_string(downsample) + ")");
  return firstError(
      {requireOneOf("algorithm", algorithm, {"sgbm", "sgbm_3way", "hh", "bm"}),
       requireNonNegative("p1", p1), requireInRange("uniqueness_ratio", uniqueness_ratio, 0, 100),
       requireNonNegative("speckle_window_size", speckle_window_size),
       requireNonNegative("speckle_range", speckle_range),
       requirePositive("max_depth_m", max_depth_m),
       requireInRange("coarse_range_bands", coarse_range_bands, 1, 64),
       requireNonNegative("coarse_range_margin_px", coarse_range_margin_px),
       requireInRange("coarse_range_outlier_fraction", coarse_range_outlier_fraction, 0.0, 0.5)});
}

}  // namespace flatland::stereo
