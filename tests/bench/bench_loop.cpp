// The closed loop over loopback, timed as a robot sees it: a real flatland-server with
// --source robot, and this process as both the robot (pushing the flat world's frames at
// 30 Hz on the robot link and reading its motion commands) and the operator (holding a
// joystick, turned to a new direction every second). Prints
// - operator command -> robot: from a teleop command with a new direction to the first
//   motion command of the plan answering it;
// - frame -> command: from a frame pushed to the first motion command whose estimated pose is
//   that frame's (frame in, decoded, odometry, the robot's pose, the carrot out; the map and
//   plans follow asynchronously, and their stage times are printed beside);
// then the simulated robot on sim:two_level: the camera rate it achieves standing and
// walking, against the world's 30 Hz.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "app/internal/sensor_messages.h"
#include "flatland/client/client.h"
#include "flatland/client/robot_link.h"
#include "sensors/frame_source.h"
#include "server_process.h"
#include "teleop_commands.h"

namespace {

using namespace std::chrono_literals;
using flatland::testing::ServerProcess;
using Clock = std::chrono::steady_clock;
namespace v1 = flatland::v1;
namespace app = flatland::app;
namespace sensors = flatland::sensors;

constexpr double kRateHz = 30;
constexpr int kFrames = 900;  // 30 s of the flat world's camera

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1,
                         static_cast<size_t>(p * static_cast<double>(values.size())))];
}

std::vector<std::string> serverArgs(const std::string& source) {
  return {"--set",
          "source.uri=" + source,
          "--set",
          "service.control_token=driver",
          "--set",
          "service.robot_token=robot",
          "--set",
          std::string("planning.robot_profile=") + FLATLAND_SOURCE_DIR + "/config/robots/rhex.yaml",
          "--set",
          std::string("source.worlds_dir=") + FLATLAND_SOURCE_DIR + "/config/worlds"};
}

nlohmann::json status(const ServerProcess& server) {
  return nlohmann::json::parse(server.get("/api/v1/status"));
}

struct Latencies {
  std::vector<double> command_ms, frame_ms;
  double achieved_hz = 0;
};

Latencies robotLink() {
  ServerProcess server("flat", 0, serverArgs("robot"), "bench_loop_robot");
  if (server.port() == 0) {
    std::fprintf(stderr, "bench_loop: the server did not start\n");
    std::exit(1);
  }
  sensors::SourceConfig world;
  world.uri = "synthetic:flat";
  world.worlds_dir = std::string(FLATLAND_SOURCE_DIR) + "/config/worlds";
  world.max_frames = kFrames;
  auto source = sensors::openSource(world, sensors::SyntheticNoiseConfig{});
  sensors::Frame frame;
  if (!source.ok() || !*(*source)->next(frame)) {
    std::fprintf(stderr, "bench_loop: the flat world does not open\n");
    std::exit(1);
  }
  auto sensors_info = app::internal::sensorInfoOf((*source)->info(), frame, "bench-robot");
  if (!sensors_info.ok()) {
    std::fprintf(stderr, "bench_loop: %s\n", sensors_info.status().message().c_str());
    std::exit(1);
  }
  flatland::client::ConnectOptions robot_options;
  robot_options.url = "ws://127.0.0.1:" + std::to_string(server.port()) + "/robot";
  robot_options.token = "robot";
  auto link = flatland::client::RobotLink::connect(robot_options, *sensors_info);
  flatland::client::ConnectOptions operator_options;
  operator_options.url = server.wsUrl();
  auto driver = flatland::client::Client::connect(operator_options);
  if (!link.ok() || !driver.ok()) {
    std::fprintf(stderr, "bench_loop: the robot or the operator could not connect\n");
    std::exit(1);
  }
  const app::internal::FrameEncoding encoding;  // JPEG colour, as the simulated robot sends
  Latencies out;
  std::map<double, Clock::time_point> pushed_at;  // by frame timestamp
  double last_stamp_s = -1;
  bool turn_pending = false;  // the newest direction's command, unanswered
  Clock::time_point turned_at;
  uint64_t answer_plan_id = 0;  // the plan the operator got for it (0: none yet)
  uint64_t plan_before_turn = 0;
  int turns = 0;
  const Clock::time_point start = Clock::now();
  Clock::time_point next_teleop = start;
  int64_t pushed = 0;
  for (bool more = true; more;) {
    const Clock::time_point due =
        start + std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(static_cast<double>(pushed) / kRateHz));
    while (Clock::now() < due) {
      // The operator learns which plan answers the turn; the robot reads its commands as they
      // come.
      (void)(*driver)->poll(0ms);
      const auto& plan = (*driver)->lastPlan();
      if (turn_pending && answer_plan_id == 0 && plan && plan->plan_id() != plan_before_turn)
        answer_plan_id = plan->plan_id();
      (void)(*link)->poll(1ms);
      const auto& command = (*link)->command();
      if (!command || command->stop()) continue;
      const Clock::time_point now = Clock::now();
      if (command->estimated_pose_stamp_s() != last_stamp_s) {
        last_stamp_s = command->estimated_pose_stamp_s();
        if (const auto it = pushed_at.find(last_stamp_s); it != pushed_at.end())
          out.frame_ms.push_back(ms(now - it->second));
      }
      if (turn_pending && answer_plan_id != 0 && command->plan_id() == answer_plan_id) {
        out.command_ms.push_back(ms(now - turned_at));
        turn_pending = false;
        answer_plan_id = 0;
      }
    }
    pushed_at[frame.timestamp_s] = Clock::now();
    if (!(*link)->push(app::internal::sensorFrameOf(frame, (*source)->info(), encoding)).ok())
      break;
    ++pushed;
    v1::RobotFeedback feedback;
    feedback.set_state(v1::RobotFeedback::STATE_EXECUTING);
    (void)(*link)->sendFeedback(feedback);
    // The operator: the joystick held (5 commands a second), turned every second.
    if (Clock::now() >= next_teleop) {
      const bool turn = pushed >= 30 && pushed % 30 < 6 && !turn_pending;
      if (turn) ++turns;
      const double direction_rad = (turns % 2 == 0 ? 1 : -1) * 0.3;
      if (turn) {
        const auto& plan = (*driver)->lastPlan();
        plan_before_turn = plan ? plan->plan_id() : 0;
      }
      if ((*driver)->sendTeleop(flatland::testing::joystick("driver", direction_rad, 0.5)).ok() &&
          turn) {
        turned_at = Clock::now();
        turn_pending = true;
      }
      next_teleop = Clock::now() + 200ms;
    }
    more = *(*source)->next(frame);
  }
  out.achieved_hz =
      static_cast<double>(pushed) / std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

