#include "app/command_line.h"

#include <boost/program_options.hpp>
#include <sstream>

namespace flatland::app {
namespace po = boost::program_options;
namespace {

po::options_description describeOptions(ServerOptions& o) {
  po::options_description options("Options");
  auto add = options.add_options();
  add("help,h", po::bool_switch(&o.help), "print this help and exit");
  add("version", po::bool_switch(&o.version), "print the version and exit");
  add("config", po::value(&o.config_path)->value_name("FILE"),
      "configuration file (default config/default.yaml)");
  add("set", po::value(&o.overrides)->composing()->value_name("KEY=VALUE"),
      "override one config value, e.g. --set mapping.cell_size_m=0.05 (repeatable)");
  add("source", po::value<std::string>()->value_name("KIND:PATH"),
      "frame source: synthetic:NAME, 7scenes:DIR, tum:DIR, kitti:DIR, euroc:DIR, "
      "middlebury:DIR, pcd:DIR, robot (the frames a robot pushes to /robot), sim:WORLD (a "
      "simulated robot in a synthetic world, driven over /robot), or none (serve a "
      "--load-map or --state-dir map alone)");
  add("max-frames", po::value<int64_t>()->value_name("N"), "stop after N frames");
  add("headless", po::bool_switch(&o.headless),
      "no server: replay as fast as possible, write the outputs, exit after the last frame");
  add("realtime", po::bool_switch(&o.realtime),
      "with --headless: replay at the recorded rate, dropping frames when behind (the "
      "real-time budget)");
  add("report", po::value<std::string>()->value_name("FILE"),
      "write per-stage timings, counters and peak memory as JSON");
  add("trace", po::value<std::string>()->value_name("FILE"),
      "write every frame's stage times, latency and memory as CSV (for benchmarks)");
  add("trajectory", po::value<std::string>()->value_name("FILE"),
      "write the estimated camera poses (TUM format), one per processed frame");
  add("ground-truth", po::value<std::string>()->value_name("FILE"),
      "write the source's ground-truth camera poses (TUM format), one per processed frame");
  add("save-map", po::value<std::string>()->value_name("FILE"),
      "write the final map (.flmap) when the replay ends or the server stops");
  add("load-map", po::value<std::string>()->value_name("FILE"), "start from a stored map (.flmap)");
  add("state-dir", po::value<std::string>()->value_name("DIR"),
      "persist the map in DIR (snapshot + journal); a restart with DIR restores it and resumes "
      "a replay (sets persistence.state_dir)");
  add("print-config", po::bool_switch(&o.print_config),
      "print the effective configuration as YAML and exit");
  return options;
}

// A YAML single-quoted scalar, so paths with ':' or '#' survive the override parser.
std::string yamlQuote(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

}  // namespace

StatusOr<ServerOptions> parseServerCommandLine(int argc, const char* const* argv) {
  ServerOptions o;
  const po::options_description options = describeOptions(o);
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(options).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    return invalidArgument(e.what());
  }
  o.config_given = !vm["config"].defaulted() && vm.count("config");
  if (vm.count("source")) o.source = vm["source"].as<std::string>();
  if (vm.count("report")) o.report_path = vm["report"].as<std::string>();
  if (vm.count("trace")) o.trace_path = vm["trace"].as<std::string>();
  if (vm.count("ground-truth")) o.ground_truth_path = vm["ground-truth"].as<std::string>();
  if (vm.count("trajectory")) o.trajectory_path = vm["trajectory"].as<std::string>();
  if (vm.count("save-map")) o.save_map_path = vm["save-map"].as<std::string>();
  if (vm.count("load-map")) o.load_map_path = vm["load-map"].as<std::string>();
  if (vm.count("state-dir")) o.state_dir = vm["state-dir"].as<std::string>();
  if (vm.count("max-frames")) {
    o.max_frames = vm["max-frames"].as<int64_t>();
    if (*o.max_frames < 0) return invalidArgument("--max-frames must be >= 0");
  }
  if (o.realtime && !o.headless) return invalidArgument("--realtime goes with --headless");
  if (o.headless && o.source == "robot")
    return invalidArgument(
        "--source robot needs the server for the robot to connect to: drop --headless");
  for (const auto& assignment : o.overrides) {
    if (assignment.find('=') == std::string::npos) {
      return invalidArgument("--set expects KEY=VALUE, got '" + assignment + "'");
    }
  }
  return o;
}

std::string serverUsage() {
  ServerOptions scratch;
  std::ostringstream out;
  out << "Usage: flatland-server [options]\n\n"
         "Flatland onboard server: camera frames in, semantic polygon map, plans and a\n"
         "compressed map stream out (HTTP and WebSocket on service.bind_address:port).\n\n"
      << describeOptions(scratch);
  return out.str();
}

std::vector<std::string> effectiveOverrides(const ServerOptions& options) {
  std::vector<std::string> overrides = options.overrides;
  if (options.source) overrides.push_back("source.uri=" + yamlQuote(*options.source));
  if (options.max_frames) {
    overrides.push_back("source.max_frames=" + std::to_string(*options.max_frames));
  }
  if (options.headless) {
    overrides.push_back(std::string("source.realtime=") + (options.realtime ? "true" : "false"));
  }
  if (options.state_dir)
    overrides.push_back("persistence.state_dir=" + yamlQuote(*options.state_dir));
  return overrides;
}

}  // namespace flatland::app
