// flatland-eval: offline measurements on datasets and synthetic worlds.
//   flatland-eval stereo --source middlebury:DIR [--config FILE] [--set k=v]... [--json]
#include <boost/program_options.hpp>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/app_config.h"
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
    "  stereo   bad-2.0 pixel rate against ground-truth disparity, and time per pair\n\n"
    "Common options:\n"
    "  --source KIND:PATH   frame source (e.g. middlebury:DIR, kitti:DIR, synthetic:NAME)\n"
    "  --config FILE        configuration (default config/default.yaml)\n"
    "  --set KEY=VALUE      override a config value (repeatable)\n"
    "  --max-frames N       stop after N frames\n"
    "  --json               print the result as JSON\n";

struct CommonOptions {
  std::string source, config_path = "config/default.yaml";
  std::vector<std::string> overrides;
  int64_t max_frames = 0;
  bool json = false;
};

StatusOr<CommonOptions> parseCommon(int argc, char** argv) {
  CommonOptions o;
  po::options_description options;
  options.add_options()("source", po::value(&o.source)->required())(
      "config", po::value(&o.config_path))("set", po::value(&o.overrides)->composing())(
      "max-frames", po::value(&o.max_frames))("json", po::bool_switch(&o.json));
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

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kUsage;
    return argc < 2 ? kExitUsage : 0;
  }
  const std::string command = argv[1];
  const auto options = parseCommon(argc - 1, argv + 1);
  if (!options.ok()) {
    std::cerr << "flatland-eval " << command << ": " << options.status().message() << "\n\n"
              << kUsage;
    return kExitUsage;
  }
  if (command == "stereo") return runStereo(*options);
  std::cerr << "flatland-eval: unknown command '" << command << "'\n\n" << kUsage;
  return kExitUsage;
}
