// The real server under load over loopback (the short version of bench_load): viewers at
// mixed budgets, a controller driving, and a slow client that reads nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <regex>
#include <thread>

#include "flatland/client/client.h"
#include "server_process.h"
#include "streaming/map_streamer.h"
#include "viewer_swarm.h"

namespace flatland::client {
namespace {

using flatland::testing::ServerProcess;
using flatland::testing::ViewerSwarm;
using namespace std::chrono_literals;

int64_t metric(const ServerProcess& server, const std::string& name) {
  const std::string text = server.get("/metrics");
  std::smatch m;
  if (!std::regex_search(text, m, std::regex("\\n" + name + " (\\d+)"))) return -1;
  return std::stoll(m[1]);
}

// Budgeted viewers get their budgets within 10 % while a slow client that reads nothing is
// connected (so its stalled writes cost the others nothing), the slow client is dropped, the
// unlimited viewers get the whole map, and every joystick command meanwhile gets a plan.
TEST(LoadTest, ViewersKeepTheirRatesWhileASlowClientIsDropped) {
  ServerProcess server("two_level", 781,
                       {"--set", "source.realtime=false", "--set", "service.control_token=driver",
                        "--set", "service.max_write_stall_ms=2000"});
  ASSERT_GT(server.port(), 0) << "the server did not start";
  // The whole map: about 135 kB in hybrid view, more than the highest budget takes in the
  // 21 s measured, so that every budgeted viewer always has map left to receive. 20 s: a
  // budget is kept over whole blocks (up to about 6 kB), whose granularity is 10 % of a 6 kB/s
  // budget over 10 s.
  ASSERT_EQ(server.waitForFrames(781), 781);

  std::vector<ViewerSwarm::Spec> specs;
  for (uint64_t budget : {1500, 3000, 4500})
    for (int i = 0; i < 6; ++i) specs.push_back({budget, v1::VIEW_MODE_HYBRID, true});
  specs.push_back({0, v1::VIEW_MODE_SCHEMATIC, true});
  specs.push_back({0, v1::VIEW_MODE_HYBRID, true});
  specs.push_back({0, v1::VIEW_MODE_ACTUAL, /*reads=*/false});
  ViewerSwarm swarm(server.port(), specs);
  swarm.start();

  auto driver = Client::connect({server.wsUrl(), "", 10s, ""});
  ASSERT_TRUE(driver.ok()) << driver.status();
  v1::TeleopCommand command;
  command.set_control_token("driver");
  command.set_aggressiveness(0.5);
  std::vector<double> latency_ms;
  // Measured from when every reading viewer has had its first bytes (it is subscribed).
  std::vector<uint64_t> before = swarm.bytesPerViewer();
  for (const auto deadline = std::chrono::steady_clock::now() + 30s;;
       before = swarm.bytesPerViewer()) {
    bool all = true;
    for (size_t v = 0; v < specs.size(); ++v) all &= !specs[v].reads || before[v] > 0;
    if (all) break;
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "a viewer received nothing in 30 s";
    std::this_thread::sleep_for(10ms);
  }
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; std::chrono::steady_clock::now() - start < 20s; ++i) {
    command.set_direction_rad(0.3 * std::sin(0.5 * i));  // a joystick swaying left and right
    const auto sent = std::chrono::steady_clock::now();
    auto plan = (*driver)->teleop(command, 10s);
    ASSERT_TRUE(plan.ok()) << plan.status();
    ASSERT_TRUE(plan->has_value());
    EXPECT_FALSE((*plan)->segments().empty());
    latency_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sent).count());
    std::this_thread::sleep_until(sent + 200ms);  // 5 commands a second
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::vector<uint64_t> after = swarm.bytesPerViewer();
  const int64_t dropped = metric(server, "flatland_ws_slow_clients_dropped_total");
  swarm.stop();

  uint64_t most_budgeted = 0;
  for (size_t i = 0; i < swarm.size(); ++i)
    if (swarm.spec(i).budget_bytes_per_s > 0) most_budgeted = std::max(most_budgeted, after[i]);
  for (size_t i = 0; i < swarm.size(); ++i) {
    const auto& spec = swarm.spec(i);
    if (!spec.reads) continue;
    EXPECT_FALSE(swarm.counters(i).closed) << "viewer " << i << " lost its connection";
    EXPECT_GT(swarm.counters(i).map_deltas, 0u) << "viewer " << i;
    const double rate = static_cast<double>(after[i] - before[i]) / seconds;
    if (spec.budget_bytes_per_s == 0) {
      std::printf("viewer %zu: unlimited, %s view, received %lu B\n", i,
                  v1::ViewMode_Name(spec.mode).c_str(), after[i]);
      if (spec.mode == v1::VIEW_MODE_HYBRID) {
        EXPECT_GT(after[i], most_budgeted);  // all of it
      }
      continue;
    }
    std::printf("viewer %zu: budget %lu B/s, received %.0f B/s\n", i, spec.budget_bytes_per_s,
                rate);
    EXPECT_GE(rate, 0.9 * static_cast<double>(spec.budget_bytes_per_s)) << "viewer " << i;
    // The token bucket's bound: the budget, a burst, and the one message that overdraws it.
    const double budget = static_cast<double>(spec.budget_bytes_per_s);
    const double bound_bytes = budget * seconds + streaming::ClientStream::kBurstSeconds * budget +
                               static_cast<double>(swarm.counters(i).largest_message.load());
    EXPECT_LE(static_cast<double>(after[i] - before[i]), bound_bytes) << "viewer " << i;
  }
  EXPECT_EQ(dropped, 1) << "the slow client is dropped, and only it";
  std::sort(latency_ms.begin(), latency_ms.end());
  ASSERT_GE(latency_ms.size(), 80u);  // 5 a second for 20 s, each answered
  std::printf("%zu teleop commands: plan latency p50 %.1f ms, p95 %.1f ms\n", latency_ms.size(),
              latency_ms[latency_ms.size() / 2], latency_ms[latency_ms.size() * 95 / 100]);
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace flatland::client
