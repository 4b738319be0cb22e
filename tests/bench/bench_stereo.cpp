// Stereo matching, side by side on Middlebury Motorcycle, Aloe and the Karlsruhe pairs, all
// with the same disparity range and OpenCV's thread count: Flatland's default
// (config/default.yaml stereo section), the same at half resolution (stereo.downsample 2, the
// street setting), OpenCV StereoSGBM at its best (MODE_SGBM_3WAY with OpenCV's recommended
// P1 = 8 cn bs^2, P2 = 32 cn bs^2, block 5, uniqueness 10, speckle filter 100 / 2, left-right
// check 1 px: the headline peer), and StereoSGBM with its constructor's defaults (block 3,
// no smoothing, MODE_SGBM, no speckle filter) for reference. Prints bad-2.0, ms per pair and
// the time ratios to the tuned peer.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "app/app_config.h"
#include "sensors/frame_source.h"
#include "stereo/stereo_evaluation.h"
#include "test_data.h"

namespace flatland::stereo {
namespace {

struct Dataset {
  const char* name;
  std::string uri;
  int64_t max_frames;
};

const std::vector<Dataset>& datasets() {
  static const std::vector<Dataset> list = {
      {"motorcycle", "middlebury:" + flatland::testing::dataPath("stereo/middlebury-motorcycle"),
       0},
      {"aloe", "middlebury:" + flatland::testing::dataPath("stereo/opencv-samples"), 0},
      {"karlsruhe",
       "kitti:" + flatland::testing::dataPath("stereo/karlsruhe-2010-03-09-drive-0023-dev"), 10},
  };
  return list;
}

const app::AppConfig& config() {
  static const app::AppConfig c = [] {
    auto loaded = app::loadAppConfig(std::string(FLATLAND_SOURCE_DIR) + "/config/default.yaml", {});
    FLATLAND_CHECK(loaded.ok(), loaded.status().toString());
    return *loaded;
  }();
  return c;
}

// OpenCV StereoSGBM as `sgbm` is set, its 16-bit fixed-point disparities as pixels (NaN where
// it found none).
DisparityFunction opencv(cv::Ptr<cv::StereoSGBM> sgbm) {
  return [sgbm](const GrayImage& left, const GrayImage& right) -> StatusOr<DisparityImage> {
    cv::Mat fixed;
    sgbm->compute(
        cv::Mat(left.height(), left.width(), CV_8UC1, const_cast<uint8_t*>(left.data())),
        cv::Mat(right.height(), right.width(), CV_8UC1, const_cast<uint8_t*>(right.data())), fixed);
    DisparityImage d(left.width(), left.height());
    for (int y = 0; y < fixed.rows; ++y) {
      for (int x = 0; x < fixed.cols; ++x) {
        const int16_t v = fixed.at<int16_t>(y, x);
        d.at(x, y) = v <= 0 ? std::nanf("") : v / 16.0f;
      }
    }
    return d;
  };
}

// The constructor's defaults: blockSize 3, P1 = P2 = 0, MODE_SGBM, no speckle filter.
DisparityFunction opencvDefault() {
  return opencv(cv::StereoSGBM::create(0, config().stereo.num_disparities));
}

// OpenCV's recommended settings for a grey image (cn = 1), three-way on all threads.
DisparityFunction opencvTuned() {
  constexpr int kBlock = 5;
  return opencv(cv::StereoSGBM::create(0, config().stereo.num_disparities, kBlock,
                                       8 * kBlock * kBlock, 32 * kBlock * kBlock, 1, 63, 10, 100, 2,
                                       cv::StereoSGBM::MODE_SGBM_3WAY));
}

DisparityFunction flatland(int downsample) {
  StereoConfig stereo = config().stereo;
  stereo.downsample = downsample;
  auto matcher = std::make_shared<StereoMatcher>(stereo);
  return [matcher](const GrayImage& l, const GrayImage& r) { return matcher->compute(l, r); };
}

std::map<std::string, StereoEvaluation>& results() {
  static std::map<std::string, StereoEvaluation> r;
  return r;
}

void BM_Stereo(benchmark::State& state, const Dataset& dataset, const std::string& method) {
  const DisparityFunction matcher = method == "flatland"           ? flatland(1)
                                    : method == "flatland_half"    ? flatland(2)
                                    : method == "opencv_sgbm_3way" ? opencvTuned()
                                                                   : opencvDefault();
  StereoEvaluation last;
  for (auto _ : state) {
    sensors::SourceConfig source_config;
    source_config.uri = dataset.uri;
    source_config.max_frames = dataset.max_frames;
    auto source = sensors::openSource(source_config, config().synthetic_noise);
    if (!source.ok()) return state.SkipWithError(source.status().message().c_str());
    auto result = evaluateStereo(**source, matcher);
    if (!result.ok()) return state.SkipWithError(result.status().message().c_str());
    last = *result;
  }
  state.counters["ms_per_pair"] = last.mean_ms_per_pair;
  if (last.pairs_with_truth > 0) state.counters["bad2_pct"] = 100 * last.bad_fraction;
  results()[std::string(dataset.name) + "/" + method] = last;
}

void registerAll() {
  for (const auto& d : datasets()) {
    for (const char* method :
         {"flatland", "flatland_half", "opencv_sgbm_3way", "opencv_sgbm_default"}) {
      benchmark::RegisterBenchmark(
          (std::string("BM_Stereo/") + d.name + "/" + method).c_str(),
          [&d, m = std::string(method)](benchmark::State& s) { BM_Stereo(s, d, m); })
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
}

}  // namespace
}  // namespace flatland::stereo

int main(int argc, char** argv) {
  using namespace flatland::stereo;
  benchmark::Initialize(&argc, argv);
  if (!std::filesystem::is_directory(flatland::testing::dataRoot())) {
    std::printf("bench_stereo: data folder %s absent, nothing to measure\n",
                flatland::testing::dataRoot().c_str());
    return 0;
  }
  registerAll();
  benchmark::RunSpecifiedBenchmarks();
  std::printf(
      "\nOpenCV threads: %d for every row (cv::getNumThreads)\n"
      "| dataset | Flatland bad-2.0 | half-res bad-2.0 | OpenCV 3-way tuned bad-2.0 | "
      "OpenCV default bad-2.0 | Flatland ms | half-res ms | OpenCV tuned ms | OpenCV default ms | "
      "Flatland / tuned time | half-res / tuned time |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n",
      cv::getNumThreads());
  for (const auto& d : datasets()) {
    const auto get = [&](const char* method) {
      const auto it = results().find(std::string(d.name) + "/" + method);
      return it == results().end() ? nullptr : &it->second;
    };
    const StereoEvaluation *ours = get("flatland"), *half = get("flatland_half"),
                           *tuned = get("opencv_sgbm_3way"), *plain = get("opencv_sgbm_default");
    if (!ours || !half || !tuned || !plain) continue;
    auto pct = [](const StereoEvaluation& e) {
      return e.pairs_with_truth > 0 ? std::to_string(100 * e.bad_fraction).substr(0, 5) + " %"
                                    : std::string("n/a");
    };
    const double peer_ms = tuned->mean_ms_per_pair;
    std::printf("| %s | %s | %s | %s | %s | %.1f | %.1f | %.1f | %.1f | %.2f | %.2f |\n", d.name,
                pct(*ours).c_str(), pct(*half).c_str(), pct(*tuned).c_str(), pct(*plain).c_str(),
                ours->mean_ms_per_pair, half->mean_ms_per_pair, peer_ms, plain->mean_ms_per_pair,
                ours->mean_ms_per_pair / peer_ms, half->mean_ms_per_pair / peer_ms);
  }
  benchmark::Shutdown();
  return 0;
}
