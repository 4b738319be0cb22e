// flatland-eval: offline measurements on datasets and synthetic worlds.
//   flatland-eval stereo --source middlebury:DIR [--config FILE] [--set k=v]... [--json]
//   flatland-eval ate --gt FILE --est FILE [--max-dt 0.02] [--align se3|sim3|none] [--json]
//   flatland-eval rpe --gt FILE --est FILE [--max-dt 0.02] [--delta 1] [--delta-unit s|f]
#include <boost/program_options.hpp>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/app_config.h"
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
    "  rpe      relative pose error (TUM benchmark definition)\n\n"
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
    "Every command takes --json.\n";

struct CommonOptions {
  std::string source, config_path = "config/default.yaml";
  std::vector<std::string> overrides;
  int64_t max_frames = 0;
  bool json = false;
  std::string gt, est, gt_times, est_times, align = "se3", delta_unit = "s";
  double max_dt = 0.02, delta = 1;
};

StatusOr<CommonOptions> parseCommon(const std::string& command, int argc, char** argv) {
  CommonOptions o;
  po::options_description options;
  auto add = options.add_options();
  add("json", po::bool_switch(&o.json));
  if (command == "stereo") {
    add("source", po::value(&o.source)->required());
    add("config", po::value(&o.config_path));
    add("set", po::value(&o.overrides)->composing());
    add("max-frames", po::value(&o.max_frames));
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
  auto source = sensors::openSource(source_config, config->synthetic_noise);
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

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kUsage;
    return argc < 2 ? kExitUsage : 0;
  }
  const std::string command = argv[1];
  const auto options = parseCommon(command, argc - 1, argv + 1);
  if (!options.ok()) {
    std::cerr << "flatland-eval " << command << ": " << options.status().message() << "\n\n"
              << kUsage;
    return kExitUsage;
  }
  if (command == "stereo") return runStereo(*options);
  if (command == "ate" || command == "rpe") return runTrajectory(command, *options);
  std::cerr << "flatland-eval: unknown command '" << command << "'\n\n" << kUsage;
  return kExitUsage;
}
