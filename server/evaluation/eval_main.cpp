// flatland-eval: offline measurements on datasets and synthetic worlds.
//   flatland-eval stereo --source middlebury:DIR [--config FILE] [--set k=v]... [--json]
//   flatland-eval ate --gt FILE --est FILE [--max-dt 0.02] [--align se3|sim3|none] [--json]
//   flatland-eval rpe --gt FILE --est FILE [--max-dt 0.02] [--delta 1] [--delta-unit s|f]
//   flatland-eval labels --world FILE --map FILE.flmap [--config FILE] [--set k=v]...
//   flatland-eval ground --cloud FILE.pcd --reference FILE.pcd [--config FILE] [--set k=v]...
//   flatland-eval bench-report --dir DIR [--replay NAME]... [--commit SHA]
#include <sys/utsname.h>

#include <boost/program_options.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "app/app_config.h"
#include "app/flatland_home.h"
#include "core/text_file.h"
#include "evaluation/bench_report.h"
#include "evaluation/label_evaluation.h"
#include "evaluation/terrain_evaluation.h"
#include "mapping/map_file.h"
#include "odometry/trajectory_evaluation.h"
#include "sensors/frame_source.h"
#include "stereo/stereo_evaluation.h"

namespace {

namespace po = boost::program_options;
using namespace flatland;
constexpr int kExitUsage = 2;
constexpr int kExitFailure = 1;

const char* kUsage =
    "Usage: flatland-eval COMMAND [options]\n\n"
    "Commands:\n"
    "  stereo   bad-2.0 pixel rate against ground-truth disparity, and time per pair\n"
    "  ate      absolute trajectory error (TUM benchmark definition)\n"
    "  rpe      relative pose error (TUM benchmark definition)\n"
    "  labels   label accuracy, stair treads and plane error of a map against its world\n"
    "  ground   precision and recall of the ground label on an airborne lidar cloud\n"
    "  bench-report  results.json and results.md from the outputs of ./flatland bench\n\n"
    "stereo options:\n"
    "  --source KIND:PATH   frame source (e.g. middlebury:DIR, kitti:DIR, synthetic:NAME)\n"
    "  --config FILE        configuration (default config/default.yaml)\n"
    "  --set KEY=VALUE      override a config value (repeatable)\n"
    "  --max-frames N       stop after N frames\n"
    "ate / rpe options:\n"
    "  --gt FILE --est FILE trajectories: TUM, KITTI (12 numbers a line), EuRoC .csv or a\n"
    "                       7-Scenes pose folder\n"
    "  --gt-times FILE      timestamps of a KITTI ground truth (--est-times likewise)\n"
    "  --max-dt S           association tolerance in seconds (default 0.02)\n"
    "  --align A            ate: se3 (default), sim3 or none\n"
    "  --delta D            rpe: offset between compared poses (default 1)\n"
    "  --delta-unit U       rpe: s (seconds, default) or f (frames)\n"
    "labels options:\n"
    "  --world FILE         the synthetic world (config/worlds/NAME.yaml) the map was built in\n"
    "  --map FILE           the map (.flmap, e.g. from flatland-server --headless --save-map)\n"
    "  --config, --set      as for stereo (the mapping section must match the map)\n"
    "  --list-errors        print every mislabelled polygon\n"
    "ground options:\n"
    "  --cloud FILE         a PCD cloud in a frame with z up (e.g. an ISPRS sampNN-utm.pcd)\n"
    "  --reference FILE     a PCD of the cloud's bare-earth points (sampNN-utm-ground.pcd)\n"
    "  --config, --set      as for stereo; default config/terrain.yaml (its mapping section)\n"
    "bench-report options:\n"
    "  --dir DIR            where the benchmarks wrote NAME.txt (their output) and NAME.json\n"
    "                       (Google Benchmark), and each replay NAME.trace.csv and\n"
    "                       NAME.report.json (flatland-server --trace, --report)\n"
    "  --replay NAME        a replay to summarise (repeatable, in table order)\n"
    "  --commit SHA         the commit measured, for the machine block\n"
    "Every command but bench-report takes --json.\n";

struct CommonOptions {
  std::string source, config_path = "config/default.yaml";
  std::vector<std::string> overrides;
  int64_t max_frames = 0;
  bool json = false;
  std::string gt, est, gt_times, est_times, align = "se3", delta_unit = "s";
  std::string world, map;
  std::string cloud, reference;
  std::string dir, commit;
  std::vector<std::string> replays;
  bool list_errors = false;
  double max_dt = 0.02, delta = 1;
};

StatusOr<CommonOptions> parseCommon(const std::string& command, int argc, char** argv) {
  CommonOptions o;
  po::options_description options;
  auto add = options.add_options();
  add("json", po::bool_switch(&o.json));
  if (command == "ground") o.config_path = "config/terrain.yaml";
  if (command == "stereo" || command == "labels" || command == "ground") {
    add("config", po::value(&o.config_path));
    add("set", po::value(&o.overrides)->composing());
  }
  if (command == "stereo") {
    add("source", po::value(&o.source)->required());
    add("max-frames", po::value(&o.max_frames));
  } else if (command == "bench-report") {
    add("dir", po::value(&o.dir)->required());
    add("replay", po::value(&o.replays)->composing());
    add("commit", po::value(&o.commit));
  } else if (command == "labels") {
    add("world", po::value(&o.world)->required());
    add("map", po::value(&o.map)->required());
    add("list-errors", po::bool_switch(&o.list_errors));
  } else if (command == "ground") {
    add("cloud", po::value(&o.cloud)->required());
    add("reference", po::value(&o.reference)->required());
  } else {
    add("gt", po::value(&o.gt)->required());
    add("est", po::value(&o.est)->required());
    add("gt-times", po::value(&o.gt_times));
    add("est-times", po::value(&o.est_times));
    add("max-dt", po::value(&o.max_dt));
    if (command == "ate") add("align", po::value(&o.align));
    if (command == "rpe") {
      add("delta", po::value(&o.delta));
      add("delta-unit", po::value(&o.delta_unit));
    }
  }
  try {
    po::variables_map vm;
    po::store(po::command_line_parser(argc, argv).options(options).run(), vm);
    po::notify(vm);
    // The default configuration comes from the Flatland home when it is not in this folder.
    if (!vm.count("config")) o.config_path = app::resolveDataPath(o.config_path);
  } catch (const po::error& e) {
    return invalidArgument(e.what());
  }
  return o;
}

int runStereo(const CommonOptions& o) {
  std::vector<std::string> overrides = o.overrides;
  const auto config = app::loadAppConfig(o.config_path, overrides);
  if (!config.ok()) {
    std::cerr << "flatland-eval: invalid configuration:\n" << config.status().message() << "\n";
    return kExitUsage;
  }
  sensors::SourceConfig source_config = config->source;
  source_config.uri = o.source;
  source_config.max_frames = o.max_frames;
  sensors::SyntheticNoiseConfig noise = config->synthetic_noise;
  noise.render_right_image = true;  // a synthetic world's stereo pair
  auto source = sensors::openSource(source_config, noise);
  if (!source.ok()) {
    std::cerr << "flatland-eval: " << source.status().message() << "\n";
    return kExitFailure;
  }
  const stereo::StereoMatcher matcher(config->stereo);
  const auto result = stereo::evaluateStereo(
      **source, [&](const GrayImage& l, const GrayImage& r) { return matcher.compute(l, r); });
  if (!result.ok()) {
    std::cerr << "flatland-eval: " << result.status().message() << "\n";
    return kExitFailure;
  }
  if (o.json) {
    std::cout << nlohmann::json{{"source", o.source},
                                {"pairs", result->pairs},
                                {"pairs_with_truth", result->pairs_with_truth},
                                {"bad_2_0", result->bad_fraction},
                                {"density", result->density},
                                {"ms_per_pair", result->mean_ms_per_pair}}
                     .dump(2)
              << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(2) << "source          " << o.source << "\n"
            << "pairs           " << result->pairs << "\n";
  if (result->pairs_with_truth > 0) {
    std::cout << "bad-2.0         " << 100 * result->bad_fraction
              << " %  (missing estimates count as bad; density " << 100 * result->density
              << " %)\n";
  } else {
    std::cout << "bad-2.0         n/a (the source has no ground-truth disparity)\n";
  }
  std::cout << "time per pair   " << result->mean_ms_per_pair << " ms\n";
  return 0;
}

int fail(const Status& status) {
  std::cerr << "flatland-eval: " << status.message() << "\n";
  return status.code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
}

// A pairing that leaves most estimated poses without a true one compares the wrong poses
// (KITTI files without both timestamp files): refused rather than scored.
Status checkPairing(size_t pairs, size_t estimated, size_t truth, const CommonOptions& o) {
  if (2 * pairs >= std::min(estimated, truth)) return okStatus();
  std::string hint;
  if (o.gt_times.empty() != o.est_times.empty())
    hint = "; KITTI files need both --gt-times and --est-times";
  return failedPrecondition("only " + std::to_string(pairs) + " of " + std::to_string(estimated) +
                            " estimated and " + std::to_string(truth) +
                            " true poses pair within --max-dt " + std::to_string(o.max_dt) +
                            " s: the timestamps do not match" + hint);
}

int runTrajectory(const std::string& command, const CommonOptions& o) {
  const auto gt = odometry::readTrajectory(o.gt, o.gt_times);
  if (!gt.ok()) return fail(gt.status());
  const auto est = odometry::readTrajectory(o.est, o.est_times);
  if (!est.ok()) return fail(est.status());
  if (!(o.max_dt > 0)) return fail(invalidArgument("--max-dt must be positive"));
  std::cout << std::fixed << std::setprecision(6);
  if (command == "ate") {
    const auto alignment = odometry::parseAlignment(o.align);
    if (!alignment.ok()) return fail(alignment.status());
    const auto ate = odometry::computeAte(*est, *gt, o.max_dt, *alignment);
    if (!ate.ok()) return fail(ate.status());
    if (Status s = checkPairing(ate->pairs, est->size(), gt->size(), o); !s.ok()) return fail(s);
    if (o.json) {
      std::cout << nlohmann::json{{"pairs", ate->pairs},   {"rmse_m", ate->rmse_m},
                                  {"mean_m", ate->mean_m}, {"median_m", ate->median_m},
                                  {"max_m", ate->max_m},   {"scale", ate->scale},
                                  {"align", o.align}}
                       .dump(2)
                << "\n";
    } else {
      std::cout << "pairs      " << ate->pairs << "\nATE rmse   " << ate->rmse_m
                << " m\nATE mean   " << ate->mean_m << " m\nATE median " << ate->median_m
                << " m\nATE max    " << ate->max_m << " m\n";
      if (*alignment == odometry::Alignment::kSim3)
        std::cout << "scale      " << ate->scale << "\n";
    }
    return 0;
  }
  if (o.delta_unit != "s" && o.delta_unit != "f") {
    return fail(invalidArgument("--delta-unit must be s or f, got '" + o.delta_unit + "'"));
  }
  const auto rpe = odometry::computeRpe(*est, *gt, o.max_dt, o.delta, o.delta_unit == "f");
  if (!rpe.ok()) return fail(rpe.status());
  if (o.json) {
    std::cout << nlohmann::json{{"pairs", rpe->pairs},
                                {"translation_rmse_m", rpe->translation_rmse_m},
                                {"translation_mean_m", rpe->translation_mean_m},
                                {"translation_median_m", rpe->translation_median_m},
                                {"rotation_rmse_deg", rpe->rotation_rmse_deg},
                                {"rotation_mean_deg", rpe->rotation_mean_deg}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << "pairs              " << rpe->pairs << "\nRPE trans rmse     "
              << rpe->translation_rmse_m << " m\nRPE trans mean     " << rpe->translation_mean_m
              << " m\nRPE trans median   " << rpe->translation_median_m << " m\nRPE rot rmse       "
              << rpe->rotation_rmse_deg << " deg\nRPE rot mean       " << rpe->rotation_mean_deg
              << " deg\n";
  }
  return 0;
}

constexpr Label kReportedLabels[] = {Label::kGround, Label::kLevel, Label::kVertical,
                                     Label::kStairs, Label::kUnknown};

// Why the map at hand (made from `source`, as its file records) cannot be scored against the
// world file `world`, or empty: it was made from another world, or from no synthetic world.
std::string worldMismatch(const std::string& source, const std::string& world) {
  if (source.empty()) return {};  // not recorded
  const std::string world_name = std::filesystem::path(world).stem().string();
  if (!source.starts_with("synthetic:"))
    return "the map was made from " + source + ", not from a synthetic world";
  const std::string made_in =
      std::filesystem::path(source.substr(std::string("synthetic:").size())).stem().string();
  if (made_in == world_name) return {};
  return "the map was made in world " + made_in + ", not " + world_name +
         ": these figures compare it with the wrong ground truth";
}

int runLabels(const CommonOptions& o) {
  const auto config = app::loadAppConfig(o.config_path, o.overrides);
  if (!config.ok()) return fail(config.status());
  const auto world = sensors::SyntheticWorld::load(o.world);
  if (!world.ok()) return fail(world.status());
  const auto map = mapping::loadMap(o.map, config->mapping);
  if (!map.ok()) return fail(map.status());
  const auto source = mapping::storedMapSource(o.map);
  if (!source.ok()) return fail(source.status());
  std::vector<mapping::MapPolygon> polygons;
  for (const auto& [key, cell] : map->cells()) {
    polygons.insert(polygons.end(), cell.polygons.begin(), cell.polygons.end());
  }
  const evaluation::LabelEvaluation e =
      evaluation::evaluateLabels(polygons, *world, 2 * config->mapping.merge_distance_m + 0.01);
  const double reduction =
      static_cast<double>(map->polygonCount()) / std::max<size_t>(1, map->refinedPolygons().size());
  nlohmann::json json = {{"polygons", map->polygonCount()},
                         {"refined_polygons", map->refinedPolygons().size()},
                         {"reduction_factor", reduction},
                         {"plane_rms_m", e.plane_rms_m},
                         {"unmatched_area_m2", e.unmatched_area_m2},
                         {"stair_tread_recall", e.stairTreadRecall()}};
  for (Label label : kReportedLabels) {
    const int i = static_cast<int>(label);
    json["labels"][std::string(labelName(label))] = {{"true_area_m2", e.true_area_m2[i]},
                                                     {"accuracy", e.accuracy(label)}};
  }
  for (const auto& f : map->stairs()) {
    json["stairs"].push_back({{"steps", f.steps}, {"rise_m", f.rise_m}, {"run_m", f.run_m}});
  }
  if (const std::string warning = worldMismatch(*source, o.world); !warning.empty()) {
    json["warning"] = warning;
    std::cerr << "flatland-eval labels: warning: " << warning << "\n";
  }
  if (o.json) {
    std::cout << json.dump(2) << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(3) << "polygons            " << map->polygonCount()
            << " (refined " << map->refinedPolygons().size() << ", reduction " << reduction
            << ")\n";
  for (Label label : kReportedLabels) {
    const int i = static_cast<int>(label);
    if (e.true_area_m2[i] <= 0) continue;
    std::cout << std::left << std::setw(20) << std::string(labelName(label)) + " accuracy"
              << 100 * e.accuracy(label) << " %  of " << e.true_area_m2[i] << " m2";
    for (int q = 1; q < kLabelCount; ++q) {  // where the rest went
      if (q != i && e.confusion_m2[i][q] > 0.005 * e.true_area_m2[i]) {
        std::cout << ", " << e.confusion_m2[i][q] << " m2 as " << labelName(static_cast<Label>(q));
      }
    }
    std::cout << "\n";
  }
  std::cout << "stair treads        " << 100 * e.stairTreadRecall() << " %  labelled stairs\n"
            << "plane rms           " << 1000 * e.plane_rms_m << " mm\n"
            << "unmatched area      " << e.unmatched_area_m2 << " m2\n";
  if (o.list_errors) {
    for (const auto& m : e.mislabels) {
      std::cout << "mislabel polygon " << m.polygon_id << " at (" << m.centroid_W.transpose()
                << ") normal (" << m.normal_W.transpose() << ") " << labelName(m.truth) << " -> "
                << labelName(m.predicted) << ", " << m.area_m2 << " m2\n";
    }
  }
  for (const auto& f : map->stairs()) {
    std::cout << "stairs flight       " << f.steps << " steps, rise " << f.rise_m << " m, run "
              << f.run_m << " m\n";
  }
  return 0;
}

int runGround(const CommonOptions& o) {
  const auto config = app::loadAppConfig(o.config_path, o.overrides);
  if (!config.ok()) return fail(config.status());
  const auto e = evaluation::evaluateTerrain(o.cloud, o.reference, config->mapping);
  if (!e.ok()) return fail(e.status());
  const evaluation::GroundPointEvaluation& p = e->points;
  if (o.json) {
    std::cout << nlohmann::json{{"cloud", o.cloud},
                                {"points", p.points()},
                                {"reference_ground_points", e->reference_ground_points},
                                {"polygons", e->polygons},
                                {"ground_polygons", e->ground_polygons},
                                {"precision", p.precision()},
                                {"recall", p.recall()},
                                {"type_i_error", p.typeIError()},
                                {"type_ii_error", p.typeIIError()},
                                {"total_error", p.totalError()},
                                {"map_ms", e->map_ms}}
                     .dump(2)
              << "\n";
    return 0;
  }
  std::cout << std::fixed << std::setprecision(1) << "points              " << p.points() << " ("
            << e->reference_ground_points << " bare earth)\n"
            << "polygons            " << e->polygons << " (" << e->ground_polygons
            << " ground), mapped in " << e->map_ms << " ms\n"
            << "ground precision    " << 100 * p.precision() << " %\n"
            << "ground recall       " << 100 * p.recall() << " %\n"
            << "type I / II / total " << 100 * p.typeIError() << " / " << 100 * p.typeIIError()
            << " / " << 100 * p.totalError() << " %  (ISPRS filter test errors)\n";
  return 0;
}

// What the benchmarks ran on: CPU, cores, kernel, date and commit.
nlohmann::json machineJson(const std::string& commit) {
  std::string cpu = "unknown";
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  utsname uts{};
  uname(&uts);
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::ostringstream date;
  date << std::put_time(std::gmtime(&now), "%Y-%m-%d %H:%M UTC");
  return {{"cpu", cpu},
          {"cores", std::thread::hardware_concurrency()},
          {"kernel", std::string(uts.sysname) + " " + uts.release},
          {"date", date.str()},
          {"commit", commit.empty() ? "unknown" : commit}};
}

StatusOr<nlohmann::json> readJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return notFound("cannot open " + path);
  nlohmann::json json = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) return invalidArgument(path + " is not valid JSON");
  return json;
}

int runBenchReport(const CommonOptions& o) {
  namespace fs = std::filesystem;
  evaluation::BenchReport report{.machine = machineJson(o.commit), .replays = {}, .benches = {}};
  for (const std::string& name : o.replays) {
    const std::string base = (fs::path(o.dir) / name).string();
    const auto trace = evaluation::readTrace(base + ".trace.csv");
    if (!trace.ok()) return fail(trace.status());
    const auto json = readJsonFile(base + ".report.json");
    if (!json.ok()) return fail(json.status());
    report.replays.push_back(evaluation::summariseReplay(name, *trace, *json));
  }
  std::vector<fs::path> outputs;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(o.dir, error)) {
    const std::string file = entry.path().filename().string();
    if (file.rfind("bench_", 0) == 0 && entry.path().extension() == ".txt")
      outputs.push_back(entry.path());
  }
  if (error) return fail(notFound("cannot list " + o.dir + ": " + error.message()));
  std::sort(outputs.begin(), outputs.end());
  for (const fs::path& output : outputs) {
    std::ifstream in(output);
    std::ostringstream text;
    text << in.rdbuf();
    evaluation::BenchOutput bench{
        .binary = output.stem().string(), .text = text.str(), .benchmark = {}};
    fs::path gbench = output;
    if (auto json = readJsonFile(gbench.replace_extension(".json").string()); json.ok())
      bench.benchmark = json->value("benchmarks", nlohmann::json());
    report.benches.push_back(std::move(bench));
  }
  const std::string markdown = evaluation::resultsMarkdown(report);
  if (Status status = writeFileAtomically((fs::path(o.dir) / "results.json").string(),
                                          evaluation::resultsJson(report).dump(2) + "\n");
      !status.ok()) {
    return fail(status);
  }
  if (Status status = writeFileAtomically((fs::path(o.dir) / "results.md").string(), markdown);
      !status.ok()) {
    return fail(status);
  }
  std::cout << markdown;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kUsage;
    return argc < 2 ? kExitUsage : 0;
  }
  const std::string command = argv[1];
  for (int i = 2; i < argc; ++i) {
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::cout << kUsage;
      return 0;
    }
  }
  const auto options = parseCommon(command, argc - 1, argv + 1);
  if (!options.ok()) {
    std::cerr << "flatland-eval " << command << ": " << options.status().message() << "\n\n"
              << kUsage;
    return kExitUsage;
  }
  if (command == "stereo") return runStereo(*options);
  if (command == "ate" || command == "rpe") return runTrajectory(command, *options);
  if (command == "labels") return runLabels(*options);
  if (command == "ground") return runGround(*options);
  if (command == "bench-report") return runBenchReport(*options);
  std::cerr << "flatland-eval: unknown command '" << command << "'\n\n" << kUsage;
  return kExitUsage;
}
