// Visual odometry on 7-Scenes dev (RGB-D, 500 frames), side by side with OpenCV contrib's
// cv::rgbd::RgbdOdometry and cv::rgbd::RgbdICPOdometry on the same frames: ATE against the
// ground truth and milliseconds per frame on each half of the clip (each tracked from its own
// first frame) and on the whole, with ratios to OpenCV's RgbdICPOdometry. Flatland's
// parameters are chosen on the first half; the second is what they were not tuned on.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <opencv2/rgbd.hpp>

#include "odometry/keyframe_gate.h"
#include "odometry/loop_closure.h"
#include "odometry/trajectory_evaluation.h"
#include "odometry/visual_odometry.h"
#include "sensors/frame_source.h"
#include "test_data.h"

namespace flatland::odometry {
namespace {

struct Frames {
  sensors::PinholeCamera camera;
  std::vector<sensors::Frame> frames;
};

Frames load() {
  sensors::SourceConfig config;
  config.uri = "7scenes:" + flatland::testing::dataPath("rgbd/7scenes-redkitchen-dev");
  auto source = sensors::openSource(config, sensors::SyntheticNoiseConfig{});
  FLATLAND_CHECK(source.ok(), source.status().toString());
  Frames out{(*source)->info().camera, {}};
  sensors::Frame frame;
  while ((*source)->next(frame).value()) out.frames.push_back(frame);
  return out;
}

struct Outcome {
  double ate_m = 0, ms_per_frame = 0;
};

// Frames [begin, end) of the clip.
struct Range {
  const char* name;
  size_t begin, end;
};

// `step(i)` returns T_prev_cur of frame i (begin < i < end); `step(begin)` starts a track.
Outcome run(const Frames& data, const Range& range, const std::function<Pose(size_t)>& step) {
  Trajectory estimate, truth;
  Pose T_W_C = *data.frames[range.begin].T_W_C_true;
  double total_ms = 0;
  (void)step(range.begin);
  for (size_t i = range.begin; i < range.end; ++i) {
    if (i > range.begin) {
      const auto start = std::chrono::steady_clock::now();
      T_W_C = T_W_C * step(i);
      total_ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
    }
    estimate.push_back({data.frames[i].timestamp_s, T_W_C});
    truth.push_back({data.frames[i].timestamp_s, *data.frames[i].T_W_C_true});
  }
  return {computeAte(estimate, truth, 0.001, Alignment::kSe3)->rmse_m,
          total_ms / static_cast<double>(range.end - range.begin - 1)};
}

cv::Mat grayMat(const sensors::Frame& f) {
  return cv::Mat(f.gray.height(), f.gray.width(), CV_8UC1, const_cast<uint8_t*>(f.gray.data()));
}

cv::Mat depthMat(const sensors::Frame& f) {
  cv::Mat d(f.depth.height(), f.depth.width(), CV_32FC1, const_cast<float*>(f.depth.data()));
  cv::Mat out = d.clone();
  cv::patchNaNs(out, 0);  // OpenCV's odometry treats 0 as missing
  return out;
}

// As a user tracks a stream with OpenCV: each frame becomes an OdometryFrame once, and the
// pyramids compute() caches in it as the destination serve again when it is the next source.
Outcome runOpenCv(const Frames& data, const Range& range,
                  const cv::Ptr<cv::rgbd::Odometry>& odometry) {
  std::vector<cv::Mat> gray, depth;
  for (const auto& f : data.frames) gray.push_back(grayMat(f)), depth.push_back(depthMat(f));
  cv::Ptr<cv::rgbd::OdometryFrame> previous;
  return run(data, range, [&](size_t i) {
    if (i == range.begin) {
      previous = cv::rgbd::OdometryFrame::create(gray[i], depth[i]);
      return Pose();
    }
    cv::Ptr<cv::rgbd::OdometryFrame> current = cv::rgbd::OdometryFrame::create(gray[i], depth[i]);
    cv::Mat Rt;
    const bool tracked = odometry->compute(previous, current, Rt);
    previous = current;
    if (!tracked) return Pose();  // failed: no motion
    Eigen::Matrix4d T;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) T(r, c) = Rt.at<double>(r, c);
    }
    return Pose::fromMatrix(T).inverse();  // Rt maps previous-frame points into this frame
  });
}

