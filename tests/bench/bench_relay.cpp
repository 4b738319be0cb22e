// The relay tier: viewers at 64 kB/s served by a flatland-relay from NATS JetStream, against
// the same viewers on flatland-server itself, both over loopback while synthetic:two_level
// plays at its recorded rate (26 s of mapping). Prints, per side and viewer count, the CPU the
// serving took (the relay process; the server's network thread, fl-network) and the viewers
// that makes per core, the bytes viewers got, the server's uplink into NATS, and the latency
// of a plan request and of a teleop command through a relay against direct.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <thread>
#include <vector>

#include "flatland/client/client.h"
#include "process_cpu.h"
#include "relay_processes.h"
#include "server_process.h"
#include "teleop_commands.h"
#include "viewer_swarm.h"

namespace {

using namespace std::chrono_literals;
using flatland::testing::cpuSeconds;
using flatland::testing::NatsServer;
using flatland::testing::RelayProcess;
using flatland::testing::ServerProcess;
using flatland::testing::ThreadCpu;
using flatland::testing::ViewerSwarm;
using Clock = std::chrono::steady_clock;
namespace v1 = flatland::v1;

constexpr int kFrames = 781;  // all of two_level
constexpr const char* kControlToken = "bench";
constexpr uint64_t kBudgetBytesPerS = 64000;

int64_t metric(const ServerProcess& server, const std::string& name) {
  const std::string text = server.get("/metrics");
  std::smatch m;
  if (!std::regex_search(text, m, std::regex("\\n" + name + " (\\d+)"))) return -1;
  return std::stoll(m[1]);
}

struct Side {
  double wall_s = 0, serving_cpu_s = 0;
  uint64_t viewer_bytes = 0;
  int64_t uplink_bytes = -1;  // relay side only
  int64_t frames_dropped = 0;
  double viewersPerCore(int viewers) const {
    return serving_cpu_s > 0 ? viewers / (serving_cpu_s / wall_s) : 0;
  }
};

std::vector<ViewerSwarm::Spec> viewers(int n) {
  return std::vector<ViewerSwarm::Spec>(static_cast<size_t>(n),
                                        {kBudgetBytesPerS, v1::VIEW_MODE_HYBRID, true});
}

// Viewers on `port` for the whole replay of `server`; `serving_cpu` is polled around it.
template <typename ServingCpu>
Side watchReplay(const ServerProcess& server, int port, int n, ServingCpu serving_cpu) {
  ViewerSwarm swarm(port, viewers(n));
  swarm.start();
  Side side;
  const auto start = Clock::now();
  const double cpu_at_start = serving_cpu();
  server.waitForFrames(kFrames, /*count_dropped=*/true);
  side.serving_cpu_s = serving_cpu() - cpu_at_start;
  side.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  for (uint64_t bytes : swarm.bytesPerViewer()) side.viewer_bytes += bytes;
  swarm.stop();
  side.frames_dropped = nlohmann::json::parse(server.get("/api/v1/status"))["frames_dropped"];
  return side;
}

double threadCpu(pid_t pid, const std::string& name) {
  ThreadCpu cpu(pid);
  cpu.poll();
  const auto by_name = cpu.byName();
  const auto it = by_name.find(name);
  return it == by_name.end() ? 0 : it->second;
}

std::vector<std::string> replay(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"--set", "source.realtime=true"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[static_cast<size_t>(p * static_cast<double>(values.size() - 1))];
}

// `ask(i)` for i = 0..requests-1, 5 a second, each returning the plan that answered it (or
// none): the latencies of those answered with a plan, and what the planner took of each.
template <typename Ask>
std::vector<double> latenciesMs(int requests, int& failed, std::vector<double>& planning_ms,
                                Ask ask) {
  std::vector<double> ms;
  for (int i = 0; i < requests; ++i) {
    const auto sent = Clock::now();
    const std::optional<v1::Plan> plan = ask(i);
    if (plan && plan->segments_size() > 0) {
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - sent).count());
      planning_ms.push_back(plan->planning_time_ms());
    } else {
      ++failed;
    }
    std::this_thread::sleep_until(sent + 200ms);
  }
  return ms;
}

// Plan requests (under service.plan_rate_limit_per_s), each to a goal of its own (none
// answered from the planner's cache).
std::vector<double> planLatenciesMs(const std::string& ws_url, int requests, int& failed) {
  auto client = flatland::client::Client::connect({ws_url, "", 10s, ""});
  if (!client.ok()) return {};
  std::vector<double> planning_ms;
  return latenciesMs(requests, failed, planning_ms, [&](int i) -> std::optional<v1::Plan> {
    auto plan = (*client)->requestPlan({1.5 + 0.05 * i, 0.02 * (i % 7), 0}, 0.5, 30s);
    if (!plan.ok()) return std::nullopt;
    return *plan;
  });
}

