// Map update per 640x480 keyframe (local model + merge + refinement + labels + points) on
// keyframes of synthetic:two_level rendered with stereo noise and true poses.
#include <benchmark/benchmark.h>

#include "mapping/polygon_map.h"
#include "sensors/synthetic_source.h"
#include "stereo/stereo_matcher.h"

namespace flatland::mapping {
namespace {

struct KeyframeData {
  Pose T_W_C;
  sensors::PointCloud cloud;
};

const std::vector<KeyframeData>& keyframes() {
  static const std::vector<KeyframeData> data = [] {
    std::vector<KeyframeData> out;
    auto source = sensors::SyntheticSource::open(
        std::string(FLATLAND_SOURCE_DIR) + "/config/worlds/two_level.yaml",
        sensors::SyntheticNoiseConfig{}, 0);
    FLATLAND_CHECK(source.ok(), source.status().toString());
    sensors::Frame frame;
    for (int64_t k = 0; (*source)->next(frame).value(); k += 6) {
      (*source)->seek(k + 6);
      out.push_back({*frame.T_W_C_true,
                     stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color)});
    }
    return out;
  }();
  return data;
}

void BM_MapUpdate(benchmark::State& state) {
  const auto& kfs = keyframes();
  PolygonMap map{MappingConfig{}};
  size_t i = 0;
  for (auto _ : state) {
    const KeyframeData& kf = kfs[i % kfs.size()];
    map.integrate(Keyframe{i, kf.T_W_C, kf.cloud.points_C, kf.cloud.colors, kf.cloud.width});
    ++i;
  }
  state.counters["polygons"] = static_cast<double>(map.polygonCount());
  state.counters["paper_ms"] = 250;  // JFR 2009: about 250 ms per map update
}
BENCHMARK(BM_MapUpdate)->Unit(benchmark::kMillisecond)->Iterations(60);

}  // namespace
}  // namespace flatland::mapping

BENCHMARK_MAIN();
