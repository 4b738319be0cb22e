#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "sensors/frame_source.h"
#include "sensors/renderer.h"
#include "sensors/synthetic_source.h"
#include "sensors/trajectory.h"
#include "test_data.h"

namespace flatland::sensors {
namespace {

using flatland::testing::sourcePath;

std::string worldPath(const std::string& name) {
  return sourcePath("config/worlds/" + name + ".yaml");
}

SyntheticNoiseConfig noNoise() {
  SyntheticNoiseConfig n;
  n.depth_model = "none";
  n.hole_fraction = 0;
  n.image_noise_sigma = 0;
  n.gyro_noise_rad_s = n.gyro_bias_rad_s = n.accel_noise_m_s2 = n.accel_bias_m_s2 = 0;
  return n;
}

class AllWorldsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(AllWorldsTest, LoadsAndRendersConsistentGroundTruth) {
  auto world = SyntheticWorld::load(worldPath(GetParam()));
  ASSERT_TRUE(world.ok()) << world.status();
  auto source = SyntheticSource::open(worldPath(GetParam()), noNoise(), 0);
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_GT((*source)->info().frame_count.value(), 30);
  Frame frame;
  int checked = 0;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE((*source)->next(frame).value());
    const PinholeCamera& cam = (*source)->info().camera;
    for (int y = 0; y < cam.height; y += 7) {
      for (int x = 0; x < cam.width; x += 7) {
        const uint16_t id = frame.surface_id.at(x, y);
        const float z = frame.depth.at(x, y);
        if (id == 0) {
          EXPECT_TRUE(std::isnan(z));
        }
        if (id == 0 || std::isnan(z)) continue;  // nothing hit, or beyond max_depth_m
        // The back-projected point lies on the face plane of its surface, and the label is
        // that face's ground-truth label.
        const WorldBox& box = (*source)->world().boxes()[(id - 1) / 6];
        const int face = (id - 1) % 6;
        const Eigen::Vector3d p_W = *frame.T_W_C_true * cam.backProject(x, y, z);
        const Eigen::Vector3d local = box.R_W_B.transpose() * (p_W - box.center_W);
        const double sign = face % 2 == 0 ? -1 : 1;
        EXPECT_NEAR(local[face / 2], sign * box.half_extent_m[face / 2], 1e-4);
        EXPECT_EQ(frame.label.at(x, y), box.face_labels[face]);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

INSTANTIATE_TEST_SUITE_P(Worlds, AllWorldsTest,
                         ::testing::Values("flat", "stairs", "ramp", "dumpster", "two_level",
                                           "loop"));

TEST(SyntheticTest, DepthOfKnownPlaneIsExact) {
  auto world = SyntheticWorld::load(worldPath("flat"));
  ASSERT_TRUE(world.ok());
  Renderer renderer(*world, 2);
  const PinholeCamera cam = world->camera();
  // Camera 1.2 m above the ground, looking straight down (z forward = -z world).
  Eigen::Matrix3d R_W_C;
  R_W_C << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Pose T_W_C(R_W_C, Eigen::Vector3d(1.0, 0.5, 1.2));
  RenderedView view;
  renderer.render(cam, T_W_C, view);
  for (int y = 0; y < cam.height; y += 5) {
    for (int x = 0; x < cam.width; x += 5) {
      EXPECT_NEAR(view.depth.at(x, y), 1.2, 1e-4);
      EXPECT_EQ(view.label.at(x, y), Label::kGround);
    }
  }
}

// The ground the robot's camera cannot see around the base, against the rendered view: the
// nearest ground pixel of the flat world lies where nearestGroundSeenM says it begins.
TEST(SyntheticTest, TheNearestGroundSeenIsWhereTheRenderedGroundBegins) {
  auto world = SyntheticWorld::load(worldPath("flat"));
  ASSERT_TRUE(world.ok());
  Renderer renderer(*world, 2);
  const PinholeCamera cam = world->camera();
  const Pose T_B_C = world->T_B_C();  // 0.6 m up, 0.1 m ahead, pitched 25 degrees down
  RenderedView view;
  renderer.render(cam, T_B_C, view);  // the base at the world's origin
  double rendered_m = std::numeric_limits<double>::infinity();
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x)
      if (view.label.at(x, y) == Label::kGround && std::isfinite(view.depth.at(x, y)))
        rendered_m = std::min(
            rendered_m, (T_B_C * cam.backProject(x, y, view.depth.at(x, y))).head<2>().norm());
  const std::optional<double> nearest_m = nearestGroundSeenM(cam, T_B_C);
  ASSERT_TRUE(nearest_m.has_value());
  std::printf("nearest ground seen %.3f m from the base, rendered %.3f m\n", *nearest_m,
              rendered_m);
  EXPECT_NEAR(*nearest_m, rendered_m, 0.005);  // half a pixel's ground at the image's edge

  // Looking up it sees no ground; straight down over the base it sees the ground under it.
  Eigen::Matrix3d up;  // columns: the camera's x, y, z axes in B; its optical axis +z of B
  up << 0, 1, 0, -1, 0, 0, 0, 0, 1;
  EXPECT_FALSE(nearestGroundSeenM(cam, Pose(up, Eigen::Vector3d(0, 0, 0.6))).has_value());
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  EXPECT_EQ(nearestGroundSeenM(cam, Pose(down, Eigen::Vector3d(0, 0, 0.6))), 0.0);
}

// A pixel integrates the light from all of the surface it sees: far down an oblique floor
// the rendered image matches the floor's texture averaged over each pixel (8 x 8 rays), where
// the texture at the pixel's centre alone (the renderer before it filtered) aliases.
TEST(SyntheticTest, AFarObliqueFloorRendersAsAPixelIntegratesIt) {
  auto world = SyntheticWorld::load(worldPath("flat"));
  ASSERT_TRUE(world.ok());
  Renderer renderer(*world, 2);
  const PinholeCamera cam = world->camera();
  const Pose T_W_C = world->T_B_C();
  RenderedView view;
  renderer.render(cam, T_W_C, view);
  const WorldBox& ground = world->boxes()[0];
  constexpr int kTop = 5;
  ASSERT_EQ(ground.face_labels[kTop], Label::kGround);
  const double top_z = ground.center_W.z() + ground.half_extent_m.z();
  const double luma = 0.299 * ground.color.r + 0.587 * ground.color.g + 0.114 * ground.color.b;
  const auto grey = [&](double texture) { return luma * (0.35 + 0.65 * texture); };
  const auto floorAt = [&](double x, double y) {
    const Eigen::Vector3d ray_W =
        T_W_C.rotation() * Eigen::Vector3d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1);
    const Eigen::Vector3d& origin = T_W_C.translation();
    return Eigen::Vector3d(origin + ray_W * ((top_z - origin.z()) / ray_W.z()));
  };
  double filtered = 0, point = 0;
  int pixels = 0;
  for (int y = 0; y < cam.height; y += 3) {
    for (int x = 0; x < cam.width; x += 3) {
      if (view.label.at(x, y) != Label::kGround) continue;
      if ((floorAt(x, y) - T_W_C.translation()).norm() < 2.5) continue;  // far pixels only
      constexpr int kRays = 8;
      double reference = 0;
      for (int j = 0; j < kRays; ++j)
        for (int i = 0; i < kRays; ++i)
          reference += renderer.textureAt(
              0, kTop, floorAt(x + (i + 0.5) / kRays - 0.5, y + (j + 0.5) / kRays - 0.5));
      reference = grey(reference / (kRays * kRays));
      filtered += std::abs(view.gray.at(x, y) - reference);
      point += std::abs(grey(renderer.textureAt(0, kTop, floorAt(x, y))) - reference);
      ++pixels;
    }
  }
  ASSERT_GT(pixels, 1000);
  filtered /= pixels, point /= pixels;
  std::printf(
      "far floor, mean |image - pixel-integrated texture|: %.2f grey levels rendered, "
      "%.2f sampled at the pixel's centre (%d pixels)\n",
      filtered, point, pixels);
  EXPECT_LT(filtered, 0.5 * point);
}

TEST(SyntheticTest, LabelsOfStairsAndWalls) {
  auto world = SyntheticWorld::load(worldPath("stairs"));
  ASSERT_TRUE(world.ok());
  const Trajectory trajectory(world->spec().trajectory);
  Renderer renderer(*world);
  RenderedView view;
  std::array<int, kLabelCount> counts{};
  for (double t = 0; t < trajectory.duration_s(); t += 2.0) {
    renderer.render(world->camera(), trajectory.T_W_B(t) * world->T_B_C(), view);
    for (size_t i = 0; i < view.label.size(); ++i) ++counts[static_cast<int>(view.label.data()[i])];
  }
  EXPECT_GT(counts[static_cast<int>(Label::kGround)], 10000);
  EXPECT_GT(counts[static_cast<int>(Label::kStairs)], 10000);
  EXPECT_GT(counts[static_cast<int>(Label::kLevel)], 1000);     // the landing
  EXPECT_GT(counts[static_cast<int>(Label::kVertical)], 1000);  // side wall
}

TEST(SyntheticTest, ClosedTrajectoryGoesRoundLapAfterLap) {
  TrajectorySpec spec;
  spec.waypoints = {{-4, -4, 0}, {4, -4, 0}, {4, 4, 0}, {-4, 4, 0}};
  spec.speed_m_s = 1.0;
  spec.closed = true;
  const Trajectory one_lap(spec);
  spec.laps = 3;
  ASSERT_TRUE(spec.validate().ok());
  const Trajectory three_laps(spec);
  EXPECT_NEAR(three_laps.length_m(), 3 * one_lap.length_m(), 1e-9);
  for (double t = 0.5; t < one_lap.duration_s(); t += 1.3) {
    for (int lap = 1; lap < 3; ++lap) {
      const double t_later = t + lap * one_lap.duration_s();
      const Pose difference = one_lap.T_W_B(t).inverse() * three_laps.T_W_B(t_later);
      EXPECT_LT(difference.translation().norm(), 1e-9);
      EXPECT_LT(difference.angle(), 1e-6);
    }
  }
  spec.closed = false;
  EXPECT_FALSE(spec.validate().ok()) << "laps on an open trajectory";
  spec.closed = true;
  spec.laps = 0;
  EXPECT_FALSE(spec.validate().ok());
}

TEST(SyntheticTest, StereoNoiseGrowsWithSquareOfRange) {
  SyntheticNoiseConfig noise = noNoise();
  noise.depth_model = "stereo";
  noise.stereo_disparity_sigma_px = 0.5;
  auto noisy = SyntheticSource::open(worldPath("flat"), noise, 3);
  auto clean = SyntheticSource::open(worldPath("flat"), noNoise(), 3);
  ASSERT_TRUE(noisy.ok() && clean.ok());
  const double fb = (*noisy)->info().camera.fx * *(*noisy)->info().baseline_m;
  // Error statistics in two depth bands: sigma_z ~= z^2 sigma_d / (f b).
  struct Band {
    double lo, hi, sum2 = 0, z2 = 0;
    int n = 0;
  };
  std::vector<Band> bands = {{1.0, 1.5}, {3.0, 4.0}};
  Frame a, b;
  while ((*noisy)->next(a).value() && (*clean)->next(b).value()) {
    for (size_t i = 0; i < a.depth.size(); ++i) {
      const double z = b.depth.data()[i], zn = a.depth.data()[i];
      if (!std::isfinite(z) || !std::isfinite(zn)) continue;
      for (auto& band : bands) {
        if (z >= band.lo && z < band.hi)
          band.sum2 += (zn - z) * (zn - z), band.z2 += z * z, ++band.n;
      }
    }
  }
  for (const auto& band : bands) {
    ASSERT_GT(band.n, 1000);
    const double measured = std::sqrt(band.sum2 / band.n);
    const double expected = (band.z2 / band.n) * 0.5 / fb;
    EXPECT_NEAR(measured / expected, 1.0, 0.1) << "band " << band.lo << "-" << band.hi;
  }
}

TEST(SyntheticTest, KinectNoiseMatchesModel) {
  SyntheticNoiseConfig noise = noNoise();
  noise.depth_model = "kinect";
  auto noisy = SyntheticSource::open(worldPath("flat"), noise, 2);
  auto clean = SyntheticSource::open(worldPath("flat"), noNoise(), 2);
  ASSERT_TRUE(noisy.ok() && clean.ok());
  Frame a, b;
  double sum_ratio2 = 0;
  int n = 0;
  while ((*noisy)->next(a).value() && (*clean)->next(b).value()) {
    for (size_t i = 0; i < a.depth.size(); ++i) {
      const double z = b.depth.data()[i], zn = a.depth.data()[i];
      if (!std::isfinite(z) || !std::isfinite(zn)) continue;
      const double r = (zn - z) / (noise.kinect_sigma_coefficient * z * z);  // ~ N(0, 1)
      sum_ratio2 += r * r;
      ++n;
    }
  }
  ASSERT_GT(n, 100000);
  EXPECT_NEAR(std::sqrt(sum_ratio2 / n), 1.0, 0.02);
}

TEST(SyntheticTest, HolesAndDeterminism) {
  SyntheticNoiseConfig noise;  // defaults: stereo noise, 1% holes
  noise.max_depth_m = 1000;    // so that only holes are missing
  auto a = SyntheticSource::open(worldPath("two_level"), noise, 2);
  auto b = SyntheticSource::open(worldPath("two_level"), noise, 2);
  ASSERT_TRUE(a.ok() && b.ok());
  Frame fa, fb;
  ASSERT_TRUE((*a)->next(fa).value() && (*b)->next(fb).value());
  int holes = 0, hits = 0;
  for (size_t i = 0; i < fa.depth.size(); ++i) {
    const float da = fa.depth.data()[i], db = fb.depth.data()[i];
    EXPECT_TRUE((std::isnan(da) && std::isnan(db)) || da == db);
    if (fa.surface_id.data()[i] != 0) {
      ++hits;
      holes += std::isnan(da);
    }
  }
  EXPECT_NEAR(static_cast<double>(holes) / hits, noise.hole_fraction, 0.005);
  EXPECT_EQ(0, std::memcmp(fa.gray.data(), fb.gray.data(), fa.gray.size()));
}

// The right image is rendered only when asked for; the left frame (its noise, depth noise and
// holes) is the same either way, and each left pixel reappears in the right image shifted by
// its disparity f b / z.
TEST(SyntheticTest, RightImageOnlyWhenAskedAndShiftedByTheDisparity) {
  SyntheticNoiseConfig noise;  // defaults: image and stereo depth noise, 1 % holes
  auto left_only = SyntheticSource::open(worldPath("two_level"), noise, 1);
  noise.render_right_image = true;
  auto pair = SyntheticSource::open(worldPath("two_level"), noise, 1);
  ASSERT_TRUE(left_only.ok() && pair.ok());
  EXPECT_FALSE((*left_only)->info().has_right);
  EXPECT_TRUE((*pair)->info().has_right);
  Frame a, b;
  ASSERT_TRUE((*left_only)->next(a).value() && (*pair)->next(b).value());
  EXPECT_TRUE(a.right_gray.empty());
  ASSERT_EQ(b.right_gray.width(), b.gray.width());
  ASSERT_EQ(b.right_gray.height(), b.gray.height());
  EXPECT_EQ(0, std::memcmp(a.gray.data(), b.gray.data(), a.gray.size()));
  for (size_t i = 0; i < a.depth.size(); ++i) {
    const float da = a.depth.data()[i], db = b.depth.data()[i];
    ASSERT_TRUE((std::isnan(da) && std::isnan(db)) || da == db) << "pixel " << i;
  }

  const auto& info = (*pair)->info();
  const double fb = info.camera.fx * *info.baseline_m;
  std::vector<int> shifted_difference;
  for (int y = 0; y < b.gray.height(); y += 4) {
    for (int x = 0; x < b.gray.width(); x += 4) {
      const float z = b.depth.at(x, y);
      if (!(z > 0)) continue;
      const long x_right = std::lround(x - fb / z);
      if (x_right < 0) continue;
      shifted_difference.push_back(
          std::abs(int{b.gray.at(x, y)} - int{b.right_gray.at(static_cast<int>(x_right), y)}));
    }
  }
  ASSERT_GT(shifted_difference.size(), 5000u);
  auto median = shifted_difference.begin() + shifted_difference.size() / 2;
  std::nth_element(shifted_difference.begin(), median, shifted_difference.end());
  // Two images with grey-level noise of sigma 2: the difference's median is about 2.
  std::printf("median |left - right shifted by the disparity|: %d grey levels\n", *median);
  EXPECT_LE(*median, 4);
}

TEST(SyntheticTest, IdealImuIntegratesToTheLoopsFullTurn) {
  auto world = SyntheticWorld::load(worldPath("loop"));
  ASSERT_TRUE(world.ok());
  const Trajectory trajectory(world->spec().trajectory);
  EXPECT_NEAR(trajectory.length_m(), 32, 1e-9);
  const double dt = 1.0 / 200;
  double yaw = 0;
  for (double t = dt; t <= trajectory.duration_s(); t += dt)
    yaw += trajectory.idealImu(t, dt).gyro_rad_s.z() * dt;
  EXPECT_NEAR(yaw, 2 * M_PI, 0.05);
  EXPECT_TRUE(trajectory.T_W_B(trajectory.duration_s()).isApprox(trajectory.T_W_B(0), 1e-3));
}

TEST(SyntheticTest, IdealAccelerometerIntegratesToTheVelocityChange) {
  // two_level's path turns and climbs at its waypoints, where the velocity steps; an
  // accelerometer that samples the acceleration at instants would miss those steps.
  auto world = SyntheticWorld::load(worldPath("two_level"));
  ASSERT_TRUE(world.ok());
  const Trajectory trajectory(world->spec().trajectory);
  const double dt = 1.0 / 200, step = 1e-4;
  const auto velocity = [&](double t) {
    return Eigen::Vector3d(
        (trajectory.T_W_B(t + step).translation() - trajectory.T_W_B(t - step).translation()) /
        (2 * step));
  };
  const Eigen::Vector3d g_W(0, 0, -9.80665);
  Eigen::Vector3d integrated = Eigen::Vector3d::Zero();
  double max_error = 0;
  for (int k = 1; k * dt <= trajectory.duration_s() - 1; ++k) {
    const double t = 1.0 + k * dt;
    const ImuSample s = trajectory.idealImu(t, dt);
    integrated += (trajectory.T_W_B(t - dt / 2).rotation() * s.accel_m_s2 + g_W) * dt;
    if (k % 40 == 0)  // every 0.2 s
      max_error = std::max(max_error, (integrated - (velocity(t) - velocity(1.0))).norm());
  }
  EXPECT_LT(max_error, 5e-3) << "m/s";
}

TEST(SyntheticTest, ImuMatchesTrajectory) {
  SyntheticNoiseConfig noise = noNoise();
  auto source = SyntheticSource::open(worldPath("loop"), noise, 150);  // through the first corner
  ASSERT_TRUE(source.ok());
  const SourceInfo& info = (*source)->info();
  ASSERT_TRUE(info.has_imu && info.T_C_I);
  Frame frame;
  double yaw_integrated = 0;
  size_t samples = 0;
  std::optional<Pose> first, previous;
  double max_step_error = 0;
  while ((*source)->next(frame).value()) {
    const Pose T_W_I = *frame.T_W_C_true * *info.T_C_I;
    if (!first) first = T_W_I;
    if (frame.index > 0) {
      EXPECT_GE(frame.imu.size(), 6u);
      EXPECT_LE(frame.imu.size(), 7u);
      for (const auto& s : frame.imu) {
        yaw_integrated += s.gyro_rad_s.z() / noise.imu_rate_hz;
        EXPECT_NEAR(s.accel_m_s2.z(), 9.80665, 1e-3);  // level motion: gravity only on z
      }
      // Rotation between consecutive frames matches the integrated gyro.
      double dyaw = 0;
      for (const auto& s : frame.imu) dyaw += s.gyro_rad_s.z() / noise.imu_rate_hz;
      const double true_dyaw =
          std::remainder(Eigen::AngleAxisd((previous->inverse() * T_W_I).rotation()).angle() *
                             Eigen::AngleAxisd((previous->inverse() * T_W_I).rotation()).axis().z(),
                         2 * M_PI);
      max_step_error = std::max(max_step_error, std::abs(dyaw - true_dyaw));
    }
    samples += frame.imu.size();
    previous = T_W_I;
  }
  EXPECT_LT(max_step_error, 2e-3);
  const Pose turned = first->inverse() * *previous;
  EXPECT_NEAR(yaw_integrated, Eigen::AngleAxisd(turned.rotation()).angle(), 0.01);
  EXPECT_GT(yaw_integrated, 0.5);  // the corner turns the robot
  EXPECT_NEAR(static_cast<double>(samples) / (info.frame_count.value() - 1),
              noise.imu_rate_hz / info.nominal_rate_hz, 0.1);
}

TEST(SyntheticTest, BiasedImuAtRest) {
  SyntheticNoiseConfig noise;  // with noise and bias
  const auto path = std::filesystem::temp_directory_path() / "flatland_static_world.yaml";
  std::ofstream(path) << "name: static\ncamera: {}\n"
                         "trajectory: {waypoints: [[0, 0, 0]], static_frames: 31}\n"
                         "surfaces:\n  - {type: ground, min: [-5, -5], max: [5, 5]}\n";
  auto source = SyntheticSource::open(path.string(), noise, 0);
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_EQ((*source)->info().frame_count.value(), 31);
  Frame frame;
  Eigen::Vector3d mean_accel = Eigen::Vector3d::Zero(), mean_gyro = Eigen::Vector3d::Zero();
  int n = 0;
  while ((*source)->next(frame).value()) {
    for (const auto& s : frame.imu) mean_accel += s.accel_m_s2, mean_gyro += s.gyro_rad_s, ++n;
  }
  mean_accel /= n;
  mean_gyro /= n;
  EXPECT_NEAR(mean_accel.norm(), 9.80665, 0.05);
  EXPECT_NEAR(mean_gyro.norm(), noise.gyro_bias_rad_s, 1e-4);  // the bias shows at rest
  std::filesystem::remove(path);
}

TEST(SyntheticTest, BadWorldFilesNameTheProblem) {
  const auto path = std::filesystem::temp_directory_path() / "flatland_bad_world.yaml";
  std::ofstream(path) << "name: bad\ntrajectory: {waypoints: [[0, 0, 0], [1, 0, 0]]}\n"
                         "surfaces:\n  - {type: stairs, rise_m: 0.17}\n  - {type: box, min: [0, 0, "
                         "0], max: [1, 1, 1], colour: [1, 2, 3]}\n";
  const auto world = SyntheticWorld::load(path.string());
  ASSERT_FALSE(world.ok());
  const std::string& message = world.status().message();
  EXPECT_NE(message.find(":4: surfaces[0].origin: needs 3 numbers"), std::string::npos) << message;
  EXPECT_NE(
      message.find(":5: unknown key 'surfaces[1].colour' (did you mean 'surfaces[1].color'?)"),
      std::string::npos)
      << message;
  std::filesystem::remove(path);

  SourceConfig config;
  config.uri = "synthetic:no_such_world";
  config.worlds_dir = sourcePath("config/worlds");
  const auto missing = openSource(config, SyntheticNoiseConfig{});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no_such_world.yaml"), std::string::npos);
  config.uri = "bogus:thing";
  EXPECT_FALSE(openSource(config, SyntheticNoiseConfig{}).ok());
}

TEST(SyntheticTest, MaxFramesAndSourceUri) {
  SourceConfig config;
  config.uri = "synthetic:two_level";
  config.worlds_dir = sourcePath("config/worlds");
  config.max_frames = 4;
  auto source = openSource(config, SyntheticNoiseConfig{});
  ASSERT_TRUE(source.ok()) << source.status();
  Frame frame;
  int n = 0;
  double last_t = -1;
  while ((*source)->next(frame).value()) {
    EXPECT_GT(frame.timestamp_s, last_t);
    last_t = frame.timestamp_s;
    EXPECT_TRUE(frame.right_gray.empty());  // not asked for
    ++n;
  }
  EXPECT_EQ(n, 4);
}

TEST(SyntheticTest, FirstFrameStartsThereAndMaxFramesCountFromIt) {
  SourceConfig config;
  config.uri = "synthetic:two_level";
  config.worlds_dir = sourcePath("config/worlds");
  config.first_frame = 100;
  config.max_frames = 3;
  auto source = openSource(config, SyntheticNoiseConfig{});
  ASSERT_TRUE(source.ok()) << source.status();
  std::vector<int64_t> indices;
  for (Frame frame; (*source)->next(frame).value();) indices.push_back(frame.index);
  EXPECT_EQ(indices, (std::vector<int64_t>{100, 101, 102}));
  config.first_frame = -1;
  EXPECT_NE(config.validate().message().find("first_frame"), std::string::npos);
}

}  // namespace
}  // namespace flatland::sensors
