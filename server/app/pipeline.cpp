#include "app/pipeline.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/log.h"

namespace flatland::app {
namespace {
using Clock = std::chrono::steady_clock;
const metrics::Label kSourceStage{"stage", "source"};
const metrics::Label kDepthStage{"stage", "depth"};
constexpr const char* kStageMetric = "stage_duration_ms";
constexpr const char* kStageHelp = "Wall time per frame of each pipeline stage";
}  // namespace

Pipeline::Pipeline(const AppConfig& config, metrics::Registry& registry)
    : config_(config),
      registry_(registry),
      frames_read_counter_(registry.counter("frames_read", "Frames read from the source")),
      frames_processed_counter_(
          registry.counter("frames_processed", "Frames through the frontend")),
      frames_dropped_counter_(
          registry.counter("frames_dropped", "Frames dropped by the full frontend queue")),
      valid_depth_gauge_(
          registry.gauge("depth_valid_fraction", "Share of pixels with depth in the last frame")) {}

Pipeline::~Pipeline() { stop(); }

Status Pipeline::open() {
  ASSIGN_OR_RETURN(source_, sensors::openSource(config_.source, config_.synthetic_noise));
  const auto& info = source_->info();
  if (info.has_right && !info.has_depth) {
    matcher_ = std::make_unique<stereo::StereoMatcher>(config_.stereo);
  }
  log::info("source {}:{} opened: {}x{}, {} frames{}{}", info.kind, info.path, info.camera.width,
            info.camera.height, info.frame_count ? std::to_string(*info.frame_count) : "?",
            info.has_imu ? ", IMU" : "", info.has_ground_truth ? ", ground truth" : "");
  return okStatus();
}

void Pipeline::start(bool realtime) {
  FLATLAND_CHECK(source_ != nullptr, "Pipeline::open() first");
  frontend_thread_ = std::thread([this] { frontendLoop(); });
  source_thread_ = std::thread([this, realtime] { sourceLoop(realtime); });
}

void Pipeline::sourceLoop(bool realtime) {
  auto& timer = registry_.histogram(kStageMetric, kStageHelp, kSourceStage);
  const Clock::time_point wall_start = Clock::now();
  std::optional<double> first_stamp;
  while (!stopping_) {
    auto frame = std::make_shared<sensors::Frame>();
    StatusOr<bool> got = false;
    {
      metrics::ScopedTimer t(timer);
      got = source_->next(*frame);
    }
    if (!got.ok()) {
      log::error("source: {}", got.status().message());
      std::lock_guard lock(mutex_);
      source_status_ = got.status();
      break;
    }
    if (!*got) break;
    if (realtime) {  // pace at the recorded rate
      if (!first_stamp) first_stamp = frame->timestamp_s;
      const auto due =
          wall_start + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(frame->timestamp_s - *first_stamp));
      std::this_thread::sleep_until(due);
    }
    {
      std::lock_guard lock(mutex_);
      ++frames_read_;
    }
    frames_read_counter_.increment();
    const uint64_t dropped_before = frames_.dropped();
    frames_.push(std::move(frame));
    if (frames_.dropped() > dropped_before) frames_dropped_counter_.increment();
  }
  frames_.close();
}

void Pipeline::frontendLoop() {
  auto& timer = registry_.histogram(kStageMetric, kStageHelp, kDepthStage);
  const auto& info = source_->info();
  while (auto frame = frames_.pop()) {
    sensors::Frame& f = **frame;
    {
      metrics::ScopedTimer t(timer);
      if (matcher_ && f.depth.empty() && !f.right_gray.empty()) {
        auto disparity = matcher_->compute(f.gray, f.right_gray);
        if (disparity.ok()) {
          f.depth =
              stereo::disparityToDepth(*disparity, info.camera.fx, info.baseline_m.value_or(0),
                                       info.disparity_offset_px, config_.stereo.max_depth_m);
        } else {
          log::warn("frame {}: {}", f.index, disparity.status().message());
        }
      }
      if (!f.depth.empty()) {
        const sensors::PointCloud cloud = stereo::depthToCloud(f.depth, info.camera, f.color);
        size_t valid = 0;
        for (const auto& p : cloud.points_C) valid += std::isfinite(p.z()) ? 1 : 0;
        valid_depth_gauge_.set(static_cast<double>(valid) /
                               std::max<size_t>(1, cloud.points_C.size()));
      }
    }
    std::lock_guard lock(mutex_);
    ++frames_processed_;
    if (f.T_W_C_true) ground_truth_.push_back({f.timestamp_s, *f.T_W_C_true});
    frames_processed_counter_.increment();
  }
}

void Pipeline::waitUntilDone() {
  if (source_thread_.joinable()) source_thread_.join();
  if (frontend_thread_.joinable()) frontend_thread_.join();
}

void Pipeline::stop() {
  stopping_ = true;
  frames_.close();
  waitUntilDone();
}

std::vector<Pipeline::StampedPose> Pipeline::groundTruth() const {
  std::lock_guard lock(mutex_);
  return ground_truth_;
}

Status Pipeline::sourceStatus() const {
  std::lock_guard lock(mutex_);
  return source_status_;
}

nlohmann::json Pipeline::statusJson() const {
  std::lock_guard lock(mutex_);
  const auto& info = source_->info();
  return {{"source",
           {{"kind", info.kind},
            {"path", info.path},
            {"frames_read", frames_read_},
            {"frame_count", info.frame_count.value_or(-1)}}},
          {"frames_processed", frames_processed_},
          {"frames_dropped", frames_.dropped()},
          {"source_error", source_status_.ok() ? "" : source_status_.message()}};
}

Status writeTumTrajectory(const std::string& path,
                          const std::vector<Pipeline::StampedPose>& poses) {
  const std::string temp = path + ".tmp";
  {
    std::ofstream out(temp);
    if (!out) return notFound("cannot write " + path);
    out << "# timestamp tx ty tz qx qy qz qw\n";
    char line[256];
    for (const auto& p : poses) {
      const auto& t = p.T_W_C.translation();
      const auto& q = p.T_W_C.rotation();
      std::snprintf(line, sizeof line, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.timestamp_s,
                    t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
      out << line;
    }
    out.flush();
    if (!out) return dataLoss("writing " + path + " failed");
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) return dataLoss("cannot rename " + temp + " to " + path + ": " + ec.message());
  return okStatus();
}

}  // namespace flatland::app
