// Load: the real flatland-server mapping a lap of synthetic:loop as fast as it can, alone and
// with 50 viewers at mixed budgets, a controller driving at 5 commands a
// second and a slow client that reads nothing, all over loopback. Prints the mapping
// throughput of both runs and their ratio, the server's memory, what the viewers received
// against their budgets, teleop-command-to-plan latency, and where the CPU went: the
// server's CPU time per frame by thread (named in the server) and the load process's.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>

#include "flatland/client/client.h"
#include "process_cpu.h"
#include "server_process.h"
#include "viewer_swarm.h"

namespace {

using namespace std::chrono_literals;
using flatland::testing::cpuSeconds;
using flatland::testing::ServerProcess;
using flatland::testing::ThreadCpu;
using flatland::testing::ViewerSwarm;
using Clock = std::chrono::steady_clock;
namespace v1 = flatland::v1;

constexpr int kViewers = 50;
constexpr int kLaps = 1;           // about 960 frames: a minute of mapping on 2 cores
constexpr int kDefaultRounds = 2;  // rounds of every kind of load

// The loop world, kLaps times round.
std::string writeWorlds() {
  const auto dir = std::filesystem::temp_directory_path() / "flatland_bench_load_worlds";
  std::filesystem::create_directories(dir);
  std::ifstream in(std::string(FLATLAND_SOURCE_DIR) + "/config/worlds/loop.yaml");
  std::string world((std::istreambuf_iterator<char>(in)), {});
  world = std::regex_replace(world, std::regex("closed: true"),
                             "closed: true\n  laps: " + std::to_string(kLaps));
  std::ofstream(dir / "loop.yaml") << world;
  return dir.string();
}

int64_t statusValue(const ServerProcess& server, const char* pointer) {
  const auto status = nlohmann::json::parse(server.get("/api/v1/status"));
  return status.value(nlohmann::json::json_pointer(pointer), int64_t{0});
}

// Resident memory of a process (VmRSS, or VmHWM for the peak), bytes.
int64_t processMemory(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(field + ":", 0) == 0) return std::stoll(line.substr(field.size() + 1)) * 1024;
  }
  return 0;
}

// What runs beside the server: viewers (and the slow client), the controller, both or none.
struct Load {
  const char* key;  // as --loads names it
  const char* name;
  bool viewers, controller;
};
constexpr Load kLoads[] = {{"none", "no load", false, false},
                           {"viewers", "50 viewers + slow client", true, false},
                           {"controller", "controller", false, true},
                           {"both", "50 viewers + slow client + controller", true, true}};

struct Run {
  const Load* load = nullptr;
  int64_t frames = 0;
  double seconds = 0, frames_per_s = 0;
  int64_t peak_rss_bytes = 0, rss_at_10s_bytes = 0, rss_end_bytes = 0;
  std::vector<double> teleop_ms;
  double budget_ratio_min = 0, budget_ratio_max = 0;
  uint64_t unlimited_bytes_min = 0;
  int64_t slow_dropped = 0, viewers_lost = 0;
  std::map<std::string, double> server_cpu_s;
  double load_process_cpu_s = 0;  // viewers, controller and this benchmark's polling
  // The planner's own accounts (wall ms, from /metrics): plans searched, answered from its
  // cache, and terrain decompositions.
  double plans = 0, plan_ms = 0, plan_cache_hits = 0, decompositions = 0, decompose_ms = 0;
};

// A sample's value in Prometheus text, 0 when absent.
double metricValue(const std::string& metrics, const std::string& sample) {
  std::smatch m;
  if (!std::regex_search(metrics, m, std::regex("\\n" + sample + " ([0-9.e+-]+)"))) return 0;
  return std::stod(m[1]);
}

