#include "evaluation/bench_report.h"

#include <gtest/gtest.h>

namespace flatland::evaluation {
namespace {

using app::FrameRecord;

TEST(BenchReportTest, QuantilesAreNearestRank) {
  std::vector<double> values;
  for (int i = 100; i >= 1; --i) values.push_back(i);
  const Quantiles q = quantilesOf(values);
  EXPECT_EQ(q.count, 100);
  EXPECT_DOUBLE_EQ(q.mean, 50.5);
  EXPECT_DOUBLE_EQ(q.p50, 50);
  EXPECT_DOUBLE_EQ(q.p95, 95);
  EXPECT_DOUBLE_EQ(q.p99, 99);
  EXPECT_DOUBLE_EQ(q.max, 100);
  EXPECT_EQ(quantilesOf({}).count, 0);
  EXPECT_DOUBLE_EQ(quantilesOf({7}).p99, 7);
}

TEST(BenchReportTest, FindsEveryMarkdownTableWithItsTitle) {
  const auto tables = markdownTables(
      "Stereo, 3 datasets\n\n| dataset | ms |\n|---|---:|\n| Aloe | 145.0 |\n| Motorcycle | 44 |\n"
      "a | stray bar\n\n| not | a table |\nno separator\n"
      "| x | y |\n|---|---|\n| 1 | 2 |");
  ASSERT_EQ(tables.size(), 2u);
  EXPECT_EQ(tables[0].title, "Stereo, 3 datasets");
  EXPECT_EQ(tables[0].header, (std::vector<std::string>{"dataset", "ms"}));
  ASSERT_EQ(tables[0].rows.size(), 2u);
  EXPECT_EQ(tables[0].rows[1], (std::vector<std::string>{"Motorcycle", "44"}));
  EXPECT_EQ(tables[1].title, "no separator");
  EXPECT_EQ(tables[1].rows, (std::vector<std::vector<std::string>>{{"1", "2"}}));
}

FrameRecord frame(int64_t index, bool keyframe, double latency_ms, int64_t map_bytes) {
  FrameRecord r;
  r.frame = index;
  r.read_s = 0.1 * static_cast<double>(index);
  r.depth_ms = 2;
  r.odometry_ms = 4;
  r.mapper_ms = keyframe ? 10 : 0;
  r.latency_ms = latency_ms;
  r.keyframe = keyframe;
  r.rss_bytes = 1000;
  r.map_bytes = map_bytes;
  return r;
}

TEST(BenchReportTest, SummarisesAReplay) {
  std::vector<FrameRecord> trace;
  for (int i = 0; i < 20; ++i)
    trace.push_back(frame(i, i % 5 == 0, i % 5 == 0 ? 15 : 6, 100 + 10 * i));
  trace[7].latency_ms = -1;  // dropped: in no figure
  trace[7].rss_bytes = 0;
  const nlohmann::json report = {
      {"source", "synthetic:x"},
      {"counters", {{"frames_dropped", 1}}},
      {"peak_rss_bytes", 4096},
      {"status",
       {{"source", {{"realtime", true}}},
        {"map", {{"memory_bytes", 290}, {"cells", 29}, {"surface_m2", 0.29}}}}}};
  const ReplaySummary s = summariseReplay("x", trace, report);
  EXPECT_TRUE(s.realtime);
  EXPECT_EQ(s.frames, 19);
  EXPECT_EQ(s.keyframes, 4);
  EXPECT_EQ(s.frames_dropped, 1);
  EXPECT_NEAR(s.wall_s, 1.9 + 0.006, 1e-9);
  EXPECT_NEAR(s.frames_per_s, 19 / 1.906, 1e-9);
  EXPECT_DOUBLE_EQ(s.latency_ms.max, 15);
  EXPECT_EQ(s.stage_ms.at("mapper").count, 4);  // keyframes only
  EXPECT_DOUBLE_EQ(s.stage_ms.at("mapper").mean, 10);
  EXPECT_EQ(s.stage_ms.at("depth").count, 19);
  // The end against a tenth of the way in, among the frames processed: frame 1 of 19.
  EXPECT_DOUBLE_EQ(s.map_bytes_growth, 290.0 / 110.0);
  EXPECT_DOUBLE_EQ(s.rss_growth, 1);
  const nlohmann::json json =
      resultsJson({.machine = {{"cores", 2}}, .replays = {s}, .benches = {}});
  EXPECT_DOUBLE_EQ(json["replays"][0]["map_bytes_per_m2"].get<double>(), 1000);
  EXPECT_EQ(json["replays"][0]["pacing"], "recorded rate");
  ReplaySummary faster = s;
  faster.playback_speed = 1.5;
  EXPECT_EQ(pacingOf(faster), "recorded rate x1.5");
  faster.realtime = false;
  EXPECT_EQ(pacingOf(faster), "as fast as possible");
}

}  // namespace
}  // namespace flatland::evaluation
