// The robot link on the real server (--source robot): a robot's frames map as the file replay
// of the same frames does; bad robots and bad frames are refused naming what was wrong; a
// silent robot is cut off and shown offline, and comes back on the same map.
#include "flatland/client/robot_link.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "app/internal/sensor_messages.h"
#include "flatland/client/client.h"
#include "mapping/map_file.h"
#include "run_binary.h"
#include "sensors/frame_source.h"
#include "sensors/image_codec.h"
#include "server_process.h"
#include "teleop_commands.h"
#include "test_data.h"

namespace flatland {
namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kToken = "robot-secret";

std::vector<std::string> robotServerArgs(std::vector<std::string> more = {}) {
  std::vector<std::string> args = {"--set", "source.uri=robot",
                                   "--set", std::string("service.robot_token=") + kToken,
                                   "--set", "source.realtime=false"};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

std::string robotUrl(const testing::ServerProcess& server) {
  return "ws://127.0.0.1:" + std::to_string(server.port()) + "/robot";
}

client::ConnectOptions robotOptions(const testing::ServerProcess& server,
                                    const std::string& token = kToken) {
  client::ConnectOptions options;
  options.url = robotUrl(server);
  options.token = token;
  return options;
}

nlohmann::json status(const testing::ServerProcess& server) {
  return nlohmann::json::parse(server.get("/api/v1/status"));
}

// Polls the server's status until `done` holds (or 60 s pass); the last status.
template <typename Done>
nlohmann::json waitForStatus(const testing::ServerProcess& server, Done done) {
  nlohmann::json last = status(server);
  for (int i = 0; i < 600 && !done(last); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    last = status(server);
  }
  return last;
}

// A small RGB-D robot: a 64x48 camera with millimetre depth.
v1::SensorInfo smallRobot() {
  v1::SensorInfo info;
  info.set_robot_name("test-robot");
  v1::CameraIntrinsics* camera = info.mutable_camera();
  camera->set_width(64);
  camera->set_height(48);
  camera->set_fx(50);
  camera->set_fy(50);
  camera->set_cx(32);
  camera->set_cy(24);
  info.set_depth_scale_m(0.001);
  info.set_frame_rate_hz(30);
  return info;
}

// A frame of smallRobot(): a grey wall 1.5 m ahead, `width` x `height` pixels.
v1::SensorFrame wallFrame(double timestamp_s, int width = 64, int height = 48) {
  ColorImage color(width, height);
  DepthImage depth(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const auto v = static_cast<uint8_t>((x * 7 + y * 13) % 256);
      color.at(x, y) = {v, v, v};
      depth.at(x, y) = 1.5f;
    }
  v1::SensorFrame frame;
  frame.set_timestamp_s(timestamp_s);
  frame.set_color(sensors::encodePng(color));
  frame.set_depth(sensors::encodeDepth16Png(depth, 1000.0));
  return frame;
}

// Polls `link` until the server has reported `count` errors (or 10 s pass).
std::vector<Status> waitForErrors(client::RobotLink& link, size_t count) {
  std::vector<Status> errors;
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (errors.size() < count && Clock::now() < deadline) {
    EXPECT_TRUE(link.poll(std::chrono::milliseconds(100)).ok());
    for (Status& error : link.takeErrors()) errors.push_back(std::move(error));
  }
  return errors;
}

std::vector<Eigen::Vector3d> readTumPositions(const std::string& path) {
  std::vector<Eigen::Vector3d> positions;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double stamp = 0;
    Eigen::Vector3d t;
    fields >> stamp >> t.x() >> t.y() >> t.z();
    positions.push_back(t);
  }
  return positions;
}

std::map<Label, int> labelCounts(const mapping::PolygonMap& map) {
  std::map<Label, int> counts;
  for (const auto& [key, cell] : map.cells())
    for (const auto& polygon : cell.polygons) ++counts[polygon.label];
  return counts;
}

TEST(RobotLinkTest, PushedSevenScenesFramesMapAsTheFileReplayOfThemDoes) {
  FLATLAND_REQUIRE_DATA();
  const std::string source = "7scenes:" + testing::dataPath("rgbd/7scenes-redkitchen-dev");
  const std::string dir = std::string(FLATLAND_BINARY_DIR) + "/robot_link_test";
  std::filesystem::create_directories(dir);
  constexpr int kFrames = 150;
  const auto replay =
      testing::runBinary("flatland-server", "--headless --max-frames " + std::to_string(kFrames) +
                                                " --source " + source + " --trajectory " + dir +
                                                "/file.txt --save-map " + dir + "/file.flmap");
  ASSERT_EQ(replay.exit_code, 0) << replay.output;

  testing::ServerProcess server(
      "flat", 0,
      robotServerArgs({"--trajectory", dir + "/robot.txt", "--save-map", dir + "/robot.flmap"}));
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(status(server)["robot_link"]["state"], "offline");
  // Lossless images (PNG) at the recording's 30 Hz, as a robot would send them.
  const auto robot = testing::runBinary(
      "flatland-robot", "--url " + robotUrl(server) + " --token " + kToken + " --source " + source +
                            " --max-frames " + std::to_string(kFrames) + " --realtime --png");
  ASSERT_EQ(robot.exit_code, 0) << robot.output;
  const nlohmann::json sent = nlohmann::json::parse(robot.output.substr(robot.output.find('{')));
  EXPECT_EQ(sent["frames"], kFrames);
  EXPECT_EQ(sent["errors"], 0);
  EXPECT_GT(sent["commands"].get<int>(), 0);
  const nlohmann::json done = waitForStatus(
      server, [](const nlohmann::json& s) { return s["frames_processed"] == kFrames; });
  ASSERT_EQ(done["frames_processed"], kFrames);
  EXPECT_EQ(done["frames_dropped"], 0);
  EXPECT_EQ(done["robot_link"]["frames_dropped"], 0);
  EXPECT_EQ(done["robot_link"]["frames_rejected"], 0);
  const double uplink = done["robot_link"]["uplink_bytes_per_frame"].get<double>();
  std::cout << "uplink: " << uplink << " bytes per frame (PNG colour + 16-bit PNG depth)\n";
  EXPECT_GT(uplink, 0);
  ASSERT_EQ(server.stop(), 0);

  const auto expected = readTumPositions(dir + "/file.txt");
  const auto actual = readTumPositions(dir + "/robot.txt");
  ASSERT_EQ(expected.size(), actual.size());
  ASSERT_EQ(expected.size(), static_cast<size_t>(kFrames));
  double worst_m = 0;
  for (size_t i = 0; i < expected.size(); ++i)
    worst_m = std::max(worst_m, (expected[i] - actual[i]).norm());
  EXPECT_LT(worst_m, 0.001) << "the robot link's trajectory departs from the file replay's";
  const auto file_map = mapping::loadMap(dir + "/file.flmap", mapping::MappingConfig{});
  const auto robot_map = mapping::loadMap(dir + "/robot.flmap", mapping::MappingConfig{});
  ASSERT_TRUE(file_map.ok() && robot_map.ok());
  EXPECT_NEAR(static_cast<double>(robot_map->polygonCount()),
              static_cast<double>(file_map->polygonCount()), 0.01 * file_map->polygonCount());
  EXPECT_EQ(labelCounts(*robot_map), labelCounts(*file_map));
}

TEST(RobotLinkTest, RobotsWithoutTheTokenOrBesideAnotherOrWithBadSensorsAreRefused) {
  testing::ServerProcess server("flat", 0, robotServerArgs());
  ASSERT_GT(server.port(), 0);
  auto wrong = client::RobotLink::connect(robotOptions(server, "wrong"), smallRobot());
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.status().code(), StatusCode::kPermissionDenied) << wrong.status().message();