struct LoopOutcome {
  double ate_odometry_m = 0, ate_closed_m = 0;
  LoopClosureStats stats;
};

// The default odometry with loop closure on every gated keyframe; each frame then follows the
// optimised pose of the keyframe it came after (as flatland-server's --trajectory does).
LoopOutcome runLoopClosure(const sensors::PinholeCamera& camera,
                           const std::function<const sensors::Frame*()>& next) {
  const OdometryConfig odometry;
  VisualOdometry vo(odometry, camera);
  KeyframeGate gate(odometry.keyframe_translation_m, odometry.keyframe_rotation_rad);
  LoopCloser closer(LoopClosureConfig{}, odometry, camera);
  Trajectory truth, raw;
  std::vector<size_t> follows;  // per frame: keyframes gated up to it
  std::vector<Pose> keyframe_odometry;
  while (const sensors::Frame* f = next()) {
    if (raw.empty()) vo.initialise(*f->T_W_C_true);
    const Pose T_W_C = vo.track(f->gray, f->depth, f->timestamp_s, {}, std::nullopt).T_W_C;
    raw.push_back({f->timestamp_s, T_W_C});
    truth.push_back({f->timestamp_s, *f->T_W_C_true});
    if (gate.accept(T_W_C)) {
      keyframe_odometry.push_back(T_W_C);
      closer.addKeyframe(static_cast<uint64_t>(f->index), T_W_C, f->gray, f->depth);
    }
    follows.push_back(keyframe_odometry.size());
  }
  Trajectory closed = raw;
  for (size_t i = 0; i < closed.size(); ++i) {
    const size_t k = follows[i] - 1;
    closed[i].pose = followKeyframe(closer.pose(k), keyframe_odometry[k], raw[i].pose);
  }
  return {computeAte(raw, truth, 0.001, Alignment::kSe3)->rmse_m,
          computeAte(closed, truth, 0.001, Alignment::kSe3)->rmse_m, closer.stats()};
}

void printLoopRow(const char* name, const LoopOutcome& o) {
  const LoopClosureStats& s = o.stats;
  std::printf("| %s | %.4f | %.4f | %.2f | %d | %d | %d | %.1f | %.1f |\n", name, o.ate_odometry_m,
              o.ate_closed_m, o.ate_closed_m / o.ate_odometry_m, s.keyframes, s.candidates,
              s.closures, s.check_ms_total / std::max(1, s.keyframes),
              s.optimise_ms_total / std::max(1, s.optimisations));
}

}  // namespace
}  // namespace flatland::odometry

