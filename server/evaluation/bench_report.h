// The benchmark report of `./flatland bench` (`flatland-eval bench-report`): whole-pipeline
// replays summarised from their traces (--trace) and reports (--report), the Markdown tables
// every benchmark binary prints, gathered into build/.../bench/results.json and results.md.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "app/frame_trace.h"
#include "core/status.h"

namespace flatland::evaluation {

// Reads a trace written by FrameTrace::writeCsv; errors name the file and line.
StatusOr<std::vector<app::FrameRecord>> readTrace(const std::string& path);

struct Quantiles {
  int64_t count = 0;
  double mean = 0, p50 = 0, p95 = 0, p99 = 0, max = 0;
};
Quantiles quantilesOf(std::vector<double> values);

struct ReplaySummary {
  std::string name, source;
  bool realtime = false;      // paced at the recorded rate (else as fast as possible)
  double playback_speed = 1;  // the recorded rate times this, when realtime
  int64_t frames = 0, keyframes = 0, frames_dropped = 0;
  double wall_s = 0, frames_per_s = 0;
  Quantiles latency_ms;  // delivery to frontend done, or to the map published for keyframes
  // Per frame (source, depth, odometry) or per keyframe (mapper, publish, persistence).
  std::map<std::string, Quantiles> stage_ms;
  int64_t peak_rss_bytes = 0, map_bytes = 0, map_cells = 0;
  double map_surface_m2 = 0;
  // Memory at the end against a tenth of the way in: a map of one place stays near 1.
  double map_bytes_growth = 0, rss_growth = 0;
};

// `report`: the JSON of --report (counters, and the final status under "status").
ReplaySummary summariseReplay(std::string name, const std::vector<app::FrameRecord>& trace,
                              const nlohmann::json& report);

struct MarkdownTable {
  std::string title;  // the last text line before the table ("" when none)
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
// Every table of GitHub-flavoured Markdown in `text` (header, |---| separator, rows).
std::vector<MarkdownTable> markdownTables(std::string_view text);

struct BenchOutput {
  std::string binary;        // e.g. bench_mapping
  std::string text;          // what it printed
  nlohmann::json benchmark;  // its Google Benchmark JSON ("benchmarks"), or null
};

struct BenchReport {
  nlohmann::json machine;  // cpu, cores, kernel, date, commit
  std::vector<ReplaySummary> replays;
  std::vector<BenchOutput> benches;
};
// "as fast as possible", "recorded rate", or "recorded rate x1.5" at another playback speed.
std::string pacingOf(const ReplaySummary& s);
nlohmann::json resultsJson(const BenchReport& report);
std::string resultsMarkdown(const BenchReport& report);

}  // namespace flatland::evaluation
