#include "app/sim_robot.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <deque>

#include "app/internal/sensor_messages.h"
#include "app/sim_body.h"
#include "app/sim_imu.h"
#include "core/log.h"
#include "core/threads.h"
#include "flatland/client/robot_link.h"
#include "sensors/synthetic_source.h"

namespace flatland::app {
namespace {
using Clock = std::chrono::steady_clock;
constexpr auto kReconnectWait = std::chrono::milliseconds(200);

constexpr double kPoseHistory_s = 3;  // older estimates than this are anchored to the oldest

// The body's true poses at the source times of the frames it pushed, newest last.
using PoseHistory = std::deque<std::pair<double, planning::RobotState>>;

// Where the body was when it took the frame of source time `stamp_s` (the nearest kept).
const planning::RobotState& poseAt(const PoseHistory& history, double stamp_s) {
  auto nearest = history.begin();
  for (auto it = history.begin(); it != history.end(); ++it)
    if (std::abs(it->first - stamp_s) < std::abs(nearest->first - stamp_s)) nearest = it;
  return nearest->second;
}

// The command in the body's true frame: the carrot is followed relative to the pose the
// server estimated from one of its frames, anchored where the body was when it took that
// frame, as a robot that knows its pose only by odometry would: the server's tracking error
// moves the robot as it would a real one, its latency does not.
SimCommand simCommandOf(const v1::MotionCommand& command, const PoseHistory& history) {
  const planning::RobotState& body = history.back().second;
  SimCommand out;
  out.stop = command.stop();
  out.gait = static_cast<planning::Gait>(command.gait());
  out.speed_limit_m_s = command.speed_limit_m_s();
  v1::Waypoint estimated = command.estimated_pose();
  const planning::RobotState& then =
      command.has_estimated_pose() ? poseAt(history, command.estimated_pose_stamp_s()) : body;
  if (!command.has_estimated_pose()) {  // a carrot in the body's own W
    estimated.set_x(body.position_W.x());
    estimated.set_y(body.position_W.y());
    estimated.set_theta(body.theta_rad);
  }
  const Eigen::Vector2d estimated_W(estimated.x(), estimated.y());
  const double turn_rad = then.theta_rad - estimated.theta();
  const Eigen::Rotation2Dd estimated_to_true(turn_rad);
  for (const v1::Waypoint& w : command.carrot()) {
    const Eigen::Vector2d xy_W = then.position_W.head<2>() +
                                 estimated_to_true * (Eigen::Vector2d(w.x(), w.y()) - estimated_W);
    out.carrot_W.push_back({Eigen::Vector3d(xy_W.x(), xy_W.y(), w.z()), w.theta() + turn_rad});
  }
  return out;
}

v1::RobotFeedback::State feedbackOf(const v1::MotionCommand& command, bool moved) {
  if (!moved) return v1::RobotFeedback::STATE_BLOCKED;
  if (!command.stop()) return v1::RobotFeedback::STATE_EXECUTING;
  return command.stop_reason() == v1::STOP_REASON_GOAL_REACHED ? v1::RobotFeedback::STATE_REACHED
                                                               : v1::RobotFeedback::STATE_IDLE;
}

}  // namespace

struct SimRobot::World {
  std::unique_ptr<sensors::SyntheticSource> camera;  // renders the world from any pose
};

StatusOr<std::unique_ptr<SimRobot>> SimRobot::open(const std::string& world_file,
                                                   const sensors::SyntheticNoiseConfig& noise,
                                                   planning::RobotProfile robot) {
  auto world = std::make_unique<World>();
  ASSIGN_OR_RETURN(world->camera, sensors::SyntheticSource::open(world_file, noise, 0));
  return std::unique_ptr<SimRobot>(new SimRobot(std::move(robot), std::move(world)));
}

SimRobot::SimRobot(planning::RobotProfile robot, std::unique_ptr<World> world)
    : robot_(std::move(robot)), world_(std::move(world)) {}

SimRobot::~SimRobot() { stop(); }

void SimRobot::start(std::string url, std::string token, std::string ca_file) {
  thread_ = std::thread([this, url = std::move(url), token = std::move(token),
                         ca_file = std::move(ca_file)] { run(url, token, ca_file); });
}

void SimRobot::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
}

