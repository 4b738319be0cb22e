// flatland-cli: talks to a running flatland-server.
//   flatland-cli [--url ws://127.0.0.1:8080/ws | wss://...] [--token T] [--ca-file F] COMMAND
//     status                                   server status (JSON)
//     plan --goal x,y,z [--aggressiveness A] [--json]
//     export --format ply|glb|flmap -o FILE    the current map
//     watch [--budget B] [--mode hybrid|schematic|actual] [--seconds S]

#include <boost/program_options.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "flatland/client/client.h"
#include "protocol/plan_json.h"

namespace {

namespace po = boost::program_options;
using namespace flatland;
constexpr int kExitUsage = 2, kExitFailed = 1;

const char* kUsage =
    "usage: flatland-cli [--url ws://127.0.0.1:8080/ws] [--token T] [--ca-file F] COMMAND "
    "[options]\n"
    "  --url wss://HOST:PORT/ws for a server with TLS; --ca-file: the PEM certificates to\n"
    "  trust (default: the system's)\n"
    "commands:\n"
    "  status                                  print the server status (JSON)\n"
    "  plan --goal x,y,z [--aggressiveness A] [--json]\n"
    "                                          plan from the robot's pose to a goal\n"
    "  export --format ply|glb|flmap -o FILE   save the current map\n"
    "  watch [--budget B] [--mode hybrid|schematic|actual] [--seconds S]\n"
    "                                          stream the map and print what arrives\n";

int fail(const Status& status) {
  std::cerr << "flatland-cli: " << status.message() << "\n";
  return kExitFailed;
}

// http://host:port (https:// for wss://) of the server the WebSocket URL names.
StatusOr<std::string> httpBase(const std::string& ws_url) {
  ASSIGN_OR_RETURN(const client::Url url, client::parseUrl(ws_url));
  return std::string(url.secure() ? "https://" : "http://") + url.host + ":" + url.port;
}

StatusOr<Eigen::Vector3d> parseGoal(const std::string& text) {
  Eigen::Vector3d goal;
  std::stringstream in(text);
  char comma1 = 0, comma2 = 0;
  if (!(in >> goal.x() >> comma1 >> goal.y() >> comma2 >> goal.z()) || comma1 != ',' ||
      comma2 != ',' || !in.eof() || !goal.allFinite())
    return invalidArgument("--goal must be x,y,z in metres (e.g. 3,0,0), not '" + text + "'");
  return goal;
}

int printPlan(const v1::Plan& plan, bool json) {
  if (json) {
    std::cout << protocol::planToJsonText(plan) << "\n";  // the REST API's schema
  } else {
    std::printf("%s: cost %.2f, %.1f ms (%s)\n", v1::PlanStatus_Name(plan.status()).c_str(),
                plan.total_cost(), plan.planning_time_ms(), plan.message().c_str());
    for (const auto& s : plan.segments()) {
      const auto& end = s.waypoints(s.waypoints_size() - 1);
      std::printf("  %-20s on %-16s cost %6.2f  to (%.2f, %.2f, %.2f)\n",
                  v1::Gait_Name(s.gait()).c_str(), v1::Label_Name(s.terrain()).c_str(), s.cost(),
                  end.x(), end.y(), end.z());
    }
  }
  return plan.status() == v1::PLAN_STATUS_SOLVED || plan.status() == v1::PLAN_STATUS_PARTIAL
             ? 0
             : kExitFailed;
}

int watch(client::Client& c, uint64_t budget, v1::ViewMode mode, double seconds) {
  if (Status s = c.subscribe(budget, mode); !s.ok()) return fail(s);
  const auto start = std::chrono::steady_clock::now();
  auto next_print = start;
  uint64_t bytes_at_print = c.bytesReceived();
  for (;;) {
    const auto now = std::chrono::steady_clock::now();
    if (seconds > 0 && now - start > std::chrono::duration<double>(seconds)) return 0;
    auto message = c.poll(std::chrono::milliseconds(200));
    if (!message.ok() && message.status().message().find("within") == std::string::npos)
      return fail(message.status());
    if (message.ok() && message->has_error()) std::cerr << message->error().message() << "\n";
    if (now >= next_print) {
      const auto& robot = c.robotState();
      std::printf("map v%lu%s  cells %zu  polygons %zu  points %zu  %.1f kB/s", c.map().version(),
                  c.map().complete() ? "" : "+", c.map().cellCount(), c.map().polygons().size(),
                  c.map().points().size(),
                  static_cast<double>(c.bytesReceived() - bytes_at_print) / 1000.0);
      if (robot && robot->has_t_w_b()) {
        const auto& t = robot->t_w_b().translation();
        std::printf("  robot (%.2f, %.2f, %.2f)%s", t.x(), t.y(), t.z(),
                    robot->stopped() ? " stopped" : "");
      }
      std::printf("\n");
      std::fflush(stdout);
      bytes_at_print = c.bytesReceived();
      next_print = now + std::chrono::seconds(1);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string url, token, ca_file, command, goal, format, output, mode_name;
  double aggressiveness = 0.5, seconds = 0;
  uint64_t budget = 0;
  bool json = false;
  po::options_description options("options");
  options.add_options()("help,h", "this help")(
      "url", po::value(&url)->default_value("ws://127.0.0.1:8080/ws"), "server WebSocket URL")(
      "token", po::value(&token), "view or control token")("ca-file", po::value(&ca_file),
                                                           "wss://: PEM certificates to trust")(
      "goal", po::value(&goal), "x,y,z")("aggressiveness", po::value(&aggressiveness), "in [0, 1]")(
      "json", po::bool_switch(&json))("format", po::value(&format), "ply|glb|flmap")(
      "output,o", po::value(&output), "file")("budget", po::value(&budget),
                                              "bytes per second, 0 unlimited")(
      "mode", po::value(&mode_name)->default_value("hybrid"), "hybrid|schematic|actual")(
      "seconds", po::value(&seconds), "stop watching after this long")(
      "command", po::value(&command), "status|plan|export|watch");
  po::positional_options_description positional;
  positional.add("command", 1);
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(options).positional(positional).run(),
              vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "flatland-cli: " << e.what() << "\n\n" << kUsage;
    return kExitUsage;
  }
  if (vm.count("help") || command.empty()) {
    std::cout << kUsage;
    return command.empty() && !vm.count("help") ? kExitUsage : 0;
  }
  const auto timeout = std::chrono::seconds(10);
  if (command == "status" || command == "export") {
    auto base = httpBase(url);
    if (!base.ok()) return fail(base.status());
    const std::string token_query = token.empty() ? "" : "token=" + token;
    std::string target = *base + "/api/v1/status" + (token.empty() ? "" : "?" + token_query);
    if (command == "export") {
      if (format != "ply" && format != "glb" && format != "flmap") {
        std::cerr << "flatland-cli: export needs --format ply|glb|flmap\n";
        return kExitUsage;
      }
      if (output.empty()) {
        std::cerr << "flatland-cli: export needs -o FILE\n";
        return kExitUsage;
      }
      target = *base + "/api/v1/map?format=" + format + (token.empty() ? "" : "&" + token_query);
    }
    auto body = client::httpGet(target, timeout, ca_file);
    if (!body.ok()) return fail(body.status());
    if (command == "status") {
      std::cout << *body;
      return 0;
    }
    std::ofstream out(output, std::ios::binary);
    out << *body;
    if (!out) return fail(unavailable("cannot write " + output));
    std::printf("%s: %zu bytes\n", output.c_str(), body->size());
    return 0;
  }
  if (command != "plan" && command != "watch") {
    std::cerr << "flatland-cli: unknown command '" << command << "'\n\n" << kUsage;
    return kExitUsage;
  }
  auto connected = client::Client::connect({url, token, timeout, ca_file});
  if (!connected.ok()) return fail(connected.status());
  client::Client& c = **connected;
  if (command == "plan") {
    auto goal_W = parseGoal(goal);
    if (!goal_W.ok()) {
      std::cerr << "flatland-cli: " << goal_W.status().message() << "\n";
      return kExitUsage;
    }
    auto plan = c.requestPlan(*goal_W, aggressiveness, std::chrono::seconds(30));
    if (!plan.ok()) return fail(plan.status());
    return printPlan(*plan, json);
  }
  v1::ViewMode mode = v1::VIEW_MODE_HYBRID;
  if (mode_name == "schematic") {
    mode = v1::VIEW_MODE_SCHEMATIC;
  } else if (mode_name == "actual") {
    mode = v1::VIEW_MODE_ACTUAL;
  } else if (mode_name != "hybrid") {
    std::cerr << "flatland-cli: --mode must be hybrid, schematic or actual\n";
    return kExitUsage;
  }
  return watch(c, budget, mode, seconds);
}
