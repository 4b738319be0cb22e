// Stereo calibration from OpenCV's 13 chessboard pairs (640x480, 9x6 inner corners):
// calibrated on nine pairs, the rectification is checked on the four it never saw (the
// board's corners on the same row in both images); the file round-trips and bad files are
// refused naming what is wrong; flatland-calibrate writes it.
#include "sensors/stereo_calibration.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "run_binary.h"
#include "sensors/image_codec.h"
#include "sensors/stereo_rectifier.h"
#include "test_data.h"

namespace flatland::sensors {
namespace {

namespace fs = std::filesystem;
using testing::dataPath;

constexpr const char* kSamples = "stereo/opencv-samples";
const std::vector<int> kCalibrationPairs = {1, 2, 3, 4, 5, 6, 7, 8, 9}, kHeldOut = {11, 12, 13, 14};

GrayImage load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  auto image = decodeGray(bytes, path);
  EXPECT_TRUE(image.ok()) << image.status();
  return image.ok() ? std::move(*image) : GrayImage();
}

std::pair<GrayImage, GrayImage> pair(int k) {
  char left[32], right[32];
  std::snprintf(left, sizeof left, "/left%02d.jpg", k);
  std::snprintf(right, sizeof right, "/right%02d.jpg", k);
  return {load(dataPath(kSamples) + left), load(dataPath(kSamples) + right)};
}

std::vector<cv::Point2f> corners(const GrayImage& image) {
  std::vector<cv::Point2f> found;
  const cv::Mat mat(image.height(), image.width(), CV_8UC1, const_cast<uint8_t*>(image.data()));
  if (cv::findChessboardCorners(mat, cv::Size(9, 6), found))
    cv::cornerSubPix(mat, found, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
  return found;
}

TEST(StereoCalibrationTest, RectifiedPairsItNeverSawHaveTheBoardOnTheSameRows) {
  FLATLAND_REQUIRE_DATA();
  std::vector<std::pair<GrayImage, GrayImage>> pairs;
  for (int k : kCalibrationPairs) pairs.push_back(pair(k));
  std::vector<int> skipped;
  auto calibration = calibrateStereo(pairs, Chessboard{9, 6, 0.025}, &skipped);
  ASSERT_TRUE(calibration.ok()) << calibration.status();
  std::printf("%d pairs, rms %.3f px, fx %.1f / %.1f px, baseline %.4f m\n",
              calibration->pairs_used, calibration->rms_reprojection_px, calibration->left.fx,
              calibration->right.fx, calibration->t_R_L_m.norm());
  EXPECT_EQ(calibration->pairs_used, 9);
  EXPECT_TRUE(skipped.empty());
  EXPECT_LT(calibration->rms_reprojection_px, 0.6);
  // OpenCV's own stereo_calib sample found fx = 534.8 px for these cameras.
  EXPECT_NEAR(calibration->left.fx, 534.8, 0.02 * 534.8);
  EXPECT_NEAR(calibration->t_R_L_m.x(), -3.34 * 0.025, 0.05 * 3.34 * 0.025);  // left of right

  const StereoRectifier rectifier(*calibration);
  double worst_px = 0, sum_px = 0;
  int count = 0;
  for (int k : kHeldOut) {
    auto [left, right] = pair(k);
    rectifier.apply(left, right);
    const auto l = corners(left), r = corners(right);
    ASSERT_EQ(l.size(), 54u) << "held-out pair " << k << ": no board in the rectified left";
    ASSERT_EQ(r.size(), 54u) << "held-out pair " << k << ": no board in the rectified right";
    for (size_t i = 0; i < l.size(); ++i) {
      const double dy = std::abs(l[i].y - r[i].y);
      worst_px = std::max(worst_px, dy);
      sum_px += dy;
      ++count;
      EXPECT_GT(l[i].x - r[i].x, 0) << "a negative disparity in pair " << k;
    }
  }
  std::printf("held-out pairs: row error mean %.3f px, worst %.3f px\n", sum_px / count, worst_px);
  EXPECT_LT(sum_px / count, 0.3);
  EXPECT_LT(worst_px, 1.0);
}

TEST(StereoCalibrationTest, TheFileRoundTripsAndBadFilesAreNamed) {
  StereoCalibration c;
  c.left = {640, 480, 530, 531, 320, 240, {-0.2, 0.05, 0.001, -0.001, 0.01}};
  c.right = {640, 480, 532, 533, 322, 238, {-0.21, 0.06, 0, 0}};
  c.R_R_L = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.t_R_L_m = {-0.12, 0.001, 0.0005};
  c.rms_reprojection_px = 0.31;
  c.pairs_used = 12;
  const fs::path dir = testing::scratchDir("stereo_calibration");
  const std::string path = (dir / "stereo.yaml").string();
  ASSERT_TRUE(writeStereoCalibration(c, path).ok());
  auto read = readStereoCalibration(path);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(read->left.distortion, c.left.distortion);
  EXPECT_EQ(read->right.distortion, c.right.distortion);
  EXPECT_NEAR(read->left.fx, 530, 1e-9);
  EXPECT_NEAR(read->right.cy, 238, 1e-9);
  EXPECT_TRUE(read->R_R_L.isApprox(c.R_R_L, 1e-11));
  EXPECT_TRUE(read->t_R_L_m.isApprox(c.t_R_L_m, 1e-11));
  EXPECT_EQ(read->pairs_used, 12);

  const auto refused = [&](const std::string& text) {
    std::ofstream(dir / "bad.yaml") << text;
    auto bad = readStereoCalibration((dir / "bad.yaml").string());
    EXPECT_FALSE(bad.ok()) << text;
    return bad.ok() ? std::string() : bad.status().message();
  };
  std::ifstream in(path);
  const std::string good((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(refused(good + "baseline: 0.12\n").find("unknown key 'baseline'"), std::string::npos);
  std::string no_rotation = good;
  no_rotation.replace(no_rotation.find("R_R_L: ["), 8, "R_R_L: [2, ");
  EXPECT_NE(refused(no_rotation).find("R_R_L"), std::string::npos);
  EXPECT_NE(refused(good.substr(0, good.find("rms_reprojection_px"))).find("missing"),
            std::string::npos);
  EXPECT_EQ(readStereoCalibration((dir / "none.yaml").string()).status().code(),
            StatusCode::kNotFound);
}

TEST(StereoCalibrationTest, TheCommandLineWritesTheFileAndSaysWhatItFound) {
  FLATLAND_REQUIRE_DATA();
  const fs::path dir = testing::scratchDir("flatland_calibrate");
  const std::string samples = dataPath(kSamples);
  const auto run = testing::runBinary(
      "flatland-calibrate", "stereo --left '" + samples + "/left*.jpg' --right '" + samples +
                                "/right*.jpg' --board 9x6 --square 0.025 -o " +
                                (dir / "stereo.yaml").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto summary = nlohmann::json::parse(run.output);
  EXPECT_EQ(summary["pairs_used"], 13);
  EXPECT_LT(summary["rms_reprojection_px"].get<double>(), 0.6);
  EXPECT_TRUE(readStereoCalibration((dir / "stereo.yaml").string()).ok());
  // Patterns that match unequal counts, and a board it cannot see, are named.
  const auto unequal = testing::runBinary(
      "flatland-calibrate", "stereo --left '" + samples + "/left0*.jpg' --right '" + samples +
                                "/right*.jpg' -o " + (dir / "x.yaml").string());
  EXPECT_EQ(unequal.exit_code, 1);
  EXPECT_NE(unequal.output.find("--left matches 9 files and --right 13"), std::string::npos)
      << unequal.output;
  const auto wrong_board = testing::runBinary(
      "flatland-calibrate", "stereo --left '" + samples + "/left*.jpg' --right '" + samples +
                                "/right*.jpg' --board 7x5 -o " + (dir / "x.yaml").string());
  EXPECT_EQ(wrong_board.exit_code, 1);
  EXPECT_NE(wrong_board.output.find("7x5 board was found in both images of 0 pairs"),
            std::string::npos)
      << wrong_board.output;
}

}  // namespace
}  // namespace flatland::sensors
