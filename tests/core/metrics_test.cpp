#include "core/metrics.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <thread>

namespace flatland::metrics {
namespace {

TEST(MetricsTest, HistogramQuantilesAreExactBelowReservoirSize) {
  Histogram h;
  for (int i = 1; i <= 100; ++i) h.record(i);
  const HistogramSummary s = h.summary();
  EXPECT_EQ(s.count, 100);
  EXPECT_DOUBLE_EQ(s.sum, 5050);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_DOUBLE_EQ(s.median, 50.5);
  EXPECT_NEAR(s.p95, 95.05, 1e-9);
  EXPECT_DOUBLE_EQ(s.max, 100);
}

TEST(MetricsTest, HistogramIgnoresNonFiniteAndReservoirStaysUnbiased) {
  Histogram h;
  h.record(std::nan(""));
  const int n = 3 * static_cast<int>(Histogram::kReservoirSize);
  for (int i = 0; i < n; ++i) h.record(i % 1000);
  const HistogramSummary s = h.summary();
  EXPECT_EQ(s.count, n);
  EXPECT_NEAR(s.median, 500, 15);
  EXPECT_DOUBLE_EQ(s.max, 999);
}

TEST(MetricsTest, CountersAreThreadSafe) {
  Registry registry;
  Counter& c = registry.counter("frames", "Frames processed");
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&c] {
      for (int i = 0; i < 10000; ++i) c.increment();
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(c.value(), 40000);
  EXPECT_EQ(&registry.counter("frames", "Frames processed"), &c);
}

TEST(MetricsTest, PrometheusText) {
  Registry registry;
  registry.counter("keyframes_dropped", "Keyframes dropped by the mapper queue").increment(3);
  registry.gauge("map_cells", "Cells in the map").set(12);
  auto& h = registry.histogram("stage_duration_ms", "Time per stage", {"stage", "vo"});
  h.record(2);
  h.record(4);
  const std::string text = registry.renderPrometheus();
  EXPECT_NE(text.find("# TYPE flatland_keyframes_dropped_total counter\n"
                      "flatland_keyframes_dropped_total 3\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("flatland_map_cells 12\n"), std::string::npos) << text;
  EXPECT_NE(text.find("flatland_stage_duration_ms{stage=\"vo\",quantile=\"0.5\"} 3\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("flatland_stage_duration_ms_count{stage=\"vo\"} 2\n"), std::string::npos);
}

TEST(MetricsTest, JsonReport) {
  Registry registry;
  registry.counter("frames", "Frames").increment(7);
  registry.histogram("stage_duration_ms", "Time per stage", {"stage", "mapper"}).record(5);
  const auto json = nlohmann::json::parse(registry.renderJson());
  EXPECT_EQ(json["counters"]["frames"], 7);
  EXPECT_EQ(json["histograms"]["stage_duration_ms"]["mapper"]["count"], 1);
  EXPECT_EQ(json["histograms"]["stage_duration_ms"]["mapper"]["max"], 5.0);
}

TEST(MetricsTest, ScopedTimerRecordsOnce) {
  Histogram h;
  { ScopedTimer timer(h); }
  EXPECT_EQ(h.summary().count, 1);
  EXPECT_GE(h.summary().max, 0.0);
}

TEST(MetricsTest, RssIsReported) {
  EXPECT_GT(peakRssBytes(), 1 << 20);
  EXPECT_GT(currentRssBytes(), 1 << 20);
  EXPECT_GE(peakRssBytes(), currentRssBytes() / 2);
}

TEST(MetricsDeathTest, OneTypePerName) {
  Registry registry;
  registry.counter("x", "a counter");
  EXPECT_DEATH(registry.gauge("x", "now a gauge"), "two types");
}

}  // namespace
}  // namespace flatland::metrics