std::vector<ViewerSwarm::Spec> mixedViewers() {
  std::vector<ViewerSwarm::Spec> specs;
  const v1::ViewMode modes[] = {v1::VIEW_MODE_HYBRID, v1::VIEW_MODE_SCHEMATIC,
                                v1::VIEW_MODE_ACTUAL};
  for (int i = 0; i < kViewers; ++i) {
    const uint64_t budget = i < 10 ? 0 : i < 30 ? 64000 : 16000;  // unlimited, 64 kB/s, 16 kB/s
    specs.push_back({budget, modes[i % 3], true});
  }
  specs.push_back({0, v1::VIEW_MODE_ACTUAL, /*reads=*/false});  // the slow client
  return specs;
}

Run run(const std::string& worlds, const Load& load) {
  Run r;
  r.load = &load;
  ServerProcess server("loop", 0,
                       {"--set", "source.realtime=false", "--set", "source.worlds_dir=" + worlds,
                        "--set", "service.control_token=driver"},
                       "bench_load");
  if (server.port() == 0) {
    std::fprintf(stderr, "bench_load: the server did not start\n");
    std::exit(1);
  }
  std::optional<ViewerSwarm> swarm;
  std::unique_ptr<flatland::client::Client> driver;
  if (load.viewers) {
    swarm.emplace(server.port(), mixedViewers());
    swarm->start();
  }
  if (load.controller) {
    auto connected = flatland::client::Client::connect({server.wsUrl(), "", 10s, ""});
    if (!connected.ok()) {
      std::fprintf(stderr, "bench_load: controller: %s\n", connected.status().toString().c_str());
      std::exit(1);
    }
    driver = std::move(*connected);
  }
  const int64_t total = statusValue(server, "/source/frame_count");
  const auto start = Clock::now();
  const double load_cpu_at_start_s = cpuSeconds("/proc/self/stat");
  ThreadCpu cpu(server.pid());
  std::vector<uint64_t> budget_bytes_at_10s;
  Clock::time_point budget_window_start;
  v1::TeleopCommand command;
  command.set_control_token("driver");
  command.set_aggressiveness(0.5);
  for (int i = 0;; ++i) {
    const auto tick = Clock::now();
    r.frames = statusValue(server, "/frames_processed");
    cpu.poll();
    if (r.frames >= total) break;
    r.rss_end_bytes = processMemory(server.pid(), "VmRSS");
    if (tick - start >= 10s && r.rss_at_10s_bytes == 0) r.rss_at_10s_bytes = r.rss_end_bytes;
    if (swarm && tick - start >= 10s && budget_bytes_at_10s.empty()) {
      budget_bytes_at_10s = swarm->bytesPerViewer();
      budget_window_start = tick;
    }
    if (driver) {
      command.set_direction_rad(0.3 * std::sin(0.5 * i));
      const auto sent = Clock::now();
      auto plan = driver->teleop(command, 10s);
      if (plan.ok() && plan->has_value()) {
        r.teleop_ms.push_back(
            std::chrono::duration<double, std::milli>(Clock::now() - sent).count());
      }
    }
    std::this_thread::sleep_until(tick + 200ms);
  }
  r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  r.frames_per_s = static_cast<double>(r.frames) / r.seconds;
  r.peak_rss_bytes = processMemory(server.pid(), "VmHWM");
  cpu.poll();
  r.server_cpu_s = cpu.byName();
  r.load_process_cpu_s = cpuSeconds("/proc/self/stat") - load_cpu_at_start_s;
  const std::string metrics = server.get("/metrics");
  r.plans = metricValue(metrics, "flatland_plan_ms_count");
  r.plan_ms = metricValue(metrics, "flatland_plan_ms_sum");
  r.plan_cache_hits = metricValue(metrics, "flatland_plan_cache_hits_total");
  r.decompositions = metricValue(metrics, "flatland_terrain_decompose_ms_count");
  r.decompose_ms = metricValue(metrics, "flatland_terrain_decompose_ms_sum");
  if (swarm) {
    const std::vector<uint64_t> end = swarm->bytesPerViewer();
    const double window_s =
        std::chrono::duration<double>(Clock::now() - budget_window_start).count();
    r.budget_ratio_min = 1e9;
    r.unlimited_bytes_min = UINT64_MAX;
    for (size_t i = 0; i < swarm->size(); ++i) {
      const auto& spec = swarm->spec(i);
      if (!spec.reads) continue;
      r.viewers_lost += swarm->counters(i).closed ? 1 : 0;
      if (spec.budget_bytes_per_s == 0) {
        r.unlimited_bytes_min = std::min<uint64_t>(r.unlimited_bytes_min, end[i]);
        continue;
      }
      if (budget_bytes_at_10s.empty()) continue;
      const double ratio = static_cast<double>(end[i] - budget_bytes_at_10s[i]) / window_s /
                           static_cast<double>(spec.budget_bytes_per_s);
      r.budget_ratio_min = std::min(r.budget_ratio_min, ratio);
      r.budget_ratio_max = std::max(r.budget_ratio_max, ratio);
    }
    r.slow_dropped =
        static_cast<int64_t>(metricValue(metrics, "flatland_ws_slow_clients_dropped_total"));
    swarm->stop();
  }
  server.stop();
  return r;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1,
                         static_cast<size_t>(p * static_cast<double>(values.size())))];
}

