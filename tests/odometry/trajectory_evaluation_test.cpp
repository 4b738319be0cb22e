#include "odometry/trajectory_evaluation.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "test_data.h"

namespace flatland::odometry {
namespace {

using flatland::testing::dataPath;

Trajectory circle(int n, double dt) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const double a = 0.05 * i;
    t.push_back({i * dt, Pose(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())),
                              Eigen::Vector3d(2 * std::cos(a), 2 * std::sin(a), 0.1 * a))});
  }
  return t;
}

TEST(AteTest, ReproducesTheReferenceValues) {
  FLATLAND_REQUIRE_DATA();
  const std::string dir = dataPath("trajectories/evo-test-data/");
  struct Case {
    const char *gt, *est;
    size_t pairs;
    double ate;
  };
  for (const Case& c :
       {Case{"freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", 786, 0.013473},
        Case{"fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt", 2225, 0.008146}}) {
    const auto gt = readTrajectory(dir + c.gt);
    const auto est = readTrajectory(dir + c.est);
    ASSERT_TRUE(gt.ok() && est.ok()) << gt.status() << est.status();
    const auto ate = computeAte(*est, *gt, 0.02, Alignment::kSe3);
    ASSERT_TRUE(ate.ok());
    EXPECT_EQ(ate->pairs, c.pairs) << c.est;
    EXPECT_NEAR(ate->rmse_m, c.ate, 1e-4) << c.est;
  }
}

TEST(AteTest, ReadsKittiEurocAndSevenScenes) {
  FLATLAND_REQUIRE_DATA();
  const std::string dir = dataPath("trajectories/evo-test-data/");
  const auto kitti = readTrajectory(dir + "KITTI_00_gt.txt", dir + "KITTI_00_gt_times.txt");
  ASSERT_TRUE(kitti.ok()) << kitti.status();
  EXPECT_EQ(kitti->size(), 4541u);
  EXPECT_NEAR((*kitti)[1].timestamp_s, 0.1037359, 1e-7);
  const auto orb = readTrajectory(dir + "KITTI_00_ORB.txt");  // index timestamps
  ASSERT_TRUE(orb.ok());
  const auto kitti_indexed = readTrajectory(dir + "KITTI_00_gt.txt");
  const auto ate = computeAte(*orb, *kitti_indexed, 0.5, Alignment::kSim3);
  ASSERT_TRUE(ate.ok());
  EXPECT_EQ(ate->pairs, 4541u);
  EXPECT_LT(ate->rmse_m, 5.0);  // ORB-SLAM on KITTI 00: metre-level over 3.7 km

  const auto euroc = readTrajectory(dir + "V102_groundtruth.csv");
  ASSERT_TRUE(euroc.ok()) << euroc.status();
  EXPECT_NEAR((*euroc)[0].pose.translation().x(), 0.515356, 1e-9);
  EXPECT_NEAR((*euroc)[0].pose.rotation().w(), 0.161996, 1e-6);

  const auto seven = readTrajectory(dataPath("rgbd/7scenes-redkitchen-dev"));
  ASSERT_TRUE(seven.ok()) << seven.status();
  EXPECT_EQ(seven->size(), 500u);
}

TEST(AteTest, AlignmentModes) {
  const Trajectory gt = circle(200, 0.1);
  const Pose offset(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 1, 0).normalized())),
      Eigen::Vector3d(5, -3, 1));
  Trajectory moved = gt, scaled = gt;
  for (auto& p : moved) p.pose = offset * p.pose;
  for (auto& p : scaled) p.pose = Pose(p.pose.rotation(), 0.5 * p.pose.translation());
  EXPECT_NEAR(computeAte(moved, gt, 0.02, Alignment::kSe3)->rmse_m, 0, 1e-9);
  EXPECT_GT(computeAte(moved, gt, 0.02, Alignment::kNone)->rmse_m, 1.0);
  const auto sim3 = computeAte(scaled, gt, 0.02, Alignment::kSim3);
  EXPECT_NEAR(sim3->rmse_m, 0, 1e-9);
  EXPECT_NEAR(sim3->scale, 2.0, 1e-9);
  EXPECT_GT(computeAte(scaled, gt, 0.02, Alignment::kSe3)->rmse_m, 0.1);
}

TEST(AteTest, NoiseGivesItsRms) {
  const Trajectory gt = circle(5000, 0.01);
  Trajectory noisy = gt;
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 0.01);
  for (auto& p : noisy)
    p.pose =
        Pose(p.pose.rotation(), p.pose.translation() + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  EXPECT_NEAR(computeAte(noisy, gt, 0.001, Alignment::kSe3)->rmse_m, 0.01 * std::sqrt(3.0), 5e-4);
}

TEST(AteTest, AssociationToleranceAndErrors) {
  const Trajectory gt = circle(100, 0.1);
  Trajectory shifted = gt;
  for (auto& p : shifted) p.timestamp_s += 0.03;
  EXPECT_FALSE(computeAte(shifted, gt, 0.02, Alignment::kSe3).ok());  // nothing within 20 ms
  EXPECT_EQ(computeAte(shifted, gt, 0.05, Alignment::kSe3)->pairs, 100u);
  EXPECT_FALSE(parseAlignment("affine").ok());
}

TEST(RpeTest, ConstantDriftPerSecond) {
  const Trajectory gt = circle(300, 0.1);
  Trajectory drifting = gt;
  for (size_t i = 0; i < drifting.size(); ++i) {
    // 1 cm per second of extra upward motion in the world frame, on top of the truth.
    drifting[i].pose = Pose(
        drifting[i].pose.rotation(),
        drifting[i].pose.translation() + Eigen::Vector3d(0, 0, 0.01 * drifting[i].timestamp_s));
  }
  const auto rpe = computeRpe(drifting, gt, 0.02, 1.0, false);
  ASSERT_TRUE(rpe.ok());
  EXPECT_NEAR(rpe->translation_rmse_m, 0.01, 1e-6);
  EXPECT_NEAR(rpe->rotation_rmse_deg, 0, 1e-6);
  const auto frames = computeRpe(drifting, gt, 0.02, 5, true);  // 5 frames = 0.5 s
  EXPECT_NEAR(frames->translation_rmse_m, 0.005, 1e-6);
  EXPECT_FALSE(computeRpe(drifting, gt, 0.02, 1000, false).ok());
}

TEST(TrajectoryFileTest, BadFilesNameFileAndLine) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("flatland_traj_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bad.txt") << "# header\n1.0 0 0 0 0 0 0 1\n2.0 0 0 x 0 0 0 1\n";
  const auto bad = readTrajectory((dir / "bad.txt").string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("bad.txt:3: expected a number, got 'x'"),
            std::string::npos);
  std::ofstream(dir / "order.txt") << "2.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n";
  EXPECT_NE(readTrajectory((dir / "order.txt").string())
                .status()
                .message()
                .find("order.txt:2: timestamps out of order"),
            std::string::npos);
  std::ofstream(dir / "short.txt") << "1.0 0 0 0 0 0 1\n";
  EXPECT_NE(
      readTrajectory((dir / "short.txt").string()).status().message().find("expected 8 numbers"),
      std::string::npos);
  EXPECT_EQ(readTrajectory((dir / "missing.txt").string()).status().code(), StatusCode::kNotFound);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace flatland::odometry