// The simulated robot's camera rate on sim:two_level, standing for 10 s, then walking for
// 10 s with the joystick held ahead.
std::pair<double, double> simCameraRates() {
  ServerProcess server("two_level", 0, serverArgs("sim:two_level"), "bench_loop_sim");
  if (server.port() == 0) {
    std::fprintf(stderr, "bench_loop: the sim server did not start\n");
    std::exit(1);
  }
  auto rateOver = [&](std::chrono::seconds span, flatland::client::Client* driver) {
    const nlohmann::json from = status(server);
    const Clock::time_point start = Clock::now();
    while (Clock::now() - start < span) {
      if (driver) {
        (void)driver->sendTeleop(flatland::testing::joystick("driver", 0, 0.5));
        const Clock::time_point until = Clock::now() + 200ms;
        while (Clock::now() < until) (void)driver->poll(20ms);
      } else {
        std::this_thread::sleep_for(200ms);
      }
    }
    const nlohmann::json to = status(server);
    const double frames =
        to["sim_robot"]["frames"].get<double>() - from["sim_robot"]["frames"].get<double>();
    return frames / std::chrono::duration<double>(Clock::now() - start).count();
  };
  for (int i = 0; i < 300 && status(server)["robot_link"]["state"] != "online"; ++i)
    std::this_thread::sleep_for(100ms);
  const double standing_hz = rateOver(10s, nullptr);
  flatland::client::ConnectOptions options;
  options.url = server.wsUrl();
  auto driver = flatland::client::Client::connect(options);
  const double walking_hz = driver.ok() ? rateOver(10s, driver->get()) : NAN;
  return {standing_hz, walking_hz};
}

}  // namespace

int main() {
  std::printf("bench_loop: on %u cores, over loopback\n", std::thread::hardware_concurrency());
  const Latencies loop = robotLink();
  const auto [standing_hz, walking_hz] = simCameraRates();
  std::printf(
      "\nThe robot: the flat world's frames pushed at %.0f Hz for %.0f s (achieved %.1f Hz), "
      "its commands read as they come; the operator: a joystick held at 5 commands a second, "
      "turned every second. Motion commands go out at 10 Hz: both latencies include the wait "
      "for the next one (50 ms on average).\n\n"
      "| measure | samples | p50 ms | p95 ms |\n|---|---|---|---|\n"
      "| operator command -> first motion command of its plan | %zu | %.1f | %.1f |\n"
      "| frame pushed -> first motion command from its pose | %zu | %.1f | %.1f |\n\n"
      "Simulated robot on sim:two_level (world camera 30 Hz): %.1f Hz standing, %.1f Hz "
      "walking.\n",
      kRateHz, kFrames / kRateHz, loop.achieved_hz, loop.command_ms.size(),
      percentile(loop.command_ms, 0.5), percentile(loop.command_ms, 0.95), loop.frame_ms.size(),
      percentile(loop.frame_ms, 0.5), percentile(loop.frame_ms, 0.95), standing_hz, walking_hz);
  return 0;
}