// CPU milliseconds per mapped frame: the server's threads (and, from the process start, its
// set-up), then the load process.
void printCpuTable(const std::vector<Run>& runs) {
  std::vector<std::string> threads;
  for (const Run& r : runs)
    for (const auto& [name, s] : r.server_cpu_s)
      if (std::find(threads.begin(), threads.end(), name) == threads.end()) threads.push_back(name);
  std::printf("\nCPU ms per mapped frame, server threads and the load process\n\n| load |");
  for (const std::string& name : threads) std::printf(" %s |", name.c_str());
  std::printf(" server total | load process |\n|---|");
  for (size_t i = 0; i < threads.size() + 2; ++i) std::printf("---|");
  std::printf("\n");
  for (const Run& r : runs) {
    const double per_frame_ms = 1e3 / static_cast<double>(std::max<int64_t>(1, r.frames));
    double total = 0;
    std::printf("| %s |", r.load->name);
    for (const std::string& name : threads) {
      const auto it = r.server_cpu_s.find(name);
      const double s = it == r.server_cpu_s.end() ? 0 : it->second;
      total += s;
      std::printf(" %.1f |", s * per_frame_ms);
    }
    std::printf(" %.1f | %.1f |\n", total * per_frame_ms, r.load_process_cpu_s * per_frame_ms);
  }
}

// The planner's accounts per run that had a controller: what its thread's CPU went to.
void printPlannerTable(const std::vector<Run>& runs) {
  if (std::none_of(runs.begin(), runs.end(), [](const Run& r) { return r.load->controller; }))
    return;
  std::printf(
      "\nThe planner, wall ms (from /metrics)\n\n| load | plans searched | mean ms | answered "
      "from the cache | decompositions | mean ms | search / decomposition ms per frame |\n"
      "|---|---|---|---|---|---|---|\n");
  for (const Run& r : runs) {
    if (!r.load->controller) continue;
    const double frames = static_cast<double>(std::max<int64_t>(1, r.frames));
    std::printf("| %s | %.0f | %.1f | %.0f | %.0f | %.1f | %.1f / %.1f |\n", r.load->name, r.plans,
                r.plan_ms / std::max(1.0, r.plans), r.plan_cache_hits, r.decompositions,
                r.decompose_ms / std::max(1.0, r.decompositions), r.plan_ms / frames,
                r.decompose_ms / frames);
  }
}

}  // namespace

