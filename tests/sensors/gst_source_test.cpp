// gst:PIPELINE against the folder replay of the same frames: EuRoC's 40 raw stereo pairs
// made into a side-by-side MJPEG video, read back through GStreamer (filesrc ! decodebin) and
// rectified with the pair's calibration file, give the euroc: replay's rectified pairs.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "sensors/frame_source.h"
#include "sensors/image_codec.h"
#include "sensors/internal/adapters.h"
#include "test_data.h"

namespace flatland::sensors {
namespace {

namespace fs = std::filesystem;
using testing::dataPath;

constexpr const char* kEuroc = "stereo-imu/euroc-v1-01-micro";

std::vector<fs::path> imagesIn(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

cv::Mat readGray(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  auto image = decodeGray(bytes, path.string());
  EXPECT_TRUE(image.ok()) << image.status();
  return cv::Mat(image->height(), image->width(), CV_8UC1, image->data()).clone();
}

// EuRoC's raw pairs side by side in an MJPEG video (OpenCV's own writer, best quality).
fs::path sideBySideVideo(const fs::path& dir) {
  const fs::path mav = fs::path(dataPath(kEuroc)) / "mav0";
  const auto lefts = imagesIn(mav / "cam0/data"), rights = imagesIn(mav / "cam1/data");
  EXPECT_EQ(lefts.size(), rights.size());
  const fs::path video = dir / "euroc_side_by_side.avi";
  cv::VideoWriter writer(video.string(), cv::CAP_OPENCV_MJPEG,
                         cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 20, cv::Size(1504, 480),
                         {cv::VIDEOWRITER_PROP_QUALITY, 100});
  EXPECT_TRUE(writer.isOpened());
  for (size_t i = 0; i < lefts.size(); ++i) {
    cv::Mat pair, color;
    cv::hconcat(readGray(lefts[i]), readGray(rights[i]), pair);
    cv::cvtColor(pair, color, cv::COLOR_GRAY2BGR);
    writer.write(color);
  }
  return video;
}

double meanAbsoluteDifference(const GrayImage& a, const GrayImage& b) {
  double sum = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) sum += std::abs(int(a.at(x, y)) - int(b.at(x, y)));
  return sum / (a.width() * a.height());
}

TEST(GstSourceTest, ASideBySideVideoOfRawPairsReplaysAsTheFolderOfThemDoes) {
  FLATLAND_REQUIRE_DATA();
  const fs::path dir = testing::scratchDir("gst_source");
  const fs::path video = sideBySideVideo(dir);
  const std::string calibration = (dir / "euroc.yaml").string();
  auto euroc_calibration = internal::readEurocStereoCalibration(dataPath(kEuroc));
  ASSERT_TRUE(euroc_calibration.ok()) << euroc_calibration.status();
  ASSERT_TRUE(writeStereoCalibration(*euroc_calibration, calibration).ok());

  SourceConfig gst_config;
  gst_config.uri = "gst:filesrc location=" + video.string() + " ! decodebin";
  gst_config.stereo_calibration = calibration;
  auto gst = openSource(gst_config, SyntheticNoiseConfig{});
  ASSERT_TRUE(gst.ok()) << gst.status();
  SourceConfig folder_config;
  folder_config.uri = "euroc:" + dataPath(kEuroc);
  auto folder = openSource(folder_config, SyntheticNoiseConfig{});
  ASSERT_TRUE(folder.ok()) << folder.status();
  const SourceInfo &streamed = (*gst)->info(), &replayed = (*folder)->info();
  EXPECT_NEAR(streamed.camera.fx, replayed.camera.fx, 1e-6);
  EXPECT_NEAR(streamed.camera.cx, replayed.camera.cx, 1e-6);
  EXPECT_NEAR(*streamed.baseline_m, *replayed.baseline_m, 1e-9);
  EXPECT_NEAR(streamed.nominal_rate_hz, 20, 1e-6);

  Frame a, b;
  int frames = 0;
  double worst = 0, last_t = -1;
  while ((*gst)->next(a).value()) {
    ASSERT_TRUE((*folder)->next(b).value()) << "the video has more frames than the folder";
    worst = std::max({worst, meanAbsoluteDifference(a.gray, b.gray),
                      meanAbsoluteDifference(a.right_gray, b.right_gray)});
    EXPECT_GT(a.timestamp_s, last_t);
    last_t = a.timestamp_s;
    ++frames;
  }
  std::printf("%d frames, rectified images within %.2f grey levels (mean) of the folder's\n",
              frames, worst);
  EXPECT_EQ(frames, 40);
  EXPECT_FALSE((*folder)->next(b).value()) << "the folder has more frames than the video";
  EXPECT_LT(worst, 1.5);  // the video's JPEG coding at quality 100
}

TEST(GstSourceTest, AMissingCalibrationAWrongSizeAndABadPipelineAreNamed) {
  FLATLAND_REQUIRE_DATA();
  const fs::path dir = testing::scratchDir("gst_source_errors");
  const fs::path video = sideBySideVideo(dir);
  SourceConfig config;
  config.uri = "gst:filesrc location=" + video.string() + " ! decodebin";
  auto uncalibrated = openSource(config, SyntheticNoiseConfig{});
  ASSERT_FALSE(uncalibrated.ok());
  EXPECT_NE(uncalibrated.status().message().find("source.stereo_calibration"), std::string::npos);

  StereoCalibration vga;  // a calibration for another camera's 640x480 pairs
  vga.left = vga.right = {640, 480, 500, 500, 320, 240, {0, 0, 0, 0}};
  vga.t_R_L_m = {-0.1, 0, 0};
  config.stereo_calibration = (dir / "vga.yaml").string();
  ASSERT_TRUE(writeStereoCalibration(vga, config.stereo_calibration).ok());
  auto mismatched = openSource(config, SyntheticNoiseConfig{});
  ASSERT_TRUE(mismatched.ok()) << mismatched.status();
  Frame frame;
  auto first = (*mismatched)->next(frame);
  ASSERT_FALSE(first.ok());
  EXPECT_NE(first.status().message().find("1504x480; the calibration is for 640x480 pairs"),
            std::string::npos)
      << first.status();

  config.uri = "gst:nosuchelement ! decodebin";
  auto bad = openSource(config, SyntheticNoiseConfig{});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("GStreamer could not open 'nosuchelement"),
            std::string::npos)
      << bad.status();
}

}  // namespace
}  // namespace flatland::sensors