int main() {
  using namespace flatland::odometry;
  if (!std::filesystem::is_directory(flatland::testing::dataRoot())) {
    std::printf("bench_odometry: data folder %s absent, nothing to measure\n",
                flatland::testing::dataRoot().c_str());
    return 0;
  }
  const Frames data = load();
  const size_t n = data.frames.size();
  const std::vector<Range> ranges = {
      {"first half (tuned on)", 0, n / 2}, {"second half", n / 2, n}, {"whole", 0, n}};
  auto runFlatland = [&](const Range& range, OdometryConfig config) {
    VisualOdometry vo(config, data.camera);
    flatland::Pose last;
    return run(data, range, [&](size_t i) {
      const flatland::sensors::Frame& f = data.frames[i];
      if (i == range.begin) vo.initialise(flatland::Pose());
      const flatland::Pose now = vo.track(f.gray, f.depth, 0, {}, std::nullopt).T_W_C;
      const flatland::Pose step = last.inverse() * now;
      last = now;
      return step;
    });
  };
  const auto with = [](auto change) {
    OdometryConfig config;
    change(config);
    return config;
  };
  cv::Mat K = (cv::Mat_<float>(3, 3) << data.camera.fx, 0, data.camera.cx, 0, data.camera.fy,
               data.camera.cy, 0, 0, 1);
  // Henry et al. 2010 experiment 2: RANSAC only, ICP only, and the joint RGBD-ICP; each
  // against the keyframe and frame to frame.
  const std::vector<std::pair<const char*, std::function<Outcome(const Range&)>>> methods = {
      {"Flatland VO (default config)",
       [&](const Range& r) { return runFlatland(r, OdometryConfig{}); }},
      {"Flatland VO against keyframes (keyframe_min_inlier_fraction 0.85)",
       [&](const Range& r) {
         return runFlatland(r,
                            with([](OdometryConfig& c) { c.keyframe_min_inlier_fraction = 0.85; }));
       }},
      {"Flatland RANSAC only (icp_alpha 1)",
       [&](const Range& r) {
         return runFlatland(r, with([](OdometryConfig& c) { c.icp_alpha = 1; }));
       }},
      {"Flatland ICP only (icp_alpha 0)",
       [&](const Range& r) {
         return runFlatland(r, with([](OdometryConfig& c) { c.icp_alpha = 0; }));
       }},
      {"OpenCV RgbdOdometry",
       [&](const Range& r) { return runOpenCv(data, r, cv::rgbd::RgbdOdometry::create(K)); }},
      {"OpenCV RgbdICPOdometry",
       [&](const Range& r) { return runOpenCv(data, r, cv::rgbd::RgbdICPOdometry::create(K)); }},
  };
  std::vector<std::vector<Outcome>> outcomes;
  for (const auto& [name, method] : methods) {
    outcomes.emplace_back();
    for (const Range& range : ranges) outcomes.back().push_back(method(range));
  }
  const std::vector<Outcome>& peer = outcomes.back();  // RgbdICPOdometry
  std::printf(
      "7-Scenes dev, %zu frames, 640x480; ATE in metres, each range tracked from its own "
      "first frame; ratios to OpenCV RgbdICPOdometry on the same range\n\n| method |",
      n);
  for (const Range& r : ranges) std::printf(" ATE %s | ratio |", r.name);
  std::printf(" ms per frame (whole) | time ratio |\n|---|");
  for (size_t k = 0; k < ranges.size(); ++k) std::printf("---|---|");
  std::printf("---|---|\n");
  for (size_t m = 0; m < methods.size(); ++m) {
    std::printf("| %s |", methods[m].first);
    for (size_t k = 0; k < ranges.size(); ++k)
      std::printf(" %.4f | %.2f |", outcomes[m][k].ate_m, outcomes[m][k].ate_m / peer[k].ate_m);
    std::printf(" %.1f | %.2f |\n", outcomes[m].back().ms_per_frame,
                outcomes[m].back().ms_per_frame / peer.back().ms_per_frame);
  }

  std::printf(
      "\nLoop closure (default odometry, keyframe gate, pose graph) against the odometry "
      "alone\n\n| data | ATE odometry (m) | ATE + pose graph (m) | ratio | keyframes | candidates "
      "| loop edges | ms per keyframe check | ms per optimisation |\n"
      "|---|---|---|---|---|---|---|---|---|\n");
  size_t next_frame = 0;
  printLoopRow("7-Scenes dev",
               runLoopClosure(data.camera, [&]() -> const flatland::sensors::Frame* {
                 return next_frame < data.frames.size() ? &data.frames[next_frame++] : nullptr;
               }));
  flatland::sensors::SourceConfig loop;
  loop.uri = "synthetic:loop";
  loop.worlds_dir = flatland::testing::sourcePath("config/worlds");
  auto world = flatland::sensors::openSource(loop, flatland::sensors::SyntheticNoiseConfig{});
  FLATLAND_CHECK(world.ok(), world.status().toString());
  flatland::sensors::Frame frame;
  printLoopRow("synthetic:loop", runLoopClosure((*world)->info().camera, [&]() {
                 return (*world)->next(frame).value() ? &frame : nullptr;
               }));
  return 0;
}