int main(int argc, char** argv) {
  // bench_load [--loads none,viewers,controller,both] [--rounds N]
  std::vector<const Load*> loads;
  int rounds = kDefaultRounds;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--rounds" && i + 1 < argc) {
      rounds = std::max(1, std::atoi(argv[++i]));
    } else if (arg == "--loads" && i + 1 < argc) {
      std::stringstream keys(argv[++i]);
      for (std::string key; std::getline(keys, key, ',');) {
        const auto it = std::find_if(std::begin(kLoads), std::end(kLoads),
                                     [&](const Load& l) { return key == l.key; });
        if (it == std::end(kLoads)) {
          std::fprintf(stderr, "bench_load: unknown load '%s' (none, viewers, controller, both)\n",
                       key.c_str());
          return 2;
        }
        loads.push_back(&*it);
      }
    } else {
      std::fprintf(stderr,
                   "usage: bench_load [--loads none,viewers,controller,both] [--rounds N]\n");
      return 2;
    }
  }
  if (loads.empty())
    for (const Load& load : kLoads) loads.push_back(&load);
  const std::string worlds = writeWorlds();
  std::printf("bench_load: synthetic:loop x%d, as fast as possible, on %u cores\n", kLaps,
              std::thread::hardware_concurrency());
  // Alternated rounds: this machine's speed drifts by more than the effects measured.
  std::vector<Run> runs;
  for (int round = 0; round < rounds; ++round)
    for (const Load* load : loads) runs.push_back(run(worlds, *load));
  std::map<const Load*, double> mean_fps;
  for (const Run& r : runs) mean_fps[r.load] += r.frames_per_s / rounds;
  // Ratios against no load, when it ran.
  const double unloaded_fps = mean_fps.count(&kLoads[0]) ? mean_fps[&kLoads[0]] : NAN;
  std::printf(
      "\nLoad: %d viewers (10 unlimited, 20 at 64 kB/s, 20 at 16 kB/s; hybrid, schematic and "
      "actual views) with a slow client that reads nothing, and a controller sending a joystick "
      "direction 5 times a second; %d rounds\n\n"
      "| load | frames | s | frames/s | ratio to no load | peak RSS MB | RSS at 10 s MB | RSS at "
      "the end MB | teleop to plan p50 ms | p95 ms | budgeted viewers: received / budget | "
      "unlimited viewers: least MB | viewers lost | slow clients dropped |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
      kViewers, rounds);
  for (const Run& r : runs) {
    char budgets[64] = "-", unlimited[32] = "-", p50[32] = "-", p95[32] = "-", lost[16] = "-",
         dropped[16] = "-";
    if (r.load->viewers) {
      std::snprintf(budgets, sizeof budgets, "%.2f to %.2f", r.budget_ratio_min,
                    r.budget_ratio_max);
      std::snprintf(unlimited, sizeof unlimited, "%.1f",
                    static_cast<double>(r.unlimited_bytes_min) / 1e6);
      std::snprintf(lost, sizeof lost, "%lld", static_cast<long long>(r.viewers_lost));
      std::snprintf(dropped, sizeof dropped, "%lld", static_cast<long long>(r.slow_dropped));
    }
    if (r.load->controller) {
      std::snprintf(p50, sizeof p50, "%.1f", percentile(r.teleop_ms, 0.5));
      std::snprintf(p95, sizeof p95, "%.1f", percentile(r.teleop_ms, 0.95));
    }
    std::printf(
        "| %s | %lld | %.1f | %.1f | %.3f | %.0f | %.0f | %.0f | %s | %s | %s | %s | %s | %s |\n",
        r.load->name, static_cast<long long>(r.frames), r.seconds, r.frames_per_s,
        r.frames_per_s / unloaded_fps, static_cast<double>(r.peak_rss_bytes) / 1e6,
        static_cast<double>(r.rss_at_10s_bytes) / 1e6, static_cast<double>(r.rss_end_bytes) / 1e6,
        p50, p95, budgets, unlimited, lost, dropped);
  }
  printCpuTable(runs);
  printPlannerTable(runs);
  std::printf("\nMapping throughput against no load (means of %d runs each):", rounds);
  for (const Load* load : loads)
    std::printf(" %s %.3f;", load->name, mean_fps[load] / unloaded_fps);
  std::printf("\n");
  std::filesystem::remove_all(worlds);
  return 0;
}
