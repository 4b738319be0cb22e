#include "evaluation/bench_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "core/text_file.h"

namespace flatland::evaluation {
namespace {

constexpr const char* kTraceHeader =
    "frame,read_s,source_ms,depth_ms,odometry_ms,mapper_ms,publish_ms,persistence_ms,latency_ms,"
    "keyframe,rss_bytes,map_bytes,map_polygons,map_cells";
constexpr size_t kTraceColumns = 14;

// Stages timed on every frame, then on keyframes only, in pipeline order.
struct StageColumn {
  const char* name;
  double app::FrameRecord::*ms;
  bool per_keyframe;
};
constexpr StageColumn kStages[] = {
    {"source", &app::FrameRecord::source_ms, false},
    {"depth", &app::FrameRecord::depth_ms, false},
    {"odometry", &app::FrameRecord::odometry_ms, false},
    {"mapper", &app::FrameRecord::mapper_ms, true},
    {"publish", &app::FrameRecord::publish_ms, true},
    {"persistence", &app::FrameRecord::persistence_ms, true},
};

std::string trim(std::string_view text) {
  const size_t first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return "";
  const size_t last = text.find_last_not_of(" \t\r");
  return std::string(text.substr(first, last - first + 1));
}

bool isTableLine(std::string_view line) { return !line.empty() && line.front() == '|'; }

// The cells of "| a | b |" (without the outer bars).
std::vector<std::string> tableCells(std::string_view line) {
  std::vector<std::string> cells;
  std::string_view rest = line.substr(1);
  while (!rest.empty()) {
    const size_t bar = rest.find('|');
    if (bar == std::string_view::npos) {
      if (!trim(rest).empty()) cells.push_back(trim(rest));
      break;
    }
    cells.push_back(trim(rest.substr(0, bar)));
    rest = rest.substr(bar + 1);
  }
  return cells;
}

bool isSeparator(const std::vector<std::string>& cells) {
  return !cells.empty() && std::all_of(cells.begin(), cells.end(), [](const std::string& c) {
    return !c.empty() && c.find_first_not_of("-: ") == std::string::npos;
  });
}

nlohmann::json quantilesJson(const Quantiles& q) {
  return {{"count", q.count}, {"mean", q.mean}, {"p50", q.p50},
          {"p95", q.p95},     {"p99", q.p99},   {"max", q.max}};
}

std::string fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

double megabytes(int64_t bytes) { return static_cast<double>(bytes) / 1e6; }

}  // namespace

StatusOr<std::vector<app::FrameRecord>> readTrace(const std::string& path) {
  ASSIGN_OR_RETURN(auto lines, readLines(path, /*skip_comments=*/true));
  if (lines.empty() || lines.front().text != kTraceHeader) {
    return invalidArgument(path + ": not a flatland-server trace (expected the header '" +
                           std::string(kTraceHeader) + "')");
  }
  std::vector<app::FrameRecord> records;
  for (size_t i = 1; i < lines.size(); ++i) {
    const auto fields = splitFields(lines[i].text);
    if (fields.size() != kTraceColumns) {
      return invalidArgument(path + ":" + std::to_string(lines[i].number) + ": " +
                             std::to_string(fields.size()) + " fields, expected " +
                             std::to_string(kTraceColumns));
    }
    ASSIGN_OR_RETURN(const std::vector<double> v, parseNumbers(fields, 0, path, lines[i].number));
    app::FrameRecord& r = records.emplace_back();
    r.frame = static_cast<int64_t>(v[0]);
    r.read_s = v[1];
    r.source_ms = v[2];
    r.depth_ms = v[3];
    r.odometry_ms = v[4];
    r.mapper_ms = v[5];
    r.publish_ms = v[6];
    r.persistence_ms = v[7];
    r.latency_ms = v[8];
    r.keyframe = v[9] != 0;
    r.rss_bytes = static_cast<int64_t>(v[10]);
    r.map_bytes = static_cast<int64_t>(v[11]);
    r.map_polygons = static_cast<int64_t>(v[12]);
    r.map_cells = static_cast<int64_t>(v[13]);
  }
  return records;
}

Quantiles quantilesOf(std::vector<double> values) {
  Quantiles q;
  q.count = static_cast<int64_t>(values.size());
  if (values.empty()) return q;
  std::sort(values.begin(), values.end());
  // Nearest rank: the smallest value with at least p of the values at or below it.
  auto at = [&](double p) {
    const auto rank = static_cast<size_t>(std::ceil(p * static_cast<double>(values.size())));
    return values[std::clamp<size_t>(rank, 1, values.size()) - 1];
  };
  q.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  q.p50 = at(0.50);
  q.p95 = at(0.95);
  q.p99 = at(0.99);
  q.max = values.back();
  return q;
}

ReplaySummary summariseReplay(std::string name, const std::vector<app::FrameRecord>& trace,
                              const nlohmann::json& report) {
  ReplaySummary s;
  s.name = std::move(name);
  s.source = report.value("source", "");
  const nlohmann::json status = report.value("status", nlohmann::json::object());
  s.realtime = status.value("/source/realtime"_json_pointer, false);
  s.playback_speed = status.value("/source/playback_speed"_json_pointer, 1.0);
  s.frames_dropped = report.value("/counters/frames_dropped"_json_pointer, int64_t{0});
  s.peak_rss_bytes = report.value("peak_rss_bytes", int64_t{0});
  s.map_bytes = status.value("/map/memory_bytes"_json_pointer, int64_t{0});
  s.map_cells = status.value("/map/cells"_json_pointer, int64_t{0});
  s.map_surface_m2 = status.value("/map/surface_m2"_json_pointer, 0.0);

  std::vector<double> latency;
  std::map<std::string, std::vector<double>> stages;
  std::vector<const app::FrameRecord*> processed;  // not dropped by the full frontend queue
  for (const app::FrameRecord& r : trace) {
    if (r.latency_ms < 0) continue;
    processed.push_back(&r);
    ++s.frames;
    s.keyframes += r.keyframe ? 1 : 0;
    latency.push_back(r.latency_ms);
    s.wall_s = std::max(s.wall_s, r.read_s + r.latency_ms / 1000);
    for (const StageColumn& stage : kStages) {
      if (!stage.per_keyframe || r.keyframe) stages[stage.name].push_back(r.*stage.ms);
    }
  }
  s.frames_per_s = s.wall_s > 0 ? static_cast<double>(s.frames) / s.wall_s : 0;
  s.latency_ms = quantilesOf(std::move(latency));
  for (auto& [stage, values] : stages) s.stage_ms[stage] = quantilesOf(std::move(values));
  if (!processed.empty()) {
    const app::FrameRecord& early = *processed[processed.size() / 10];
    const app::FrameRecord& last = *processed.back();
    if (early.map_bytes > 0) {
      s.map_bytes_growth =
          static_cast<double>(last.map_bytes) / static_cast<double>(early.map_bytes);
    }
    if (early.rss_bytes > 0) {
      s.rss_growth = static_cast<double>(last.rss_bytes) / static_cast<double>(early.rss_bytes);
    }
  }
  return s;
}

std::vector<MarkdownTable> markdownTables(std::string_view text) {
  std::vector<std::string> lines;
  std::istringstream in{std::string(text)};
  for (std::string line; std::getline(in, line);) lines.push_back(trim(line));
  std::vector<MarkdownTable> tables;
  std::string title;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!isTableLine(lines[i])) {
      if (!lines[i].empty()) title = lines[i];
      continue;
    }
    if (i + 1 >= lines.size() || !isTableLine(lines[i + 1]) ||
        !isSeparator(tableCells(lines[i + 1]))) {
      continue;  // a stray bar, not a table
    }
    MarkdownTable& table = tables.emplace_back();
    table.title = title;
    table.header = tableCells(lines[i]);
    for (i += 2; i < lines.size() && isTableLine(lines[i]); ++i)
      table.rows.push_back(tableCells(lines[i]));
    title.clear();
    --i;
  }
  return tables;
}

