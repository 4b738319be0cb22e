#include "stereo/internal/disparity_bands.h"

#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace flatland::stereo::internal {
namespace {

// The coarse match: a quarter of the matched resolution, block 3 with OpenCV's recommended
// smoothness, its speckle window scaled to the smaller image.
constexpr int kCoarseFactor = 4;
constexpr int kCoarseBlock = 3;
// A band's range comes from its own rows only where the coarse match found a disparity for
// this share of them; otherwise the band searches the whole range.
constexpr double kMinValidFraction = 0.05;
// Bands of at least this many matched rows (fewer, taller bands in a small image).
constexpr int kMinBandRows = 64;

int roundUpTo16(int n) { return (n + 15) / 16 * 16; }

// The search over [from, to) within [lo, hi), its count rounded up to 16: a range rounded up
// past the top slides down to end there, never below the bottom.
DisparityBand searchBetween(int from, int to, int lo, int hi) {
  const int count = std::min(roundUpTo16(hi - lo), roundUpTo16(to - from));
  return {0, 0, std::max(lo, std::min(from, hi - count)), count};
}

// Clusters of coarse matches apart from the rest by this many empty disparities (8 full-size
// pixels) may be mismatches.
constexpr int kGapBins = 2;

// The first bin from `end` (stepping by `step`, +1 or -1) past the clusters at that end of
// the histogram that are apart from the rest and hold at most `outliers` matches each.
int trimmedEnd(const std::vector<int64_t>& histogram, int end, int step, int64_t outliers) {
  const int size = static_cast<int>(histogram.size());
  auto inside = [size](int k) { return k >= 0 && k < size; };
  while (true) {
    while (inside(end) && histogram[end] == 0) end += step;
    int64_t cluster = 0;
    int k = end, empty = 0;
    for (; inside(k) && empty < kGapBins; k += step) {
      empty = histogram[k] > 0 ? 0 : empty + 1;
      cluster += histogram[k];
    }
    if (!inside(k) || cluster > outliers) return end;
    end = k;
  }
}

// The disparities of one band's coarse histogram, but for clusters apart from the rest that
// hold at most `outlier_fraction` of its matches, in matched pixels, widened by `margin` and
// clamped to [lo, hi); all of [lo, hi) when the band has too few matches.
DisparityBand bandRange(const std::vector<int64_t>& histogram, int64_t rows_px, int min_small,
                        int lo, int hi, int margin, double outlier_fraction) {
  int64_t valid = 0;
  for (const int64_t n : histogram) valid += n;
  if (valid < kMinValidFraction * rows_px) return searchBetween(lo, hi, lo, hi);
  const auto outliers = static_cast<int64_t>(outlier_fraction * valid);
  const int first = trimmedEnd(histogram, 0, 1, outliers);
  const int last = trimmedEnd(histogram, static_cast<int>(histogram.size()) - 1, -1, outliers);
  return searchBetween(std::max(lo, (min_small + first) * kCoarseFactor - margin),
                       std::min(hi, (min_small + last + 1) * kCoarseFactor + margin), lo, hi);
}

}  // namespace

int contextRows(int band_rows, const StereoConfig& config) {
  return config.block_size / 2 + 1 + (band_rows + 9) / 10;
}

std::vector<DisparityBand> disparityBands(const cv::Mat& left, const cv::Mat& right,
                                          int min_disparity, int num_disparities,
                                          const StereoConfig& config) {
  const int max_disparity = min_disparity + num_disparities;
  const std::vector<DisparityBand> whole = {{0, left.rows, min_disparity, num_disparities}};
  const int min_small = min_disparity / kCoarseFactor;
  const int count_small =
      roundUpTo16((max_disparity + kCoarseFactor - 1) / kCoarseFactor - min_small);
  const cv::Size small(left.cols / kCoarseFactor, left.rows / kCoarseFactor);
  if (small.width <= min_small + count_small + kCoarseBlock || small.height < kCoarseBlock)
    return whole;
  cv::Mat l_small, r_small, fixed;
  cv::resize(left, l_small, small, 0, 0, cv::INTER_AREA);
  cv::resize(right, r_small, small, 0, 0, cv::INTER_AREA);
  constexpr int kArea = kCoarseBlock * kCoarseBlock;
  const auto sgbm =
      cv::StereoSGBM::create(min_small, count_small, kCoarseBlock, 8 * kArea, 32 * kArea,
                             config.disp12_max_diff, config.pre_filter_cap, config.uniqueness_ratio,
                             config.speckle_window_size / (kCoarseFactor * kCoarseFactor),
                             config.speckle_range, cv::StereoSGBM::MODE_SGBM_3WAY);
  sgbm->compute(l_small, r_small, fixed);

  const int band_count = std::max(1, std::min(config.coarse_range_bands, left.rows / kMinBandRows));
  const int margin = config.coarse_range_margin_px / config.downsample;
  std::vector<DisparityBand> bands;
  for (int b = 0; b < band_count; ++b) {
    const int row_begin = b * left.rows / band_count, row_end = (b + 1) * left.rows / band_count;
    std::vector<int64_t> histogram(count_small, 0);
    const int small_end = std::min(fixed.rows, (row_end + kCoarseFactor - 1) / kCoarseFactor);
    for (int y = row_begin / kCoarseFactor; y < small_end; ++y) {
      const int16_t* row = fixed.ptr<int16_t>(y);
      for (int x = 0; x < fixed.cols; ++x) {
        const int bin = row[x] / 16 - min_small;
        if (row[x] > 0 && bin >= 0 && bin < count_small) ++histogram[bin];
      }
    }
    DisparityBand band = bandRange(
        histogram, static_cast<int64_t>(small_end - row_begin / kCoarseFactor) * fixed.cols,
        min_small, min_disparity, max_disparity, margin, config.coarse_range_outlier_fraction);
    band.row_begin = row_begin, band.row_end = row_end;
    // A band joins the previous one where one match of both, over the union of their ranges,
    // costs no more than two with the context rows between them.
    if (!bands.empty()) {
      DisparityBand& previous = bands.back();
      const int lo = std::min(previous.min_disparity, band.min_disparity);
      const int hi = std::max(previous.min_disparity + previous.num_disparities,
                              band.min_disparity + band.num_disparities);
      const int64_t previous_rows = previous.row_end - previous.row_begin,
                    rows = row_end - row_begin;
      const int64_t joined = (previous_rows + rows) * roundUpTo16(hi - lo);
      const int64_t apart =
          (previous_rows + contextRows(previous_rows, config)) * previous.num_disparities +
          (rows + contextRows(rows, config)) * band.num_disparities;
      if (joined <= apart) {
        const DisparityBand joined_search = searchBetween(lo, hi, min_disparity, max_disparity);
        previous.row_end = row_end;
        previous.min_disparity = joined_search.min_disparity;
        previous.num_disparities = joined_search.num_disparities;
        continue;
      }
    }
    bands.push_back(band);
  }
  return bands;
}

}  // namespace flatland::stereo::internal
