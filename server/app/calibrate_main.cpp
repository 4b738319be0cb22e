// flatland-calibrate: calibrates a stereo camera from chessboard image pairs (OpenCV
// stereoCalibrate) and writes the calibration file the stereo sources that rectify raw pairs
// read (docs/sensors.md, "Stereo calibration files").
//   flatland-calibrate stereo --left 'left*.jpg' --right 'right*.jpg' --board 9x6
//                             --square 0.025 [-o stereo.yaml]

#include <glob.h>

#include <boost/program_options.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "sensors/image_codec.h"
#include "sensors/stereo_calibration.h"

namespace {

namespace po = boost::program_options;
using namespace flatland;
constexpr int kExitUsage = 2, kExitFailed = 1;

// The files a shell pattern matches, sorted.
std::vector<std::string> filesMatching(const std::string& pattern) {
  glob_t found{};
  std::vector<std::string> out;
  if (glob(pattern.c_str(), 0, nullptr, &found) == 0)
    out.assign(found.gl_pathv, found.gl_pathv + found.gl_pathc);
  globfree(&found);
  return out;
}

StatusOr<GrayImage> readGray(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return notFound("no such image " + path);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  return sensors::decodeGray(bytes, path);
}

StatusOr<sensors::Chessboard> parseBoard(const std::string& text, double square_m) {
  sensors::Chessboard board;
  board.square_m = square_m;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &board.columns, &board.rows, &extra) != 2 &&
      std::sscanf(text.c_str(), "%d%c%d", &board.columns, &x, &board.rows) != 3)
    return invalidArgument("--board " + text + ": inner corners as COLUMNSxROWS, e.g. 9x6");
  return board;
}

int calibrate(const po::variables_map& vm) {
  const auto fail = [](const Status& status) {
    std::cerr << "flatland-calibrate: " << status.message() << "\n";
    return kExitFailed;
  };
  auto board = parseBoard(vm["board"].as<std::string>(), vm["square"].as<double>());
  if (!board.ok()) return fail(board.status());
  const auto lefts = filesMatching(vm["left"].as<std::string>());
  const auto rights = filesMatching(vm["right"].as<std::string>());
  if (lefts.empty() || lefts.size() != rights.size())
    return fail(invalidArgument("--left matches " + std::to_string(lefts.size()) +
                                " files and --right " + std::to_string(rights.size()) +
                                ": they pair in sorted order, so they must match as many"));
  std::vector<std::pair<GrayImage, GrayImage>> pairs;
  for (size_t i = 0; i < lefts.size(); ++i) {
    auto left = readGray(lefts[i]);
    if (!left.ok()) return fail(left.status());
    auto right = readGray(rights[i]);
    if (!right.ok()) return fail(right.status());
    pairs.emplace_back(std::move(*left), std::move(*right));
  }
  std::vector<int> skipped;
  auto calibration = sensors::calibrateStereo(pairs, *board, &skipped);
  if (!calibration.ok()) return fail(calibration.status());
  const std::string out = vm["output"].as<std::string>();
  if (Status written = sensors::writeStereoCalibration(*calibration, out); !written.ok())
    return fail(written);
  nlohmann::json skipped_files = nlohmann::json::array();
  for (int i : skipped) skipped_files.push_back(lefts[i]);
  const nlohmann::json summary = {{"output", out},
                                  {"pairs", pairs.size()},
                                  {"pairs_used", calibration->pairs_used},
                                  {"skipped", skipped_files},
                                  {"rms_reprojection_px", calibration->rms_reprojection_px},
                                  {"baseline_m", calibration->t_R_L_m.norm()},
                                  {"left_fx_px", calibration->left.fx},
                                  {"right_fx_px", calibration->right.fx}};
  std::cout << summary.dump() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  po::options_description options("flatland-calibrate stereo");
  options.add_options()("help,h", "this help")("left", po::value<std::string>(),
                                               "left images, a shell pattern ('left*.jpg')")(
      "right", po::value<std::string>(), "right images, paired with the left in sorted order")(
      "board", po::value<std::string>()->default_value("9x6"),
      "the chessboard's inner corners, COLUMNSxROWS")(
      "square", po::value<double>()->default_value(0.025), "its square's edge in metres")(
      "output,o", po::value<std::string>()->default_value("stereo.yaml"),
      "the calibration file to write");
  po::positional_options_description positional;
  positional.add("command", 1);
  po::options_description all;
  all.add(options).add_options()("command", po::value<std::string>());
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "flatland-calibrate: " << e.what() << "\n" << options;
    return kExitUsage;
  }
  if (vm.count("help") || !vm.count("command")) {
    std::cout << options;
    return vm.count("help") ? 0 : kExitUsage;
  }
  if (vm["command"].as<std::string>() != "stereo") {
    std::cerr << "flatland-calibrate: unknown command '" << vm["command"].as<std::string>()
              << "' (stereo)\n";
    return kExitUsage;
  }
  if (!vm.count("left") || !vm.count("right")) {
    std::cerr << "flatland-calibrate stereo: --left and --right are required\n" << options;
    return kExitUsage;
  }
  return calibrate(vm);
}
