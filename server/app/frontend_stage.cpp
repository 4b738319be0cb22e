#include "app/frontend_stage.h"

#include <cmath>

#include "app/pipeline_metrics.h"
#include "core/log.h"
#include "core/threads.h"
#include "odometry/floor_alignment.h"

namespace flatland::app {

FrontendStage::FrontendStage(const AppConfig& config, const sensors::SourceInfo& info,
                             TrajectoryLog& trajectory, const WorldCorrection& correction,
                             metrics::Registry& registry)
    : info_(info),
      stereo_config_(config.stereo),
      odometry_config_(config.odometry),
      trajectory_(trajectory),
      correction_(correction),
      gate_(config.odometry.keyframe_translation_m, config.odometry.keyframe_rotation_rad),
      depth_timer_(stageHistogram(registry, "depth")),
      odometry_timer_(stageHistogram(registry, "odometry")),
      frames_processed_counter_(
          registry.counter("frames_processed", "Frames through the frontend")),
      valid_depth_gauge_(
          registry.gauge("depth_valid_fraction", "Share of pixels with depth in the last frame")),
      unposed_frames_counter_(
          registry.counter("frames_without_pose", "Frames skipped by the mapper: no pose")),
      keyframes_dropped_counter_(
          registry.counter("keyframes_dropped", "Keyframes dropped by the full mapper queue")),
      vo_failures_counter_(
          registry.counter("odometry_failures", "Frames whose pose vision could not estimate")),
      imu_fill_in_counter_(
          registry.counter("odometry_imu_fill_ins", "Frames whose rotation came from the gyro")) {}

void FrontendStage::configure() {
  // A live source's info is complete from its first frame on (docs/design.md).
  configured_ = true;
  if (info_.has_right && !info_.has_depth) {
    matcher_ = std::make_unique<stereo::StereoMatcher>(stereo_config_);
  }
  if (odometry_config_.pose_source == "visual") {
    odometry_ = std::make_unique<odometry::VisualOdometry>(odometry_config_, info_.camera);
  }
}

void FrontendStage::resumeAfter(const mapping::MapJournal::Position& keyframe) {
  keyframe_id_base_ = keyframe.keyframe_id - static_cast<uint64_t>(keyframe.frame_index);
  gate_.accept(keyframe.T_W_C);
  resume_T_W_C_ = keyframe.T_W_C;
  resume_reference_frame_ = keyframe.frame_index;
}

void FrontendStage::run(BoundedQueue<std::shared_ptr<sensors::Frame>>& frames,
                        const Outputs& outputs, bool realtime, FrameTrace* trace) {
  nameThisThread("fl-frontend");
  while (auto frame = frames.pop()) {
    if (!configured_) {
      configure();
      if (outputs.sensors) outputs.sensors(info_);
    }
    sensors::Frame& f = **frame;
    if (outputs.frame) outputs.frame(f);
    std::optional<sensors::PointCloud> cloud = cloudOf(f, trace);
    if (resume_reference_frame_ && f.index == *resume_reference_frame_) {
      // The odometry starts from the last persisted keyframe's image at its pose, as the
      // unbroken replay went on from it.
      resume_reference_frame_.reset();
      if (odometry_ && !f.gray.empty() && !f.depth.empty()) {
        odometry_->initialise(*resume_T_W_C_);
        odometry_->track(f.gray, f.depth, f.timestamp_s, f.imu, info_.T_C_I);
        T_W_C_ = *resume_T_W_C_;
      }
      continue;
    }
    bool keyframe = false;
    if (cloud) {
      levelGroundTruth(f, *cloud);
      size_t valid = 0;
      for (const auto& p : cloud->points_C) valid += std::isfinite(p.z()) ? 1 : 0;
      valid_depth_gauge_.set(static_cast<double>(valid) /
                             std::max<size_t>(1, cloud->points_C.size()));
      const std::optional<Pose> T_W_C = estimatePose(f, *cloud, trace);
      if (T_W_C && outputs.robot && info_.T_B_C) {
        outputs.robot(correction_.odometryToWorld() * *T_W_C * info_.T_B_C->inverse(),
                      f.timestamp_s);
      }
      if (!T_W_C) {
        unposed_frames_counter_.increment();
      } else if (gate_.accept(*T_W_C)) {
        keyframe = true;
        sendKeyframe(f, *T_W_C, std::move(*cloud), outputs, realtime);
      }
    }
    if (trace) trace->frontendDone(f.index, keyframe);
    if (f.T_W_C_true) trajectory_.addGroundTruth(f.timestamp_s, *f.T_W_C_true);
    ++frames_processed_;
    frames_processed_counter_.increment();
  }
}

std::optional<sensors::PointCloud> FrontendStage::cloudOf(sensors::Frame& f, FrameTrace* trace) {
  StageTimer t(depth_timer_, trace, f.index, &FrameRecord::depth_ms);
  if (matcher_ && f.depth.empty() && !f.right_gray.empty()) {
    auto disparity = matcher_->compute(f.gray, f.right_gray);
    if (disparity.ok()) {
      f.depth = stereo::disparityToDepth(*disparity, info_.camera.fx, info_.baseline_m.value_or(0),
                                         info_.disparity_offset_px, stereo_config_.max_depth_m);
    } else {
      log::warn("frame {}: {}", f.index, disparity.status().message());
    }
  }
  if (!f.depth.empty()) return stereo::depthToCloud(f.depth, info_.camera, f.color);
  if (!f.cloud.points_C.empty()) return std::move(f.cloud);
  return std::nullopt;
}

void FrontendStage::sendKeyframe(sensors::Frame& f, const Pose& T_W_C, sensors::PointCloud cloud,
                                 const Outputs& outputs, bool realtime) {
  ++keyframes_gated_;
  const uint64_t keyframe_id = keyframe_id_base_ + static_cast<uint64_t>(f.index);
  if (outputs.loop_keyframes && !f.gray.empty()) {  // places are recognised by their image
    trajectory_.addKeyframe(keyframe_id, T_W_C);
    enqueue(*outputs.loop_keyframes,
            std::make_shared<LoopItem>(LoopItem{keyframe_id, T_W_C, f.gray, f.depth}), realtime,
            nullptr);
  }
  enqueue(
      outputs.keyframes,
      std::make_shared<KeyframeItem>(KeyframeItem{keyframe_id, f.index, T_W_C, std::move(cloud)}),
      realtime, &keyframes_dropped_counter_);
}

void FrontendStage::levelGroundTruth(sensors::Frame& f, const sensors::PointCloud& cloud) {
  if (!f.T_W_C_true) return;
  if (!ground_truth_levelled_) {
    T_W_G_ = odometry::levelGroundTruth(info_.gravity_W, cloud.points_C, *f.T_W_C_true);
    ground_truth_levelled_ = true;
  }
  if (T_W_G_) f.T_W_C_true = *T_W_G_ * *f.T_W_C_true;
}

Pose FrontendStage::initialPose(const sensors::Frame& f, const sensors::PointCloud& cloud) const {
  // A resumed replay's world, the source's own when it has ground truth (so trajectories
  // compare), else the floor under the first frame (z up, floor at z = 0) near the
  // accelerometer's up (a level camera's up without IMU), else gravity alone, else the first
  // camera.
  if (resume_T_W_C_) return *resume_T_W_C_;
  if (f.T_W_C_true) return *f.T_W_C_true;
  const std::optional<Eigen::Vector3d> up_C =
      info_.T_C_I ? odometry::upFromAccelerometer(f.imu, *info_.T_C_I) : std::nullopt;
  auto floor = odometry::alignToFloor(cloud.points_C, up_C.value_or(Eigen::Vector3d(0, -1, 0)));
  if (floor.ok()) return *floor;
  if (up_C) {
    log::warn("world frame from gravity alone: {}", floor.status().message());
    return odometry::alignToGravity(*up_C);
  }
  log::warn("world frame: {}", floor.status().message());
  return Pose();
}

std::optional<Pose> FrontendStage::estimatePose(const sensors::Frame& f,
                                                const sensors::PointCloud& cloud,
                                                FrameTrace* trace) {
  std::optional<Pose> T_W_C;
  if (!odometry_) {
    T_W_C = f.T_W_C_true;
  } else if (!f.gray.empty() && !f.depth.empty()) {
    StageTimer t(odometry_timer_, trace, f.index, &FrameRecord::odometry_ms);
    if (!T_W_C_) odometry_->initialise(initialPose(f, cloud));
    const odometry::VoResult r =
        odometry_->track(f.gray, f.depth, f.timestamp_s, f.imu, info_.T_C_I);
    if (!r.visual_ok) vo_failures_counter_.increment();
    if (r.imu_fill_in) imu_fill_in_counter_.increment();
    T_W_C = r.T_W_C;
  } else if (f.gray.empty()) {
    // A point cloud without images has no odometry: the first cloud's floor is the world
    // frame (z up, floor at z = 0) and it is mapped there; clouds after it have no pose.
    if (!T_W_C_) {
      auto floor = odometry::alignToFloor(cloud.points_C, Eigen::Vector3d(0, -1, 0));
      if (floor.ok()) {
        T_W_C = *floor;
      } else {
        log::warn("frame {}: no pose for the point cloud: {}", f.index, floor.status().message());
      }
    } else if (!warned_unposed_clouds_) {
      log::warn(
          "frame {} and later point clouds are not mapped: without images or ground "
          "truth only the first cloud has a pose",
          f.index);
      warned_unposed_clouds_ = true;
    }
  }
  if (!T_W_C) return std::nullopt;
  T_W_C_ = T_W_C;
  trajectory_.addFrame(f.timestamp_s, *T_W_C);
  return T_W_C;
}

}  // namespace flatland::app
