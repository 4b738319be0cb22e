// Synthetic sensor speed: one full synthetic frame (stereo pair + depth + noise + IMU) at
// 640x480 against the real-time budget of the world's camera rate.
#include <benchmark/benchmark.h>

#include "sensors/renderer.h"
#include "sensors/synthetic_source.h"

namespace flatland::sensors {
namespace {

std::string worldPath(const std::string& name) {
  return std::string(FLATLAND_SOURCE_DIR) + "/config/worlds/" + name + ".yaml";
}

void BM_SyntheticFrame(benchmark::State& state, const std::string& world, bool right_image) {
  SyntheticNoiseConfig noise;
  noise.render_right_image = right_image;
  auto source = SyntheticSource::open(worldPath(world), noise, 0);
  if (!source.ok()) return state.SkipWithError(source.status().message().c_str());
  Frame frame;
  for (auto _ : state) {
    auto got = (*source)->next(frame);
    if (!got.ok() || !*got) {
      state.PauseTiming();
      source = SyntheticSource::open(worldPath(world), noise, 0);
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(frame.depth.data());
  }
  const double budget_ms = 1000.0 / (*source)->info().nominal_rate_hz;
  state.counters["realtime_budget_ms"] = budget_ms;
  state.counters["frames_per_budget"] =
      benchmark::Counter(budget_ms / 1000.0, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_RenderView(benchmark::State& state, const std::string& world, int threads) {
  auto loaded = SyntheticWorld::load(worldPath(world));
  if (!loaded.ok()) return state.SkipWithError(loaded.status().message().c_str());
  const Trajectory trajectory(loaded->spec().trajectory);
  Renderer renderer(*loaded, threads);
  RenderedView view;
  double t = 0;
  for (auto _ : state) {
    renderer.render(loaded->camera(), trajectory.T_W_B(t) * loaded->T_B_C(), view);
    t = std::fmod(t + 1.0 / 30, trajectory.duration_s());
    benchmark::DoNotOptimize(view.depth.data());
  }
}

BENCHMARK_CAPTURE(BM_SyntheticFrame, two_level, std::string("two_level"), false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SyntheticFrame, two_level_stereo_pair, std::string("two_level"), true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SyntheticFrame, loop, std::string("loop"), false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderView, two_level_1thread, std::string("two_level"), 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderView, two_level_2threads, std::string("two_level"), 2)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace flatland::sensors

BENCHMARK_MAIN();
