// The disparity search of StereoConfig::coarse_range: a match at a quarter of the resolution
// says, for each band of image rows, which disparities occur there, so that SGBM at full
// resolution searches those (widened by a margin) instead of the whole range. Far rows of a
// street need a few dozen disparities, near ones other few dozen; a scene in front of the
// camera rarely needs the whole range anywhere.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "stereo/stereo_config.h"

namespace flatland::stereo::internal {

struct DisparityBand {
  int row_begin = 0, row_end = 0;  // [begin, end) of the matched image
  int min_disparity = 0;
  int num_disparities = 0;  // a multiple of 16
};

// The rows of context matched on each side of a band of `band_rows` rows, as OpenCV's own
// parallel stripes have: the block and the vertical aggregation reach across the band's edge.
int contextRows(int band_rows, const StereoConfig& config);

// Bands covering all rows of the pair (in the matched images' pixels), each with the range it
// needs within [min_disparity, min_disparity + num_disparities); one band with that whole
// range where the coarse match finds too little to go by.
std::vector<DisparityBand> disparityBands(const cv::Mat& left, const cv::Mat& right,
                                          int min_disparity, int num_disparities,
                                          const StereoConfig& config);

}  // namespace flatland::stereo::internal
