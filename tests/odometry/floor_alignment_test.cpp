#include "odometry/floor_alignment.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "sensors/frame_source.h"
#include "sensors/synthetic_source.h"
#include "test_data.h"

namespace flatland::odometry {
namespace {

// A camera 1.3 m above a floor, pitched down 35 degrees, facing a large wall 2.5 m ahead and
// a table top 0.7 m high: the wall has the most points, the floor is the lowest level plane.
std::vector<Eigen::Vector3f> scene(const Pose& T_C_W, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, 0.005);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3f> points_C;
  auto add = [&](const Eigen::Vector3d& p_W) { points_C.push_back((T_C_W * p_W).cast<float>()); };
  for (int i = 0; i < 4000; ++i) add({2.5 + 1.0 * u(rng), 1.5 * u(rng), noise(rng)});  // floor
  for (int i = 0; i < 9000; ++i) add({3.5 + noise(rng), 2.0 * u(rng), 1.2 + 1.2 * u(rng)});  // wall
  for (int i = 0; i < 2500; ++i)
    add({2.0 + 0.3 * u(rng), 0.4 * u(rng), 0.7 + noise(rng)});  // table
  return points_C;
}

TEST(FloorAlignmentTest, FindsTheFloorUnderWallsAndTables) {
  std::mt19937 rng(2);
  Eigen::Matrix3d R_W_C_level;  // camera looking along +x of W, y down
  R_W_C_level << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d pitch =
      Eigen::AngleAxisd(35 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Pose T_W_C(pitch * R_W_C_level, Eigen::Vector3d(0, 0, 1.3));
  const auto points_C = scene(T_W_C.inverse(), rng);
  const auto aligned = alignToFloor(points_C, Eigen::Vector3d(0, -1, 0));
  ASSERT_TRUE(aligned.ok()) << aligned.status();
  EXPECT_NEAR(aligned->translation().z(), 1.3, 0.01);
  // Gravity agrees with the truth: the W z axis seen from the camera.
  const Eigen::Vector3d up_true = T_W_C.rotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_found = aligned->rotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_GT(up_true.dot(up_found), std::cos(1.0 * M_PI / 180));
  // Floor points land on z = 0 in the aligned world.
  EXPECT_NEAR((*aligned * points_C[0].cast<double>()).z(), 0, 0.03);
}

// The five Kinect views of PCL's staircase room, camera on a tripod pitched slightly down: the
// floor fills the bottom of each image, under an open-riser staircase, shelves and a chair.
// Tilted planes (42-45 degrees from the prior up in the first view), cutting bands of points from
// several surfaces, once outnumbered the floor and lay below it, and the floor went to 1.72-1.77 m
// below the camera in four views. Measured: camera 0.84-0.87 m above the floor, 78-87 % of the
// bottom rows' points within 3 cm of it (the rest chair legs and shelf fronts).
TEST(FloorAlignmentTest, FindsTheFloorUnderThePclStaircase) {
  FLATLAND_REQUIRE_DATA();
  for (int capture = 1; capture <= 5; ++capture) {
    sensors::SourceConfig config;
    config.uri = "pcd:" + flatland::testing::dataPath("clouds/pcl-stairs-pairwise/capture000" +
                                                      std::to_string(capture) + ".pcd");
    auto source = sensors::openSource(config, sensors::SyntheticNoiseConfig{});
    ASSERT_TRUE(source.ok()) << source.status();
    sensors::Frame frame;
    ASSERT_TRUE((*source)->next(frame).value());
    const sensors::PointCloud& cloud = frame.cloud;
    ASSERT_EQ(cloud.height, 480);
    const auto aligned = alignToFloor(cloud.points_C, Eigen::Vector3d(0, -1, 0));
    ASSERT_TRUE(aligned.ok()) << aligned.status();
    int valid = 0, on_floor = 0;
    for (int row = 430; row < 470; ++row) {
      for (int col = 0; col < cloud.width; ++col) {
        const Eigen::Vector3f& p_C = cloud.points_C[static_cast<size_t>(row * cloud.width + col)];
        if (!p_C.allFinite()) continue;
        ++valid;
        on_floor += std::abs((*aligned * p_C.cast<double>()).z()) < 0.03 ? 1 : 0;
      }
    }
    const double height_m = aligned->translation().z();
    std::printf("capture %d: camera %.2f m above the floor, %.1f %% of the bottom rows on it\n",
                capture, height_m, 100.0 * on_floor / valid);
    EXPECT_GT(height_m, 0.7);
    EXPECT_LT(height_m, 1.0);
    EXPECT_GE(on_floor, 0.7 * valid);
  }
}

TEST(FloorAlignmentTest, NoFloorIsAnError) {
  std::vector<Eigen::Vector3f> wall;
  for (int i = 0; i < 1000; ++i)
    wall.emplace_back(0.001f * i, 0.002f * (i % 37), 2.0f);  // faces the camera
  EXPECT_EQ(alignToFloor(wall, Eigen::Vector3d(0, -1, 0)).status().code(),
            StatusCode::kFailedPrecondition);
  EXPECT_FALSE(alignToFloor({}, Eigen::Vector3d(0, -1, 0)).ok());
}

// The synthetic IMU (bias 0.03 m/s^2, noise) gives up within 1.5 degrees of the truth (the
// walk's own accelerations tilt the mean force: measured up to 0.95 deg), every frame of a
// walk; a mean force far from 1 g gives none.
TEST(GravityAlignmentTest, AccelerometerUpMatchesTheTruth) {
  auto source =
      sensors::SyntheticSource::open(flatland::testing::sourcePath("config/worlds/two_level.yaml"),
                                     sensors::SyntheticNoiseConfig{}, 60);
  ASSERT_TRUE(source.ok());
  const Pose T_C_I = *(*source)->info().T_C_I;
  sensors::Frame frame;
  int checked = 0;
  while ((*source)->next(frame).value()) {
    const auto up_C = upFromAccelerometer(frame.imu, T_C_I);
    if (frame.imu.empty()) {
      EXPECT_FALSE(up_C);
      continue;
    }
    ASSERT_TRUE(up_C);
    const Eigen::Vector3d up_true =
        frame.T_W_C_true->rotation().conjugate() * Eigen::Vector3d::UnitZ();
    EXPECT_GT(up_C->dot(up_true), std::cos(1.5 * M_PI / 180)) << "frame " << frame.index;
    // The world from gravity alone has z up.
    const Pose T_W_C = alignToGravity(*up_C, 1.0);
    EXPECT_NEAR((T_W_C.rotation() * *up_C).z(), 1.0, 1e-9);
    EXPECT_NEAR(T_W_C.translation().z(), 1.0, 1e-12);
    ++checked;
  }
  EXPECT_GE(checked, 55);
  std::vector<sensors::ImuSample> falling(10);  // free fall: no specific force
  EXPECT_FALSE(upFromAccelerometer(falling, T_C_I));
}

}  // namespace
}  // namespace flatland::odometry
