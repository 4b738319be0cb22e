#include "stereo/internal/disparity_bands.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

namespace flatland::stereo::internal {
namespace {

constexpr uint32_t kSeed = 20261225;

// A textured pair whose upper half is a far wall at `far_px` of disparity and whose lower half
// is near, at `near_px` (a point at left x is at right x - d).
std::pair<cv::Mat, cv::Mat> twoDepthPair(int far_px, int near_px) {
  std::printf("seed %u\n", kSeed);
  std::mt19937 rng(kSeed);
  std::uniform_int_distribution<int> grey(0, 255);
  constexpr int kWidth = 640, kHeight = 480;
  cv::Mat texture(kHeight, kWidth + 2 * near_px, CV_8UC1);
  for (int y = 0; y < texture.rows; ++y)
    for (int x = 0; x < texture.cols; ++x) texture.at<uint8_t>(y, x) = grey(rng);
  cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0);
  cv::Mat left(kHeight, kWidth, CV_8UC1), right(kHeight, kWidth, CV_8UC1);
  for (int y = 0; y < kHeight; ++y) {
    const int d = y < kHeight / 2 ? far_px : near_px;
    for (int x = 0; x < kWidth; ++x) {
      left.at<uint8_t>(y, x) = texture.at<uint8_t>(y, x + near_px);
      right.at<uint8_t>(y, x) = texture.at<uint8_t>(y, x + near_px + d);
    }
  }
  return {left, right};
}

bool covers(const DisparityBand& band, int disparity_px) {
  return band.min_disparity <= disparity_px &&
         disparity_px < band.min_disparity + band.num_disparities;
}

// The far rows search a few dozen disparities around theirs, the near rows around theirs,
// and every row is in a band that covers its own.
TEST(DisparityBandsTest, FarAndNearRowsSearchTheirOwnRanges) {
  const auto [left, right] = twoDepthPair(12, 90);
  const std::vector<DisparityBand> bands = disparityBands(left, right, 0, 128, StereoConfig{});
  ASSERT_GE(bands.size(), 2u);
  EXPECT_EQ(bands.front().row_begin, 0);
  EXPECT_EQ(bands.back().row_end, left.rows);
  for (size_t b = 0; b < bands.size(); ++b) {
    const DisparityBand& band = bands[b];
    std::printf("rows %d-%d: disparities %d + %d\n", band.row_begin, band.row_end,
                band.min_disparity, band.num_disparities);
    if (b > 0) {
      EXPECT_EQ(band.row_begin, bands[b - 1].row_end);
    }
    EXPECT_EQ(band.num_disparities % 16, 0);
    EXPECT_LE(band.min_disparity + band.num_disparities, 128);
    if (band.row_begin < left.rows / 2) {
      EXPECT_TRUE(covers(band, 12));
    }
    if (band.row_end > left.rows / 2) {
      EXPECT_TRUE(covers(band, 90));
    }
  }
  EXPECT_LE(bands.front().num_disparities, 32);
  EXPECT_LE(bands.back().num_disparities, 32);
}

// A pair with nothing to match (a blank wall) gives the coarse match nothing to go by: one
// band with the whole range.
TEST(DisparityBandsTest, ABlankPairSearchesTheWholeRange) {
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  const std::vector<DisparityBand> bands = disparityBands(blank, blank, 16, 96, StereoConfig{});
  ASSERT_EQ(bands.size(), 1u);
  EXPECT_EQ(bands[0].row_begin, 0);
  EXPECT_EQ(bands[0].row_end, 480);
  EXPECT_EQ(bands[0].min_disparity, 16);
  EXPECT_EQ(bands[0].num_disparities, 96);
}

}  // namespace
}  // namespace flatland::stereo::internal