nlohmann::json SimRobot::statusJson() const {
  std::lock_guard lock(mutex_);
  return status_;
}

void SimRobot::run(const std::string& url, const std::string& token, const std::string& ca_file) {
  nameThisThread("fl-sim-robot");
  sensors::SyntheticSource& camera = *world_->camera;
  const sensors::SourceInfo& info = camera.info();
  SimBody body(camera.world(), robot_, camera.trajectory().T_W_B(0));
  const double period_s = 1.0 / info.nominal_rate_hz;
  // Standing for a frame before it starts: the first frame declares the IMU's rate.
  SimImu imu(camera.imuRateHz(), body.T_W_B(), -period_s);
  sensors::Frame frame;
  camera.render(body.T_W_B(), 0, 0, imu.advance(body.T_W_B(), 0), frame);
  auto sensors = internal::sensorInfoOf(info, frame, "sim:" + camera.world().spec().name);
  if (!sensors.ok()) {
    log::error("simulated robot: {}", sensors.status().message());
    return;
  }
  client::ConnectOptions connect;
  connect.url = url;
  connect.token = token;
  connect.ca_file = ca_file;
  std::unique_ptr<client::RobotLink> link;
  const internal::FrameEncoding encoding;  // JPEG colour, as a robot on a real link
  const Clock::time_point start = Clock::now();
  Clock::time_point last = start;
  int64_t frames = 0;
  double t_s = 0;       // of the newest frame rendered
  PoseHistory history;  // the body's pose at each frame's time
  while (!stopping_) {
    if (!link) {
      auto connected = client::RobotLink::connect(connect, *sensors);
      if (!connected.ok()) {
        log::warn("simulated robot: {}; retrying", connected.status().message());
        std::this_thread::sleep_for(kReconnectWait);
        continue;
      }
      link = std::move(*connected);
      log::info("simulated robot: on the robot link at {}", url);
    }
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>(frames * period_s)));
    const Clock::time_point now = Clock::now();
    const double dt_s = std::chrono::duration<double>(now - last).count();
    last = now;
    Status status = link->poll(std::chrono::milliseconds(0)).status();
    v1::MotionCommand command;
    command.set_stop(true);
    if (link->command()) command = *link->command();
    history.emplace_back(t_s, body.state());  // where the previous frame was taken
    while (history.front().first < t_s - kPoseHistory_s) history.pop_front();
    const int64_t collisions = body.collisions();
    const bool moved = body.step(simCommandOf(command, history), dt_s);
    if (body.collisions() > collisions) {
      const planning::RobotState& at = body.state();
      log::info(
          "simulated robot: blocked at ({:.2f}, {:.2f}, {:.2f}) heading {:.2f} rad in {} "
          "(plan {})",
          at.position_W.x(), at.position_W.y(), at.position_W.z(), at.theta_rad,
          planning::gaitName(static_cast<planning::Gait>(command.gait())), command.plan_id());
    }
    t_s = std::chrono::duration<double>(now - start).count();
    camera.render(body.T_W_B(), t_s, frames, imu.advance(body.T_W_B(), t_s), frame);
    if (status.ok()) status = link->push(internal::sensorFrameOf(frame, info, encoding));
    v1::RobotFeedback feedback;
    feedback.set_state(feedbackOf(command, moved));
    feedback.set_plan_id(command.plan_id());
    feedback.set_collisions(static_cast<uint64_t>(body.collisions()));
    if (status.ok()) status = link->sendFeedback(feedback);
    if (!status.ok()) {
      log::warn("simulated robot: {}; reconnecting", status.message());
      link.reset();
    }
    ++frames;
    const planning::RobotState& s = body.state();
    std::lock_guard lock(mutex_);
    status_ = {{"pose", {s.position_W.x(), s.position_W.y(), s.position_W.z(), s.theta_rad}},
               {"collisions", body.collisions()},
               {"frames", frames},
               {"frame_rate_hz", t_s > 0 ? frames / t_s : 0.0},
               {"commands", link ? link->commandsReceived() : 0}};
  }
}

}  // namespace flatland::app