std::string pacingOf(const ReplaySummary& s) {
  if (!s.realtime) return "as fast as possible";
  if (s.playback_speed == 1) return "recorded rate";
  return "recorded rate x" + fixed(s.playback_speed, 1);
}

nlohmann::json resultsJson(const BenchReport& report) {
  nlohmann::json json = {{"machine", report.machine}};
  json["replays"] = nlohmann::json::array();
  for (const ReplaySummary& s : report.replays) {
    nlohmann::json replay = {
        {"name", s.name},
        {"source", s.source},
        {"pacing", pacingOf(s)},
        {"frames", s.frames},
        {"keyframes", s.keyframes},
        {"frames_dropped", s.frames_dropped},
        {"wall_s", s.wall_s},
        {"frames_per_s", s.frames_per_s},
        {"latency_ms", quantilesJson(s.latency_ms)},
        {"peak_rss_bytes", s.peak_rss_bytes},
        {"map_bytes", s.map_bytes},
        {"map_cells", s.map_cells},
        {"map_surface_m2", s.map_surface_m2},
        {"map_bytes_per_m2",
         s.map_surface_m2 > 0 ? static_cast<double>(s.map_bytes) / s.map_surface_m2 : 0.0},
        {"map_bytes_growth", s.map_bytes_growth},
        {"rss_growth", s.rss_growth}};
    for (const auto& [stage, q] : s.stage_ms) replay["stage_ms"][stage] = quantilesJson(q);
    json["replays"].push_back(std::move(replay));
  }
  json["benchmarks"] = nlohmann::json::object();
  for (const BenchOutput& bench : report.benches) {
    nlohmann::json& entry = json["benchmarks"][bench.binary];
    entry["tables"] = nlohmann::json::array();
    for (const MarkdownTable& table : markdownTables(bench.text)) {
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& row : table.rows) {
        nlohmann::json object = nlohmann::json::object();
        for (size_t c = 0; c < row.size() && c < table.header.size(); ++c)
          object[table.header[c]] = row[c];
        rows.push_back(std::move(object));
      }
      entry["tables"].push_back({{"title", table.title}, {"rows", std::move(rows)}});
    }
    if (!bench.benchmark.is_null()) entry["google_benchmark"] = bench.benchmark;
  }
  return json;
}