  v1::SensorInfo no_camera = smallRobot();
  no_camera.mutable_camera()->set_width(0);
  auto bad = client::RobotLink::connect(robotOptions(server), no_camera);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("sensor_info.camera"), std::string::npos)
      << bad.status().message();
  v1::SensorInfo both = smallRobot();
  both.set_stereo_baseline_m(0.1);
  bad = client::RobotLink::connect(robotOptions(server), both);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("exactly one of depth_scale_m"), std::string::npos)
      << bad.status().message();

  auto robot = client::RobotLink::connect(robotOptions(server), smallRobot());
  ASSERT_TRUE(robot.ok()) << robot.status().message();
  ASSERT_TRUE((*robot)->command().has_value());
  EXPECT_TRUE((*robot)->command()->stop());
  EXPECT_EQ((*robot)->command()->stop_reason(), v1::STOP_REASON_NO_PLAN);
  EXPECT_EQ(status(server)["robot_link"]["state"], "online");
  auto second = client::RobotLink::connect(robotOptions(server), smallRobot());
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.status().message().find("a robot is already connected"), std::string::npos)
      << second.status().message();
  EXPECT_GE(status(server)["robot_link"]["connects"].get<int>(), 1);
}

TEST(RobotLinkTest, BadFramesGetAnErrorNamingTheFieldAndTheLinkGoesOn) {
  testing::ServerProcess server("flat", 0, robotServerArgs());
  ASSERT_GT(server.port(), 0);
  auto robot = client::RobotLink::connect(robotOptions(server), smallRobot());
  ASSERT_TRUE(robot.ok()) << robot.status().message();
  client::RobotLink& link = **robot;
  ASSERT_TRUE(link.push(wallFrame(1.0)).ok());

  v1::SensorFrame earlier = wallFrame(0.5);  // not after the previous frame
  v1::SensorFrame undecodable = wallFrame(2.0);
  undecodable.set_depth("not a PNG");
  v1::SensorFrame wrong_size = wallFrame(3.0, 32, 24);
  v1::SensorFrame nan_imu = wallFrame(4.0);
  v1::ImuReading* reading = nan_imu.add_imu();
  reading->set_timestamp_s(3.9);
  reading->mutable_gyro_rad_s()->set_x(std::numeric_limits<double>::quiet_NaN());
  v1::SensorFrame bad_pose = wallFrame(5.0);
  bad_pose.mutable_odometry_t_w_b()->mutable_rotation()->set_w(2.0);
  for (const v1::SensorFrame* frame : {&earlier, &undecodable, &wrong_size, &nan_imu, &bad_pose})
    ASSERT_TRUE(link.push(*frame).ok());
  const std::vector<Status> errors = waitForErrors(link, 5);
  ASSERT_EQ(errors.size(), 5u);
  std::string all;
  for (const Status& e : errors) all += e.message() + "\n";
  for (const char* field : {"sensor_frame.timestamp_s", "sensor_frame.depth: does not decode",
                            "sensor_frame.color: 32x24, the declared camera is 64x48",
                            "sensor_frame.imu[0].gyro_rad_s: not finite",
                            "sensor_frame.odometry_t_w_b.rotation: not a unit quaternion"})
    EXPECT_NE(all.find(field), std::string::npos) << "no error names " << field << ":\n" << all;

  // The link goes on: a good frame after them is processed.
  ASSERT_TRUE(link.push(wallFrame(6.0)).ok());
  const nlohmann::json after =
      waitForStatus(server, [](const nlohmann::json& s) { return s["frames_processed"] == 2; });
  EXPECT_EQ(after["frames_processed"], 2);
  EXPECT_EQ(after["robot_link"]["frames_rejected"], 5);
  EXPECT_EQ(after["robot_link"]["state"], "online");
}

