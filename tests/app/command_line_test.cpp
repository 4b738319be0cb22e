#include "app/command_line.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "evaluation/bench_report.h"
#include "run_binary.h"
#include "test_data.h"

namespace flatland::app {
namespace {

using testing::ProcessResult;
using testing::runBinary;

StatusOr<ServerOptions> parse(std::vector<const char*> args) {
  args.insert(args.begin(), "flatland-server");
  return parseServerCommandLine(static_cast<int>(args.size()), args.data());
}

TEST(CommandLineTest, ParsesOptions) {
  const auto o = parse({"--config", "c.yaml", "--set", "a.b=1", "--set", "c.d=2", "--headless",
                        "--source", "tum:/data/x: y", "--max-frames", "30", "--report", "r.json"});
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->config_path, "c.yaml");
  EXPECT_EQ(o->overrides, (std::vector<std::string>{"a.b=1", "c.d=2"}));
  EXPECT_TRUE(o->headless);
  EXPECT_EQ(*o->report_path, "r.json");
  EXPECT_EQ(effectiveOverrides(*o),
            (std::vector<std::string>{"a.b=1", "c.d=2", "source.uri='tum:/data/x: y'",
                                      "source.max_frames=30", "source.realtime=false"}));
}

TEST(CommandLineTest, HeadlessRealtimeKeepsTheRecordedRate) {
  const auto o = parse({"--headless", "--realtime", "--trace", "t.csv"});
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(*o->trace_path, "t.csv");
  EXPECT_EQ(effectiveOverrides(*o), (std::vector<std::string>{"source.realtime=true"}));
  const auto served = parse({"--realtime"});
  ASSERT_FALSE(served.ok());
  EXPECT_NE(served.status().message().find("--realtime goes with --headless"), std::string::npos);
}

TEST(CommandLineTest, RejectsBadFlagsAndValues) {
  EXPECT_FALSE(parse({"--bogus"}).ok());
  EXPECT_FALSE(parse({"--max-frames", "ten"}).ok());
  EXPECT_FALSE(parse({"--max-frames", "-3"}).ok());
  EXPECT_FALSE(parse({"--set", "novalue"}).ok());
  EXPECT_FALSE(parse({"--config"}).ok());
}

ProcessResult runServer(const std::string& args) { return runBinary("flatland-server", args); }

TEST(ServerBinaryTest, HelpVersionAndUsageErrors) {
  const ProcessResult help = runServer("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--config"), std::string::npos);
  const ProcessResult version = runServer("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.output.find("flatland-server 0."), std::string::npos);
  const ProcessResult bogus = runServer("--frobnicate");
  EXPECT_EQ(bogus.exit_code, 2);
  EXPECT_NE(bogus.output.find("frobnicate"), std::string::npos);
  EXPECT_NE(bogus.output.find("Usage: flatland-server"), std::string::npos);
}

TEST(ServerBinaryTest, BadConfigValueExitsWithUsageCode) {
  const std::string config = std::string(FLATLAND_SOURCE_DIR) + "/config/default.yaml";
  const ProcessResult bad = runServer("--config " + config + " --set mapping.cell_size_m=-1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("mapping.cell_size_m: must be > 0"), std::string::npos) << bad.output;
  const ProcessResult print =
      runServer("--config " + config + " --print-config --set mapping.n_min=9");
  EXPECT_EQ(print.exit_code, 0);
  EXPECT_NE(print.output.find("n_min: 9"), std::string::npos) << print.output;
}

TEST(CommandLineTest, KnowsWhetherTheConfigWasGiven) {
  EXPECT_FALSE(parse({"--headless"})->config_given);
  EXPECT_TRUE(parse({"--config", "config/default.yaml"})->config_given);
}

// A KITTI-layout street replay: without --config the source's street profile maps it; with
// the default configuration explicitly (3 m range) nothing is mapped, and the server says
// which setting dropped the points.
TEST(ServerBinaryTest, StreetStereoGetsItsProfileOrAWarningNamingTheRange) {
  FLATLAND_REQUIRE_DATA();
  const std::string source =
      "--source kitti:" + flatland::testing::dataPath("stereo/karlsruhe-2010-03-09-drive-0023-dev");
  const std::string report = std::string(FLATLAND_BINARY_DIR) + "/street_profile_report.json";
  const ProcessResult profiled =
      runBinary("flatland-server", "--headless --max-frames 6 " + source + " --report " + report,
                FLATLAND_SOURCE_DIR);
  ASSERT_EQ(profiled.exit_code, 0) << profiled.output;
  EXPECT_NE(profiled.output.find("config config/street.yaml"), std::string::npos)
      << profiled.output;
  std::ifstream in(report);
  ASSERT_TRUE(in.good());
  EXPECT_GT(nlohmann::json::parse(in)["status"]["map"]["cells"].get<int64_t>(), 100);

  const std::string config = std::string(FLATLAND_SOURCE_DIR) + "/config/default.yaml";
  const ProcessResult explicit_default =
      runServer("--config " + config + " --headless --max-frames 6 " + source);
  EXPECT_EQ(explicit_default.exit_code, 0) << explicit_default.output;
  EXPECT_NE(explicit_default.output.find("5 keyframes mapped into no cells"), std::string::npos)
      << explicit_default.output;
  EXPECT_NE(explicit_default.output.find("beyond mapping.max_range_m (3 m)"), std::string::npos)
      << explicit_default.output;
}

TEST(ServerBinaryTest, HeadlessWritesReport) {
  const std::string config = std::string(FLATLAND_SOURCE_DIR) + "/config/default.yaml";
  const std::string report = std::string(FLATLAND_BINARY_DIR) + "/headless_report.json";
  const std::string truth = std::string(FLATLAND_BINARY_DIR) + "/headless_truth.txt";
  const ProcessResult run =
      runServer("--config " + config + " --set source.worlds_dir=" + FLATLAND_SOURCE_DIR +
                "/config/worlds --headless --max-frames 12 --report " + report +
                " --ground-truth " + truth + " --trajectory " + truth + ".estimate");
  EXPECT_EQ(run.exit_code, 0) << run.output;
  std::ifstream in(report);
  ASSERT_TRUE(in.good());
  const auto json = nlohmann::json::parse(in);
  EXPECT_GT(json["peak_rss_bytes"].get<int64_t>(), 1 << 20);
  EXPECT_EQ(json["source"], "synthetic:two_level");
  EXPECT_EQ(json["counters"]["frames_processed"], 12);
  EXPECT_EQ(json["histograms"]["stage_duration_ms"]["source"]["count"].get<int>(), 13);
  std::ifstream poses(truth);
  std::string line;
  int lines = 0;
  while (std::getline(poses, line)) lines += line.empty() || line[0] == '#' ? 0 : 1;
  EXPECT_EQ(lines, 12);
  // Visual odometry's estimate starts at the first true pose and stays close to the truth.
  std::ifstream truth_in(truth), estimate_in(truth + ".estimate");
  std::string truth_line, estimate_line;
  int compared = 0;
  while (std::getline(truth_in, truth_line) && std::getline(estimate_in, estimate_line)) {
    if (truth_line[0] == '#') continue;
    std::istringstream a(truth_line), b(estimate_line);
    double ta, xa, ya, za, tb, xb, yb, zb;
    a >> ta >> xa >> ya >> za;
    b >> tb >> xb >> yb >> zb;
    EXPECT_DOUBLE_EQ(ta, tb);
    EXPECT_LT(std::hypot(xa - xb, ya - yb, za - zb), 0.02);
    ++compared;
  }
  EXPECT_EQ(compared, 12);
  EXPECT_EQ(json["counters"]["odometry_failures"], 0);

  const std::string map = std::string(FLATLAND_BINARY_DIR) + "/headless_map.flmap";
  const ProcessResult mapped =
      runServer("--config " + config + " --set source.worlds_dir=" + FLATLAND_SOURCE_DIR +
                "/config/worlds --headless --max-frames 40 --save-map " + map);
  EXPECT_EQ(mapped.exit_code, 0) << mapped.output;
  const ProcessResult reloaded =
      runServer("--config " + config + " --set source.worlds_dir=" + FLATLAND_SOURCE_DIR +
                "/config/worlds --headless --max-frames 1 --load-map " + map);
  EXPECT_EQ(reloaded.exit_code, 0) << reloaded.output;
  EXPECT_NE(reloaded.output.find("map " + map + " loaded"), std::string::npos) << reloaded.output;
  const ProcessResult scored =
      runBinary("flatland-eval", "labels --config " + config + " --world " + FLATLAND_SOURCE_DIR +
                                     "/config/worlds/two_level.yaml --map " + map + " --json");
  ASSERT_EQ(scored.exit_code, 0) << scored.output;
  const auto labels = nlohmann::json::parse(scored.output);
  EXPECT_GT(labels["labels"]["ground"]["accuracy"].get<double>(), 0.95);
  EXPECT_GT(labels["polygons"].get<int>(), 100);
  EXPECT_FALSE(labels.contains("warning")) << labels.dump();
  // The map records the world it was made in: scored against another, it says so.
  const ProcessResult wrong_world =
      runBinary("flatland-eval", "labels --config " + config + " --world " + FLATLAND_SOURCE_DIR +
                                     "/config/worlds/flat.yaml --map " + map);
  EXPECT_EQ(wrong_world.exit_code, 0) << wrong_world.output;
  EXPECT_NE(wrong_world.output.find("warning: the map was made in world two_level, not flat"),
            std::string::npos)
      << wrong_world.output;

  const ProcessResult bad_map =
      runServer("--config " + config + " --set source.worlds_dir=" + FLATLAND_SOURCE_DIR +
                "/config/worlds --headless --load-map " + config);
  EXPECT_EQ(bad_map.exit_code, 1);
  EXPECT_NE(bad_map.output.find("bad magic"), std::string::npos) << bad_map.output;

  const ProcessResult bad_source =
      runServer("--config " + config + " --headless --source tum:/nonexistent");
  EXPECT_EQ(bad_source.exit_code, 1);
  EXPECT_NE(bad_source.output.find("/nonexistent/rgb.txt"), std::string::npos) << bad_source.output;
}

TEST(EvalBinaryTest, GroundScoresAnIsprsSampleAndNamesMissingOptions) {
  const std::string config = std::string(FLATLAND_SOURCE_DIR) + "/config/terrain.yaml";
  const ProcessResult usage =
      runBinary("flatland-eval", "ground --config " + config + " --cloud x");
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
  EXPECT_NE(usage.output.find("reference"), std::string::npos) << usage.output;
  FLATLAND_REQUIRE_DATA();
  const std::string base = testing::dataPath("clouds/isprs-terrain/samp24-utm");
  const ProcessResult scored =
      runBinary("flatland-eval", "ground --config " + config + " --cloud " + base +
                                     ".pcd --reference " + base + "-ground.pcd --json");
  ASSERT_EQ(scored.exit_code, 0) << scored.output;
  const auto json = nlohmann::json::parse(scored.output);
  EXPECT_EQ(json["points"].get<int>(), 7492);
  EXPECT_GT(json["precision"].get<double>(), 0.9);
  EXPECT_GT(json["recall"].get<double>(), 0.7);
}

// KITTI trajectories (12 numbers a line) with the ground truth's timestamps alone pair
// wrongly: refused, naming the missing flag; with both, the estimate is scored. `--help`
// after a command prints the usage.
TEST(EvalBinaryTest, AteRefusesAPairingThatLeavesMostPosesUnmatched) {
  const ProcessResult help = runBinary("flatland-eval", "rpe --help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  EXPECT_NE(help.output.find("--delta-unit"), std::string::npos) << help.output;
  FLATLAND_REQUIRE_DATA();
  const std::string dir = testing::dataPath("trajectories/evo-test-data") + "/";
  const std::string files = "ate --gt " + dir + "KITTI_00_gt.txt --est " + dir +
                            "KITTI_00_ORB.txt --gt-times " + dir + "KITTI_00_gt_times.txt";
  const ProcessResult one_sided = runBinary("flatland-eval", files);
  EXPECT_EQ(one_sided.exit_code, 1) << one_sided.output;
  EXPECT_NE(one_sided.output.find("of 4541 estimated"), std::string::npos) << one_sided.output;
  EXPECT_NE(one_sided.output.find("both --gt-times and --est-times"), std::string::npos)
      << one_sided.output;
  const ProcessResult both =
      runBinary("flatland-eval", files + " --est-times " + dir + "KITTI_00_gt_times.txt --json");
  ASSERT_EQ(both.exit_code, 0) << both.output;
  EXPECT_EQ(nlohmann::json::parse(both.output)["pairs"].get<int>(), 4541);
}

// A traced replay has one row per frame with the stage times that add up, and the benchmark
// report summarises it and the tables benchmarks print.
TEST(ServerBinaryTest, HeadlessTraceFeedsTheBenchReport) {
  const std::string config = std::string(FLATLAND_SOURCE_DIR) + "/config/default.yaml";
  const std::string dir = std::string(FLATLAND_BINARY_DIR) + "/bench_report_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const ProcessResult run =
      runServer("--config " + config + " --set source.worlds_dir=" + FLATLAND_SOURCE_DIR +
                "/config/worlds --headless --max-frames 40 --trace " + dir +
                "/two.trace.csv --report " + dir + "/two.report.json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto trace = evaluation::readTrace(dir + "/two.trace.csv");
  ASSERT_TRUE(trace.ok()) << trace.status();
  ASSERT_EQ(trace->size(), 40u);
  std::ifstream report_in(dir + "/two.report.json");
  const auto report = nlohmann::json::parse(report_in);
  int64_t keyframes = 0;
  for (size_t i = 0; i < trace->size(); ++i) {
    const FrameRecord& r = (*trace)[i];
    EXPECT_EQ(r.frame, static_cast<int64_t>(i));
    EXPECT_GT(r.source_ms, 0);
    EXPECT_GT(r.odometry_ms, 0);
    EXPECT_GT(r.rss_bytes, 1 << 20);
    // Latency covers the frontend's stages, and a keyframe's mapping too.
    EXPECT_GE(r.latency_ms, r.depth_ms + r.odometry_ms + r.mapper_ms);
    EXPECT_EQ(r.mapper_ms > 0, r.keyframe) << "frame " << i;
    keyframes += r.keyframe ? 1 : 0;
  }
  EXPECT_EQ(keyframes, report["counters"]["keyframes_mapped"].get<int64_t>());
  EXPECT_EQ(trace->back().map_bytes, report["status"]["map"]["memory_bytes"].get<int64_t>());
  EXPECT_FALSE(evaluation::readTrace(config).ok());  // not a trace

  std::ofstream(dir + "/bench_fake.txt")
      << "Fake, one row\n\n| case | ms |\n|---|---|\n| a | 1.5 |\n";
  const std::string eval = std::string(FLATLAND_BINARY_DIR) + "/bin/flatland-eval";
  ASSERT_EQ(
      std::system((eval + " bench-report --dir " + dir + " --replay two > /dev/null").c_str()), 0);
  std::ifstream results_in(dir + "/results.json");
  const auto results = nlohmann::json::parse(results_in);
  EXPECT_EQ(results["machine"]["cores"].get<int>(),
            static_cast<int>(std::thread::hardware_concurrency()));
  EXPECT_EQ(results["replays"][0]["frames"], 40);
  EXPECT_EQ(results["replays"][0]["keyframes"], keyframes);
  EXPECT_EQ(results["replays"][0]["pacing"], "as fast as possible");
  EXPECT_EQ(results["benchmarks"]["bench_fake"]["tables"][0]["rows"][0]["ms"], "1.5");
  std::ifstream markdown(dir + "/results.md");
  std::stringstream md;
  md << markdown.rdbuf();
  EXPECT_NE(md.str().find("| two | as fast as possible | 40 |"), std::string::npos) << md.str();
  EXPECT_NE(
      std::system((eval + " bench-report --dir " + dir + " --replay missing 2>/dev/null").c_str()),
      0);
}

}  // namespace
}  // namespace flatland::app
