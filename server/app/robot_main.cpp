// flatland-robot: pushes a dataset over flatland-server's robot link (/robot) as a robot would,
// and prints the motion commands it receives. For tests and benchmarks, and the reference for
// writing a robot's bridge (docs/protocol.md, "Robot link").
//   flatland-robot --source KIND:PATH [--url ws://127.0.0.1:8080/robot] [--token T] [--ca-file F]
//                  [--realtime] [--max-frames N] [--png] [--jpeg-quality Q] [--name NAME]

#include <boost/program_options.hpp>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/app_config.h"
#include "app/flatland_home.h"
#include "app/internal/sensor_messages.h"
#include "core/log.h"
#include "flatland/client/robot_link.h"
#include "sensors/frame_source.h"

namespace {

namespace po = boost::program_options;
using namespace flatland;
using Clock = std::chrono::steady_clock;
constexpr int kExitUsage = 2, kExitFailed = 1;

struct Options {
  std::string url = "ws://127.0.0.1:8080/robot";
  std::string token, ca_file, source, name = "flatland-robot";
  int64_t max_frames = 0;
  bool realtime = false, png = false;
  int jpeg_quality = 90;
  double reconnect_s = 10;
};

int fail(const Status& status) {
  std::cerr << "flatland-robot: " << status.message() << "\n";
  return kExitFailed;
}

// Sends `frame`, reconnecting for up to options.reconnect_s when the link is gone.
Status pushWithReconnect(client::RobotLink& link, const v1::SensorFrame& frame,
                         const Options& options) {
  Status status = link.push(frame);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options.reconnect_s));
  while (!status.ok() && status.code() == StatusCode::kUnavailable && Clock::now() < deadline) {
    std::cerr << "flatland-robot: " << status.message() << "; reconnecting\n";
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    status = link.reconnect();
    if (status.ok()) status = link.push(frame);
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  po::options_description described("flatland-robot options");
  described.add_options()("help,h", "this help")(
      "url", po::value(&options.url)->value_name("URL"),
      "the server's robot link (ws:// or wss://HOST:PORT/robot)")(
      "token", po::value(&options.token)->value_name("T"),
      "the robot token (default: $FLATLAND_ROBOT_TOKEN)")(
      "ca-file", po::value(&options.ca_file)->value_name("FILE"),
      "wss://: the PEM certificates to trust (default: the system's)")(
      "source", po::value(&options.source)->value_name("KIND:PATH"),
      "the dataset to push: synthetic:NAME, 7scenes:DIR, tum:DIR, kitti:DIR, euroc:DIR, ...")(
      "max-frames", po::value(&options.max_frames)->value_name("N"), "stop after N frames")(
      "realtime", po::bool_switch(&options.realtime),
      "push at the recorded rate (default: as fast as the server takes them)")(
      "png", po::bool_switch(&options.png), "send colour and stereo images as PNG (lossless)")(
      "jpeg-quality", po::value(&options.jpeg_quality)->value_name("Q"), "JPEG quality 0..100")(
      "name", po::value(&options.name)->value_name("NAME"), "the robot's name")(
      "reconnect-s", po::value(&options.reconnect_s)->value_name("S"),
      "keep reconnecting this long when the link drops");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, described), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "flatland-robot: " << e.what() << "\n" << described;
    return kExitUsage;
  }
  if (vm.count("help")) {
    std::cout << described;
    return 0;
  }
  if (options.source.empty()) {
    std::cerr << "flatland-robot: --source KIND:PATH is required\n" << described;
    return kExitUsage;
  }
  if (options.jpeg_quality < 0 || options.jpeg_quality > 100 || options.max_frames < 0) {
    std::cerr << "flatland-robot: --jpeg-quality must be 0..100 and --max-frames >= 0\n";
    return kExitUsage;
  }
  if (options.token.empty()) {
    if (const char* token = std::getenv("FLATLAND_ROBOT_TOKEN")) options.token = token;
  }
  log::initStderr(log::Level::kWarn);

  app::AppConfig config;
  config.source.uri = options.source;
  config.source.max_frames = options.max_frames;
  app::resolveDataPaths(config);
  auto source = sensors::openSource(config.source, config.synthetic_noise);
  if (!source.ok()) return fail(source.status());
  const sensors::SourceInfo& info = (*source)->info();
  sensors::Frame frame;
  auto got = (*source)->next(frame);
  if (!got.ok()) return fail(got.status());
  if (!*got) return fail(notFound("source " + options.source + " has no frames"));
  auto sensors = app::internal::sensorInfoOf(info, frame, options.name);
  if (!sensors.ok()) return fail(sensors.status());
  client::ConnectOptions connect;
  connect.url = options.url;
  connect.token = options.token;
  connect.ca_file = options.ca_file;
  auto link = client::RobotLink::connect(connect, *sensors);
  if (!link.ok()) return fail(link.status());

  const app::internal::FrameEncoding encoding{.jpeg = !options.png,
                                              .jpeg_quality = options.jpeg_quality};
  const Clock::time_point start = Clock::now();
  const double first_stamp_s = frame.timestamp_s;
  int64_t frames = 0, errors = 0;
  while (*got) {
    if (options.realtime) {
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<Clock::duration>(
                      std::chrono::duration<double>(frame.timestamp_s - first_stamp_s)));
    }
    if (Status status =
            pushWithReconnect(**link, app::internal::sensorFrameOf(frame, info, encoding), options);
        !status.ok())
      return fail(status);
    ++frames;
    (void)(*link)->poll(std::chrono::milliseconds(0));
    for (const Status& error : (*link)->takeErrors()) {
      ++errors;
      std::cerr << "flatland-robot: the server refused a frame: " << error.message() << "\n";
    }
    got = (*source)->next(frame);
    if (!got.ok()) return fail(got.status());
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  nlohmann::json summary = {{"frames", frames},
                            {"seconds", seconds},
                            {"frame_rate_hz", seconds > 0 ? frames / seconds : 0.0},
                            {"uplink_bytes_per_frame",
                             frames > 0 ? static_cast<double>((*link)->bytesSent()) / frames : 0.0},
                            {"commands", (*link)->commandsReceived()},
                            {"errors", errors}};
  if ((*link)->command()) {
    summary["last_command"] = {
        {"stop", (*link)->command()->stop()},
        {"stop_reason", v1::StopReason_Name((*link)->command()->stop_reason())}};
  }
  std::cout << summary.dump() << "\n";
  return 0;
}