TEST(RobotLinkTest, ASilentRobotIsCutOffShownOfflineAndComesBackOnTheSameSensorsOnly) {
  testing::ServerProcess server("flat", 0,
                                robotServerArgs({"--set", "service.robot_timeout_ms=300"}));
  ASSERT_GT(server.port(), 0);
  auto robot = client::RobotLink::connect(robotOptions(server), smallRobot());
  ASSERT_TRUE(robot.ok()) << robot.status().message();
  ASSERT_TRUE((*robot)->push(wallFrame(1.0)).ok());
  // It sends nothing more.
  const nlohmann::json offline = waitForStatus(
      server, [](const nlohmann::json& s) { return s["robot_link"]["state"] == "offline"; });
  EXPECT_EQ(offline["robot_link"]["state"], "offline");
  EXPECT_NE(offline["robot_link"]["offline_reason"].get<std::string>().find("silent for over 300"),
            std::string::npos)
      << offline["robot_link"].dump();
  const std::string metrics = server.get("/metrics");
  EXPECT_NE(metrics.find("robot_link_timeouts_total 1"), std::string::npos) << metrics;

  v1::SensorInfo other = smallRobot();
  other.mutable_camera()->set_width(128);
  auto changed = client::RobotLink::connect(robotOptions(server), other);
  ASSERT_FALSE(changed.ok());
  EXPECT_NE(changed.status().message().find("differs from the sensors this map is built on"),
            std::string::npos)
      << changed.status().message();
  ASSERT_TRUE((*robot)->reconnect().ok());
  ASSERT_TRUE((*robot)->push(wallFrame(2.0)).ok());
  const nlohmann::json back =
      waitForStatus(server, [](const nlohmann::json& s) { return s["frames_processed"] == 2; });
  EXPECT_EQ(back["frames_processed"], 2);
  EXPECT_EQ(back["robot_link"]["connects"], 2);
}