std::string resultsMarkdown(const BenchReport& report) {
  std::ostringstream md;
  md << "# Flatland benchmark results\n\n";
  for (const auto& [key, value] : report.machine.items()) {
    md << "- " << key << ": " << (value.is_string() ? value.get<std::string>() : value.dump())
       << "\n";
  }
  md << "\nReproduce with `./flatland bench`.\n\n## Whole-pipeline replays\n\n"
        "Latency: from the frame's delivery by the source to the frontend's end, or for a "
        "keyframe to its cells published to the planner and the streamer. Stage times are "
        "means per frame (source, depth, odometry) or per keyframe (mapper, publish); map "
        "B/m2 is the map's memory over its occupied cells' area.\n\n"
        "| replay | pacing | frames | keyframes | dropped | frames/s | latency p50 ms | "
        "latency p99 ms | source ms | depth ms | odometry ms | mapper ms | publish ms | peak "
        "RSS MB | map MB | map B/m2 | map growth | RSS growth |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ReplaySummary& s : report.replays) {
    auto stage = [&](const char* name) {
      const auto it = s.stage_ms.find(name);
      return it == s.stage_ms.end() ? std::string("-") : fixed(it->second.mean, 1);
    };
    md << "| " << s.name << " | " << pacingOf(s) << " | " << s.frames << " | " << s.keyframes
       << " | " << s.frames_dropped << " | " << fixed(s.frames_per_s, 1) << " | "
       << fixed(s.latency_ms.p50, 1) << " | " << fixed(s.latency_ms.p99, 1) << " | "
       << stage("source") << " | " << stage("depth") << " | " << stage("odometry") << " | "
       << stage("mapper") << " | " << stage("publish") << " | "
       << fixed(megabytes(s.peak_rss_bytes), 0) << " | " << fixed(megabytes(s.map_bytes), 1)
       << " | "
       << (s.map_surface_m2 > 0 ? fixed(static_cast<double>(s.map_bytes) / s.map_surface_m2, 0)
                                : std::string("-"))
       << " | " << fixed(s.map_bytes_growth, 2) << " | " << fixed(s.rss_growth, 2) << " |\n";
  }
  md << "\nMap and RSS growth: at the end against a tenth of the way in.\n";
  for (const ReplaySummary& s : report.replays) {
    md << "\n![" << s.name << ": time per stage per frame](stages-" << s.name << ".svg)\n!["
       << s.name << ": memory per frame](memory-" << s.name << ".svg)\n";
  }
  md << "\n## Micro-benchmarks\n";
  for (const BenchOutput& bench : report.benches) {
    md << "\n### " << bench.binary << "\n";
    for (const MarkdownTable& table : markdownTables(bench.text)) {
      md << "\n";
      if (!table.title.empty()) md << table.title << "\n\n";
      auto row = [&](const std::vector<std::string>& cells) {
        md << "|";
        for (const auto& cell : cells) md << " " << cell << " |";
        md << "\n";
      };
      row(table.header);
      md << "|";
      for (size_t c = 0; c < table.header.size(); ++c) md << "---|";
      md << "\n";
      for (const auto& r : table.rows) row(r);
    }
  }
  return md.str();
}

}  // namespace flatland::evaluation