// Teleop commands, the joystick swung a little further each time (so none is answered from
// the planner's cache): from a command to the plan answering it.
std::vector<double> teleopLatenciesMs(const std::string& ws_url, int commands, int& failed,
                                      std::vector<double>& planning_ms) {
  auto client = flatland::client::Client::connect({ws_url, "", 10s, ""});
  if (!client.ok()) return {};
  return latenciesMs(commands, failed, planning_ms, [&](int i) -> std::optional<v1::Plan> {
    auto plan =
        (*client)->teleop(flatland::testing::joystick(kControlToken, 0.01 * i - 0.15, 0.5), 30s);
    if (!plan.ok() || !*plan) return std::nullopt;
    return **plan;
  });
}

void printLatencies(const char* what, const std::vector<double>& ms, int failed) {
  std::printf("| %s | %.1f ms | %.1f ms | %zu | %d |\n", what, percentile(ms, 0.5),
              percentile(ms, 0.95), ms.size(), failed);
}

}  // namespace

int main() {
  const std::string store =
      (std::filesystem::temp_directory_path() / "flatland_bench_relay_nats").string();
  std::printf(
      "| viewers (64 kB/s, hybrid) | side | serving CPU | viewers per core | "
      "bytes to viewers | server uplink to NATS | frames dropped "
      "|\n|---|---|---|---|---|---|---|\n");
  std::vector<double> direct_ms, relayed_ms, teleop_direct_ms, teleop_relayed_ms;
  int direct_failed = 0, relayed_failed = 0, teleop_direct_failed = 0, teleop_relayed_failed = 0;
  std::vector<double> teleop_planning_ms;  // of both sides: what the planner itself took
  for (const int n : {50, 200}) {
    Side direct;
    {
      ServerProcess server("two_level", kFrames, replay(), "bench_relay_direct");
      if (server.port() <= 0) return std::fprintf(stderr, "the server did not start\n"), 1;
      direct = watchReplay(server, server.port(), n,
                           [&] { return threadCpu(server.pid(), "fl-network"); });
    }
    Side relayed;
    {
      std::filesystem::remove_all(store);
      NatsServer nats(store, 0, "bench_relay");
      if (nats.port() <= 0) return std::fprintf(stderr, "nats-server did not start\n"), 1;
      ServerProcess server(
          "two_level", kFrames,
          replay({"--set", "relay.nats_url=" + nats.url(), "--set", "relay.robot_id=bench", "--set",
                  std::string("service.control_token=") + kControlToken}),
          "bench_relay_relayed");
      RelayProcess relay(nats.url(), "bench", "bench");
      if (server.port() <= 0 || relay.port() <= 0)
        return std::fprintf(stderr, "the server or the relay did not start\n"), 1;
      const pid_t relay_pid = relay.pid();
      relayed = watchReplay(server, relay.port(), n, [&] {
        return cpuSeconds("/proc/" + std::to_string(relay_pid) + "/stat");
      });
      relayed.uplink_bytes = metric(server, "flatland_relay_bytes_put_total");
      if (n == 200) {
        direct_ms = planLatenciesMs(server.wsUrl(), 30, direct_failed);
        relayed_ms = planLatenciesMs(relay.wsUrl(), 30, relayed_failed);
        teleop_direct_ms =
            teleopLatenciesMs(server.wsUrl(), 30, teleop_direct_failed, teleop_planning_ms);
        teleop_relayed_ms =
            teleopLatenciesMs(relay.wsUrl(), 30, teleop_relayed_failed, teleop_planning_ms);
      }
    }
    for (const auto& [name, side] :
         {std::pair<const char*, const Side&>{"server (fl-network)", direct},
          {"relay (whole process)", relayed}}) {
      std::printf(
          "| %d | %s | %.2f s in %.1f s | %.0f | %.1f MB | %s | %lld |\n", n, name,
          side.serving_cpu_s, side.wall_s, side.viewersPerCore(n),
          static_cast<double>(side.viewer_bytes) / 1e6,
          side.uplink_bytes < 0 ? "-" : (std::to_string(side.uplink_bytes / 1000) + " kB").c_str(),
          static_cast<long long>(side.frames_dropped));
    }
  }
  std::printf(
      "\n| plan request (goals 1.5-3 m ahead, 5 a second) | p50 | p95 | planned | "
      "failed |\n|---|---|---|---|---|\n");
  printLatencies("direct to the server", direct_ms, direct_failed);
  printLatencies("through a relay (NATS request-reply)", relayed_ms, relayed_failed);
  std::printf(
      "\n| teleop command to its plan (joystick, 5 a second) | p50 | p95 | planned | "
      "failed |\n|---|---|---|---|---|\n");
  printLatencies("direct to the server", teleop_direct_ms, teleop_direct_failed);
  printLatencies("through a relay (TeleopForward, RelayedMessage)", teleop_relayed_ms,
                 teleop_relayed_failed);
  std::printf("\nThe planner took %.1f ms (p50) of each teleop plan, %.1f ms at p95.\n",
              percentile(teleop_planning_ms, 0.5), percentile(teleop_planning_ms, 0.95));
  return 0;
}