// A frame of smallRobot() whose colour is a smooth gradient (JPEG keeps it to a few levels).
v1::SensorFrame gradientFrame(double timestamp_s) {
  v1::SensorFrame frame = wallFrame(timestamp_s);
  ColorImage color(64, 48);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      color.at(x, y) = {static_cast<uint8_t>(4 * x), static_cast<uint8_t>(5 * y), 128};
  frame.set_color(sensors::encodePng(color));
  return frame;
}

TEST(RobotLinkTest, ViewersWhoAskSeeTheRobotCameraDownscaledAtMostAtTheServersRate) {
  testing::ServerProcess server("flat", 0,
                                robotServerArgs({"--set", "streaming.camera_width_px=32", "--set",
                                                 "streaming.max_camera_rate_hz=5"}));
  ASSERT_GT(server.port(), 0);
  client::ConnectOptions view;
  view.url = server.wsUrl();
  auto watcher = client::Client::connect(view);
  auto other = client::Client::connect(view);
  ASSERT_TRUE(watcher.ok() && other.ok());
  EXPECT_NE(std::ranges::find((*watcher)->hello().capabilities(), "camera"),
            (*watcher)->hello().capabilities().end());
  ASSERT_TRUE((*watcher)->subscribe(0, v1::VIEW_MODE_HYBRID, std::nullopt, 30).ok());
  ASSERT_TRUE((*other)->subscribe(0, v1::VIEW_MODE_HYBRID).ok());
  auto robot = client::RobotLink::connect(robotOptions(server), smallRobot());
  ASSERT_TRUE(robot.ok()) << robot.status().message();

  // Frames 0.1 s apart (source time) until the watcher has seen five camera images.
  std::vector<v1::CameraImage> seen;
  int other_images = 0;
  for (int i = 0; i < 400 && seen.size() < 5; ++i) {
    ASSERT_TRUE((*robot)->push(gradientFrame(0.1 * i)).ok());
    const auto until = Clock::now() + std::chrono::milliseconds(50);
    while (Clock::now() < until) {
      auto message = (*watcher)->poll(std::chrono::milliseconds(10));
      if (message.ok() && message->has_camera_image()) seen.push_back(message->camera_image());
      auto ignored = (*other)->poll(std::chrono::milliseconds(0));
      if (ignored.ok() && ignored->has_camera_image()) ++other_images;
    }
  }
  ASSERT_EQ(seen.size(), 5u);
  EXPECT_EQ(other_images, 0) << "a viewer that did not ask got camera images";
  for (size_t k = 0; k < seen.size(); ++k) {
    const v1::CameraImage& image = seen[k];
    EXPECT_EQ(image.width(), 32u);
    EXPECT_EQ(image.height(), 24u);
    EXPECT_NEAR(image.stamp_s(), 0.1 * static_cast<double>(image.frame_index()), 1e-9);
    // At most 5 a second in the robot's own time, though the watcher asked for 30.
    if (k > 0) {
      EXPECT_GE(image.stamp_s() - seen[k - 1].stamp_s(), 0.2 - 1e-9);
    }
  }
  auto decoded = sensors::decodeColor(seen.back().jpeg(), "CameraImage.jpeg");
  ASSERT_TRUE(decoded.ok()) << decoded.status().message();
  ASSERT_EQ(decoded->width(), 32);
  // Each pixel is the mean of a 2x2 block of the gradient.
  double error = 0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x) {
      const Rgb8 p = decoded->at(x, y);
      error += std::abs(p.r - 4 * (2 * x + 0.5)) + std::abs(p.g - 5 * (2 * y + 0.5)) +
               std::abs(p.b - 128.0);
    }
  error /= 32 * 24 * 3;
  std::printf("camera image %u x %u, %zu bytes of JPEG, mean error %.2f levels\n",
              seen.back().width(), seen.back().height(), seen.back().jpeg().size(), error);
  EXPECT_LT(error, 4.0);
}

