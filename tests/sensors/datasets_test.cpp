// Reads every dataset in ../shared/data through the real adapters.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "sensors/frame_source.h"
#include "test_data.h"

namespace flatland::sensors {
namespace {

namespace fs = std::filesystem;
using flatland::testing::dataPath;

StatusOr<std::unique_ptr<FrameSource>> open(const std::string& uri, int64_t max_frames = 0) {
  SourceConfig config;
  config.uri = uri;
  config.max_frames = max_frames;
  return openSource(config, SyntheticNoiseConfig{});
}

int64_t countFrames(FrameSource& source) {
  Frame frame;
  int64_t n = 0;
  while (true) {
    auto got = source.next(frame);
    EXPECT_TRUE(got.ok()) << got.status();
    if (!got.ok() || !*got) break;
    ++n;
  }
  return n;
}

using flatland::testing::scratchDir;

TEST(SevenScenesTest, ReadsTheDevClip) {
  FLATLAND_REQUIRE_DATA();
  const std::string dir = dataPath("rgbd/7scenes-redkitchen-dev");
  auto source = open("7scenes:" + dir);
  ASSERT_TRUE(source.ok()) << source.status();
  const SourceInfo& info = (*source)->info();
  EXPECT_EQ(info.frame_count.value(), 500);
  EXPECT_DOUBLE_EQ(info.camera.fx, 585);
  EXPECT_DOUBLE_EQ(info.camera.cx, 320);
  ASSERT_TRUE(info.gravity_W);
  EXPECT_NEAR(info.gravity_W->y(), 0.904, 1e-3);

  Frame frame;
  ASSERT_TRUE((*source)->next(frame).value());
  ASSERT_TRUE(frame.T_W_C_true);
  EXPECT_NEAR(frame.T_W_C_true->translation().x(), -0.34045634, 1e-6);  // frame-000000.pose.txt
  EXPECT_NEAR(frame.T_W_C_true->translation().z(), 0.29656917, 1e-6);
  EXPECT_EQ(frame.color.width(), 640);
  EXPECT_EQ(frame.gray.height(), 480);
  // Depth scale: millimetres.
  const cv::Mat raw = cv::imread(dir + "/frame-000000.depth.png", cv::IMREAD_ANYDEPTH);
  int compared = 0;
  for (int y = 0; y < 480; y += 37) {
    for (int x = 0; x < 640; x += 41) {
      const uint16_t mm = raw.at<uint16_t>(y, x);
      if (mm == 0 || mm == 65535) continue;
      EXPECT_FLOAT_EQ(frame.depth.at(x, y), mm / 1000.0f);
      ++compared;
    }
  }
  EXPECT_GT(compared, 50);
  EXPECT_EQ(countFrames(**source), 499);
}

TEST(SevenScenesTest, MaxFramesAndAnyStartIndex) {
  FLATLAND_REQUIRE_DATA();
  const fs::path dir = scratchDir("7scenes_start");
  const fs::path src = dataPath("rgbd/7scenes-redkitchen-dev");
  for (const char* stem : {"frame-000120", "frame-000121"}) {
    for (const char* ext : {".color.jpg", ".depth.png", ".pose.txt"}) {
      fs::copy_file(src / (std::string(stem) + ext), dir / (std::string(stem) + ext));
    }
  }
  auto source = open("7scenes:" + dir.string());
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_EQ(countFrames(**source), 2);
  auto limited = open("7scenes:" + dataPath("rgbd/7scenes-redkitchen-dev"), 10);
  ASSERT_TRUE(limited.ok());
  EXPECT_EQ(countFrames(**limited), 10);
  fs::remove_all(dir);
}

TEST(SevenScenesTest, BadFilesAreNamed) {
  FLATLAND_REQUIRE_DATA();
  const fs::path dir = scratchDir("7scenes_bad");
  const fs::path src = dataPath("rgbd/7scenes-redkitchen-dev");
  fs::copy_file(src / "frame-000000.color.jpg", dir / "frame-000000.color.jpg");
  fs::copy_file(src / "frame-000000.depth.png", dir / "frame-000000.depth.png");
  std::ofstream(dir / "frame-000000.pose.txt") << "1 0 0 0\n0 1 0 zero\n0 0 1 0\n0 0 0 1\n";
  auto bad_pose = open("7scenes:" + dir.string());
  ASSERT_FALSE(bad_pose.ok());
  EXPECT_NE(
      bad_pose.status().message().find("frame-000000.pose.txt:2: expected a number, got 'zero'"),
      std::string::npos)
      << bad_pose.status().message();

  fs::copy_file(src / "frame-000000.pose.txt", dir / "frame-000000.pose.txt",
                fs::copy_options::overwrite_existing);
  {  // a truncated PNG
    std::ifstream in(src / "frame-000000.depth.png", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir / "frame-000000.depth.png", std::ios::binary) << bytes.substr(0, 300);
  }
  auto truncated = open("7scenes:" + dir.string());
  ASSERT_TRUE(truncated.ok());
  Frame frame;
  const auto got = (*truncated)->next(frame);
  ASSERT_FALSE(got.ok());
  EXPECT_NE(got.status().message().find("frame-000000.depth.png"), std::string::npos);
  EXPECT_FALSE((*truncated)->next(frame).value());  // the source is finished, not crashed
  EXPECT_FALSE(open("7scenes:/nonexistent").ok());
  fs::remove_all(dir);
}

TEST(TumTest, ReadsTumLayoutBuiltFromTheFr1Pairs) {
  FLATLAND_REQUIRE_DATA();
  const fs::path src = dataPath("rgbd/tum-fr1-xyz-pairs");
  const fs::path dir = scratchDir("tum");
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  std::ofstream rgb(dir / "rgb.txt"), depth(dir / "depth.txt"), truth(dir / "groundtruth.txt");
  rgb << "# timestamp filename\n";
  truth << "# timestamp tx ty tz qx qy qz qw\n";
  double t = 1305031102.0;
  for (const char* which : {"prev", "curr"}) {
    fs::copy_file(src / "case_1" / (std::string("img_") + which + ".png"),
                  dir / "rgb" / (std::string(which) + ".png"));
    fs::copy_file(src / "case_1" / (std::string("dep_") + which + ".png"),
                  dir / "depth" / (std::string(which) + ".png"));
    rgb << std::fixed << t << " rgb/" << which << ".png\n";
    depth << std::fixed << t + 0.005 << " depth/" << which << ".png\n";
    std::ifstream pose(src / "case_1" / (std::string("pose_") + which + ".txt"));
    std::string line;
    std::getline(pose, line);
    truth << std::fixed << t + 0.003 << " " << line << "\n";
    t += 0.033;
  }
  rgb.close(), depth.close(), truth.close();
  fs::copy_file(src / "kinect_params.txt", dir / "kinect_params.txt");
  auto source = open("tum:" + dir.string());
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_DOUBLE_EQ((*source)->info().camera.fx, 525);
  EXPECT_DOUBLE_EQ((*source)->info().camera.cy, 239.5);
  Frame frame;
  ASSERT_TRUE((*source)->next(frame).value());
  ASSERT_TRUE(frame.T_W_C_true);
  EXPECT_NEAR(frame.T_W_C_true->translation().x(), 1.3303, 1e-9);  // pose_prev.txt
  // Depth scale: 5000 units per metre; fr1_xyz looks at a desk about 1-2 m away.
  std::vector<float> valid;
  for (size_t i = 0; i < frame.depth.size(); ++i) {
    if (std::isfinite(frame.depth.data()[i])) valid.push_back(frame.depth.data()[i]);
  }
  std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
  EXPECT_GT(valid[valid.size() / 2], 0.5);
  EXPECT_LT(valid[valid.size() / 2], 3.0);
  EXPECT_EQ(countFrames(**source), 1);

  std::ofstream(dir / "rgb.txt") << "2.0 rgb/prev.png\n1.0 rgb/curr.png\n";
  auto disordered = open("tum:" + dir.string());
  ASSERT_FALSE(disordered.ok());
  EXPECT_NE(disordered.status().message().find("rgb.txt:2: timestamps out of order"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(KarlsruheTest, ReadsStereoPairsCalibrationAndIns) {
  FLATLAND_REQUIRE_DATA();
  auto source = open("kitti:" + dataPath("stereo/karlsruhe-2010-03-09-drive-0023-dev"));
  ASSERT_TRUE(source.ok()) << source.status();
  const SourceInfo& info = (*source)->info();
  EXPECT_EQ(info.frame_count.value(), 60);
  EXPECT_NEAR(info.camera.fx, 645.2401, 1e-4);
  EXPECT_NEAR(*info.baseline_m, 0.5707, 1e-4);
  EXPECT_EQ(info.camera.width, 1344);
  EXPECT_EQ(info.camera.height, 372);
  Frame frame;
  ASSERT_TRUE((*source)->next(frame).value());
  EXPECT_EQ(frame.right_gray.width(), 1344);
  ASSERT_TRUE(frame.T_W_C_true);
  EXPECT_NEAR(frame.T_W_C_true->translation().x(), -4913.8186204098, 1e-6);
  const Eigen::Vector3d start = frame.T_W_C_true->translation();
  double t0 = frame.timestamp_s;
  Eigen::Vector3d end = start;
  while ((*source)->next(frame).value()) end = frame.T_W_C_true->translation();
  EXPECT_NEAR((end - start).head<2>().norm(), 64, 4);     // "64 m of straight driving"
  EXPECT_NEAR((frame.timestamp_s - t0) / 59, 0.1, 0.02);  // about 10 Hz
}

// A cut of the recording (frames 10 to 19) starts at its first frame number, with the
// recording's INS file or one cut to the same frames.
TEST(KarlsruheTest, ReadsACutThatStartsPastTheFirstFrame) {
  FLATLAND_REQUIRE_DATA();
  const fs::path full = dataPath("stereo/karlsruhe-2010-03-09-drive-0023-dev");
  const fs::path dir = scratchDir("karlsruhe_cut");
  fs::copy_file(full / "calib.txt", dir / "calib.txt");
  for (int i = 10; i < 20; ++i) {
    char name[32];
    for (const char* side : {"I1", "I2"}) {
      std::snprintf(name, sizeof name, "%s_%06d.png", side, i);
      fs::create_symlink(full / name, dir / name);
    }
  }
  auto reference = open("kitti:" + full.string());
  ASSERT_TRUE(reference.ok()) << reference.status();
  Frame frame10;
  for (int i = 0; i <= 10; ++i) ASSERT_TRUE((*reference)->next(frame10).value());

  std::ifstream ins(full / "insdata.txt");
  std::vector<std::string> lines;
  for (std::string line; std::getline(ins, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 60u);
  for (bool cut_ins : {false, true}) {
    std::ofstream out(dir / "insdata.txt", std::ios::trunc);
    for (size_t i = cut_ins ? 10 : 0; i < (cut_ins ? 20 : lines.size()); ++i)
      out << lines[i] << "\n";
    out.close();
    auto source = open("kitti:" + dir.string());
    ASSERT_TRUE(source.ok()) << source.status();
    EXPECT_EQ((*source)->info().frame_count.value(), 10);
    Frame frame;
    ASSERT_TRUE((*source)->next(frame).value());
    EXPECT_DOUBLE_EQ(frame.timestamp_s, frame10.timestamp_s) << "cut INS file: " << cut_ins;
    ASSERT_TRUE(frame.T_W_C_true);
    EXPECT_TRUE(frame.T_W_C_true->translation().isApprox(frame10.T_W_C_true->translation()));
    EXPECT_EQ(countFrames(**source), 9);
  }
  fs::copy_file(full / "insdata.txt", dir / "insdata.txt", fs::copy_options::overwrite_existing);
  fs::remove(dir / "I1_000010.png");
  fs::remove(dir / "I1_000011.png");
  auto gap = open("kitti:" + dir.string());
  ASSERT_TRUE(gap.ok()) << gap.status();
  EXPECT_EQ((*gap)->info().frame_count.value(), 8) << "from I1_000012.png on";
  for (int i = 12; i < 20; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "I1_%06d.png", i);
    fs::remove(dir / name);
  }
  auto none = open("kitti:" + dir.string());
  EXPECT_NE(none.status().message().find("no left image I1_NNNNNN.png"), std::string::npos)
      << none.status();
  fs::remove_all(dir);
}

TEST(EurocTest, RectifiesAndReadsImu) {
  FLATLAND_REQUIRE_DATA();
  auto source = open("euroc:" + dataPath("stereo-imu/euroc-v1-01-micro"));
  ASSERT_TRUE(source.ok()) << source.status();
  const SourceInfo& info = (*source)->info();
  EXPECT_EQ(info.frame_count.value(), 40);
  EXPECT_TRUE(info.has_imu);
  EXPECT_NEAR(*info.baseline_m, 0.110, 0.002);  // the VI-sensor's 11 cm baseline
  EXPECT_EQ(info.camera.width, 752);
  Frame frame;
  ASSERT_TRUE((*source)->next(frame).value());
  EXPECT_TRUE(frame.imu.empty());
  size_t samples = 0;
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
  int frames = 1, with_truth = frame.T_W_C_true ? 1 : 0;
  while ((*source)->next(frame).value()) {
    ++frames;
    with_truth += frame.T_W_C_true ? 1 : 0;
    EXPECT_GE(frame.imu.size(), 9u);  // 200 Hz IMU, 20 Hz camera
    EXPECT_LE(frame.imu.size(), 11u);
    for (const auto& s : frame.imu) accel += s.accel_m_s2;
    samples += frame.imu.size();
  }
  EXPECT_EQ(frames, 40);
  // The ground-truth clip overlaps the last second of the 2 s image clip.
  EXPECT_GE(with_truth, 15);
  EXPECT_LE(with_truth, 22);
  EXPECT_NEAR((accel / samples).norm(), 9.81, 0.1);  // almost static: gravity only
}

// A timestamp beyond int64 nanoseconds was cast from double (undefined behaviour, found by
// fuzz_datasets); now it is an error naming the file, the line and the field.
TEST(EurocTest, TimestampThatIsNotWholeNanosecondsIsNamed) {
  FLATLAND_REQUIRE_DATA();
  const fs::path src = dataPath("stereo-imu/euroc-v1-01-micro/mav0");
  const fs::path dir = scratchDir("euroc_bad");
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(dir / "mav0" / cam);
    fs::copy_file(src / cam / "sensor.yaml", dir / "mav0" / cam / "sensor.yaml");
  }
  std::ofstream(dir / "mav0/cam0/data.csv") << "#timestamp [ns],filename\n1e127,a.png\n";
  auto source = open("euroc:" + dir.string());
  ASSERT_FALSE(source.ok());
  EXPECT_NE(source.status().message().find(
                "cam0/data.csv:2: timestamp '1e127' is not a whole number of nanoseconds"),
            std::string::npos)
      << source.status().message();
  fs::remove_all(dir);
}

TEST(MiddleburyTest, MotorcycleWithPfmTruth) {
  FLATLAND_REQUIRE_DATA();
  auto source = open("middlebury:" + dataPath("stereo/middlebury-motorcycle"));
  ASSERT_TRUE(source.ok()) << source.status();
  const SourceInfo& info = (*source)->info();
  EXPECT_NEAR(info.camera.fx, 994.978, 1e-9);
  EXPECT_NEAR(*info.baseline_m, 0.193001, 1e-9);
  EXPECT_NEAR(info.disparity_offset_px, 31.086, 1e-9);
  Frame frame;
  ASSERT_TRUE((*source)->next(frame).value());
  EXPECT_EQ(frame.gray.width(), 741);
  ASSERT_EQ(frame.disparity_true_px.width(), 741);
  int known = 0;
  for (size_t i = 0; i < frame.disparity_true_px.size(); ++i) {
    const float d = frame.disparity_true_px.data()[i];
    if (std::isfinite(d)) {
      ++known;
      EXPECT_GT(d, 0);
      EXPECT_LT(d, 300);
    }
  }
  EXPECT_GT(known, 741 * 500 / 2);
}

TEST(MiddleburyTest, AloeWithPngTruth) {
  FLATLAND_REQUIRE_DATA();
  auto source = open("middlebury:" + dataPath("stereo/opencv-samples"));
  ASSERT_TRUE(source.ok()) << source.status();
  Frame frame;
  ASSERT_TRUE((*source)->next(frame).value());
  EXPECT_EQ(frame.gray.width(), 1282);
  EXPECT_EQ(frame.disparity_true_px.height(), 1110);
  EXPECT_FALSE((*source)->info().ground_truth_note.empty());
}

TEST(PcdTest, StairsCapturesAreOrganized) {
  FLATLAND_REQUIRE_DATA();
  auto source = open("pcd:" + dataPath("clouds/pcl-stairs-pairwise"));
  ASSERT_TRUE(source.ok()) << source.status();
  Frame frame;
  int n = 0;
  while ((*source)->next(frame).value()) {
    ++n;
    EXPECT_TRUE(frame.cloud.organized());
    EXPECT_EQ(frame.cloud.width, 640);
    EXPECT_EQ(frame.cloud.points_C.size(), 640u * 480u);
  }
  EXPECT_EQ(n, 5);
  auto single = open("pcd:" + dataPath("clouds/pcl-indoor/table_scene_mug_stereo_textured.pcd"));
  ASSERT_TRUE(single.ok());
  ASSERT_TRUE((*single)->next(frame).value());
  EXPECT_GT(frame.cloud.points_C.size(), 1000u);
}

TEST(PcdTest, IsprsTerrainSamplesAndIndoorScans) {
  FLATLAND_REQUIRE_DATA();
  for (const char* file :
       {"clouds/isprs-terrain/samp11-utm.pcd", "clouds/isprs-terrain/samp11-utm-ground.pcd",
        "clouds/pcl-indoor/office1.pcd", "clouds/pcl-indoor/five_people.pcd"}) {
    auto source = open(std::string("pcd:") + dataPath(file));
    ASSERT_TRUE(source.ok()) << file << ": " << source.status();
    Frame frame;
    ASSERT_TRUE((*source)->next(frame).value()) << file;
    EXPECT_GT(frame.cloud.points_C.size(), 1000u) << file;
  }
  // The bare-earth reference is a subset of its sample.
  auto all = open("pcd:" + dataPath("clouds/isprs-terrain/samp11-utm.pcd"));
  auto ground = open("pcd:" + dataPath("clouds/isprs-terrain/samp11-utm-ground.pcd"));
  Frame a, g;
  ASSERT_TRUE((*all)->next(a).value() && (*ground)->next(g).value());
  EXPECT_LT(g.cloud.points_C.size(), a.cloud.points_C.size());
}

TEST(PcdTest, CorruptCloudIsAnError) {
  const fs::path dir = scratchDir("pcd_bad");
  std::ofstream(dir / "broken.pcd") << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
                                       "TYPE F F F\nCOUNT 1 1 1\nWIDTH 100\nHEIGHT 1\nPOINTS 100\n"
                                       "DATA ascii\n1 2 3\n";
  auto source = open("pcd:" + dir.string());
  ASSERT_TRUE(source.ok());
  Frame frame;
  const auto got = (*source)->next(frame);
  ASSERT_FALSE(got.ok());
  EXPECT_NE(got.status().message().find("broken.pcd"), std::string::npos);
  fs::remove_all(dir);
}

// PCL's reader crashed on headers like these (found by fuzz_datasets); each is now a DataLoss
// naming the file and what is wrong.
TEST(PcdTest, MalformedHeadersAreNamedErrors) {
  const fs::path dir = scratchDir("pcd_header");
  const std::string fields = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  const std::string viewpoint = "VIEWPOINT 0 0 0 1 0 0 0\n";
  auto header = [&](const std::string& size, const std::string& type, int width, int height,
                    int points, const std::string& data) {
    return "VERSION 0.7\nFIELDS x y z\nSIZE " + size + "\nTYPE " + type + "\nCOUNT 1 1 1\nWIDTH " +
           std::to_string(width) + "\nHEIGHT " + std::to_string(height) + "\n" + viewpoint +
           "POINTS " + std::to_string(points) + "\nDATA " + data + "\n";
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {fields + "WIDTH 2\nHEIGLT 2\n" + viewpoint + "POINTS 4\nDATA asciiJ0 0 1\n",
       "expected the HEIGHT line"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\n" + viewpoint +
           "POINTS 1\nDATA ascii\n1 2 3\n",
       "expected the COUNT line"},
      {fields + "WIDTH 2\nHEIGHT 2\n", "no VIEWPOINT line"},
      {header("4 4", "F F F", 1, 1, 1, "ascii") + "1 2 3\n", "different numbers of fields"},
      {header("4 4 4", "F F F", 2, 2, 5, "ascii"), "WIDTH x HEIGHT must equal POINTS"},
      {header("4 4 4", "F F F", 1, 1, 1, "ascii1"), "DATA is not"},
      {header("4 4 4", "F F F", 100, 1, 100, "binary") + std::string(40, 'x'),
       "truncated: 100 points need 1200 bytes"},
      {header("4 4 3", "F F F", 1, 1, 1, "ascii"), "SIZE of z is not 1, 2, 4 or 8"},
      {header("2 4 4", "F F F", 1, 1, 1, "ascii") + "1 2 3\n",
       "SIZE of x is not 4 or 8 for a float"},
      {header("4 4 4", "F F F", 2, 1, 2, "ascii") + "1 2 3\n1 P 2 .C\n",
       "ascii row 2 does not have 3 values"},
  };
  for (const auto& [text, error] : cases) {
    std::ofstream(dir / "cloud.pcd", std::ios::trunc) << text;
    auto source = open("pcd:" + dir.string());
    ASSERT_TRUE(source.ok());
    Frame frame;
    const auto got = (*source)->next(frame);
    ASSERT_FALSE(got.ok()) << error;
    EXPECT_NE(got.status().message().find("cloud.pcd: "), std::string::npos);
    EXPECT_NE(got.status().message().find(error), std::string::npos) << got.status().message();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace flatland::sensors
