// libFuzzer target: every dataset adapter's parsers (TUM lists, 7-Scenes intrinsics, gravity
// and poses, Karlsruhe calib and INS, EuRoC sensor.yaml and csv, Middlebury calib and PFM,
// PCD clouds and poses). An input is "KIND/FILE\n" followed by that file's new content: the
// file is replaced in a small valid dataset of that kind, the dataset is opened and its first
// frames read, and every error must come back as a Status.
//
// The datasets are built from the seed corpus (tests/fuzz/corpus/datasets: each seed is a
// valid file in the same format) plus blank images of the sizes the seeds declare.
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.h"
#include "sensors/frame_source.h"

namespace fs = std::filesystem;

namespace {

struct Datasets {
  fs::path root;
  std::map<std::string, std::string> files;  // "KIND/FILE" -> the seed's content
};

// "KIND/FILE\n" + content.
std::pair<std::string, std::string> splitInput(const std::string& input) {
  const size_t newline = input.find('\n');
  if (newline == std::string::npos) return {};
  return {input.substr(0, newline), input.substr(newline + 1)};
}

void writeFile(const fs::path& path, const std::string& content) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
}

const Datasets& datasets() {
  static const Datasets d = [] {
    Datasets out;
    out.root = flatland::fuzz::scratchDir() / "datasets";
    for (const auto& entry : fs::directory_iterator(FLATLAND_FUZZ_DATASET_SEEDS)) {
      std::ifstream in(entry.path(), std::ios::binary);
      const std::string input((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
      auto [name, content] = splitInput(input);
      writeFile(out.root / name, content);
      out.files.emplace(std::move(name), std::move(content));
    }
    // The images the seeds name: RGB-D at the fixed 640x480 of TUM and 7-Scenes, stereo
    // pairs at the 32x24 the seeds' calibrations declare.
    const cv::Mat color(480, 640, CV_8UC3, cv::Scalar(90, 120, 150));
    const cv::Mat depth(480, 640, CV_16UC1, cv::Scalar(5000));
    const cv::Mat gray(24, 32, CV_8UC1, cv::Scalar(128));
    auto image = [&out](const std::string& name, const cv::Mat& m) {
      fs::create_directories((out.root / name).parent_path());
      cv::imwrite((out.root / name).string(), m);
    };
    image("tum/rgb/0.png", color);
    image("tum/depth/0.png", depth);
    image("7scenes/frame-000000.color.png", color);
    image("7scenes/frame-000000.depth.png", depth);
    image("kitti/I1_000000.png", gray);
    image("kitti/I2_000000.png", gray);
    image("euroc/mav0/cam0/data/1000000000.png", gray);
    image("euroc/mav0/cam1/data/1000000000.png", gray);
    image("middlebury/im0.png", gray);
    image("middlebury/im1.png", gray);
    return out;
  }();
  return d;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const Datasets& d = datasets();
  const auto [name, content] = splitInput(std::string(reinterpret_cast<const char*>(data), size));
  const auto seed = d.files.find(name);
  if (seed == d.files.end()) return 0;  // names no file of the datasets
  const std::string kind = name.substr(0, name.find('/'));
  writeFile(d.root / name, content);
  flatland::sensors::SourceConfig config;
  config.uri = kind + ":" + (d.root / kind).string();
  auto source = flatland::sensors::openSource(config, {});
  if (source.ok()) {
    flatland::sensors::Frame frame;
    for (int i = 0; i < 3; ++i) {
      auto got = (*source)->next(frame);
      if (!got.ok() || !*got) break;
    }
  }
  writeFile(d.root / name, seed->second);
  return 0;
}