// Polls `link` (sending feedback, so it is not silent) until a command satisfies `wanted`, or
// 20 s pass; the last command.
template <typename Wanted>
std::optional<v1::MotionCommand> waitForCommand(client::RobotLink& link, Wanted wanted) {
  v1::RobotFeedback idle;
  idle.set_state(v1::RobotFeedback::STATE_IDLE);
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while (Clock::now() < deadline) {
    EXPECT_TRUE(link.sendFeedback(idle).ok());
    EXPECT_TRUE(link.poll(std::chrono::milliseconds(50)).ok());
    if (link.command() && wanted(*link.command())) break;
  }
  return link.command();
}

TEST(RobotLinkTest, TheLeaseHoldersPlanDrivesTheRobotUntilAStopOrTheDeadman) {
  testing::ServerProcess server(
      "flat", 0,
      robotServerArgs(
          {"--set", "service.control_token=driver", "--set",
           "planning.robot_profile=" + testing::sourcePath("config/robots/rhex.yaml")}));
  ASSERT_GT(server.port(), 0);
  // A robot on the flat world: it pushes 40 frames, so the map has ground under it.
  sensors::SourceConfig world;
  world.uri = "synthetic:flat";
  world.worlds_dir = testing::sourcePath("config/worlds");
  world.max_frames = 40;
  auto source = sensors::openSource(world, sensors::SyntheticNoiseConfig{});
  ASSERT_TRUE(source.ok()) << source.status().message();
  sensors::Frame frame;
  ASSERT_TRUE(*(*source)->next(frame));
  auto sensors = app::internal::sensorInfoOf((*source)->info(), frame, "flat-robot");
  ASSERT_TRUE(sensors.ok()) << sensors.status().message();
  ASSERT_TRUE(sensors->has_t_b_c());
  auto robot = client::RobotLink::connect(robotOptions(server), *sensors);
  ASSERT_TRUE(robot.ok()) << robot.status().message();
  client::RobotLink& link = **robot;
  const app::internal::FrameEncoding png{.jpeg = false, .jpeg_quality = 90};
  int frames = 0;
  do {
    ASSERT_TRUE(link.push(app::internal::sensorFrameOf(frame, (*source)->info(), png)).ok());
    ++frames;
  } while (*(*source)->next(frame));
  waitForStatus(server, [&](const nlohmann::json& s) { return s["frames_processed"] == frames; });
  EXPECT_EQ(link.command()->stop_reason(), v1::STOP_REASON_NO_PLAN);

  client::ConnectOptions viewer;
  viewer.url = server.wsUrl();
  auto driver = client::Client::connect(viewer);
  ASSERT_TRUE(driver.ok()) << driver.status().message();
  const v1::TeleopCommand forward = testing::joystick("driver", 0, 1.0);
  auto plan = (*driver)->teleop(forward, std::chrono::seconds(30));
  ASSERT_TRUE(plan.ok() && plan->has_value()) << plan.status().message();
  ASSERT_FALSE((*plan)->segments().empty());
  const auto moving = waitForCommand(link, [](const v1::MotionCommand& c) { return !c.stop(); });
  ASSERT_TRUE(moving && !moving->stop()) << "the robot was never told to move";
  EXPECT_EQ(moving->plan_id(), (*plan)->plan_id());
  EXPECT_EQ(moving->stop_reason(), v1::STOP_REASON_NONE);
  EXPECT_NE(moving->gait(), v1::GAIT_UNSPECIFIED);
  EXPECT_GT(moving->speed_limit_m_s(), 0);
  ASSERT_GT(moving->carrot_size(), 0);
  // The carrot is the plan's own waypoints.
  const v1::Waypoint& last = moving->carrot(moving->carrot_size() - 1);
  bool on_plan = false;
  for (const auto& segment : (*plan)->segments())
    for (const auto& w : segment.waypoints())
      on_plan |= std::abs(w.x() - last.x()) < 1e-9 && std::abs(w.y() - last.y()) < 1e-9;
  EXPECT_TRUE(on_plan);
  // With the pose the server tracks the robot at (the frames ended: it stands still there),
  // for a robot that follows the carrot by its own odometry.
  ASSERT_TRUE(moving->has_estimated_pose());
  for (int i = 0; i < 100 && !(*driver)->robotState(); ++i)
    (void)(*driver)->poll(std::chrono::milliseconds(50));
  ASSERT_TRUE((*driver)->robotState());
  const v1::Vec3& tracked = (*driver)->robotState()->t_w_b().translation();
  EXPECT_NEAR(moving->estimated_pose().x(), tracked.x(), 1e-6);
  EXPECT_NEAR(moving->estimated_pose().y(), tracked.y(), 1e-6);

  // The operator stops: the robot is told to stop at once, with the reason.
  v1::TeleopCommand stop;
  stop.set_control_token("driver");
  stop.set_stop(true);
  ASSERT_TRUE((*driver)->sendTeleop(stop).ok());
  auto stopped = waitForCommand(link, [](const v1::MotionCommand& c) { return c.stop(); });
  ASSERT_TRUE(stopped && stopped->stop());
  EXPECT_EQ(stopped->stop_reason(), v1::STOP_REASON_OPERATOR);

  // Driving again, then silence: the deadman stops the robot.
  plan = (*driver)->teleop(forward, std::chrono::seconds(30));
  ASSERT_TRUE(plan.ok() && plan->has_value()) << plan.status().message();
  ASSERT_TRUE(waitForCommand(link, [](const v1::MotionCommand& c) { return !c.stop(); }));
  stopped = waitForCommand(link, [](const v1::MotionCommand& c) { return c.stop(); });
  ASSERT_TRUE(stopped && stopped->stop());
  EXPECT_EQ(stopped->stop_reason(), v1::STOP_REASON_DEADMAN);
}

}  // namespace
}  // namespace flatland
