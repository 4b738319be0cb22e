#include "app/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/core/utility.hpp>

#include "app/state_identity.h"
#include "app/terrain_snapshot.h"
#include "core/log.h"
#include "core/text_file.h"
#include "core/threads.h"
#include "mapping/map_file.h"
#include "odometry/floor_alignment.h"

namespace flatland::app {
namespace {
using Clock = std::chrono::steady_clock;
const metrics::Label kSourceStage{"stage", "source"};
const metrics::Label kDepthStage{"stage", "depth"};
const metrics::Label kMapperStage{"stage", "mapper"};
const metrics::Label kOdometryStage{"stage", "odometry"};
const metrics::Label kLoopClosureStage{"stage", "loop_closure"};
const metrics::Label kPublishStage{"stage", "publish"};
const metrics::Label kPersistenceStage{"stage", "persistence"};
using metrics::kStageMetric;
constexpr const char* kStageHelp = "Wall time per frame of each pipeline stage";
// Keyframes that moved less than this since the map integrated them are not re-posed (under
// half the 1 cm wire step and its angle at 3 m); their moves add up until they count.
constexpr double kMinReposeM = 0.005;
constexpr double kMinReposeRad = 0.005 / 3.0;
}  // namespace

Pipeline::Pipeline(const AppConfig& config, metrics::Registry& registry)
    : config_(config),
      registry_(registry),
      map_(std::make_unique<mapping::PolygonMap>(config.mapping)),
      gate_(config.odometry.keyframe_translation_m, config.odometry.keyframe_rotation_rad),
      frames_read_counter_(registry.counter("frames_read", "Frames read from the source")),
      frames_processed_counter_(
          registry.counter("frames_processed", "Frames through the frontend")),
      frames_dropped_counter_(
          registry.counter("frames_dropped", "Frames dropped by the full frontend queue")),
      valid_depth_gauge_(
          registry.gauge("depth_valid_fraction", "Share of pixels with depth in the last frame")),
      keyframes_counter_(registry.counter("keyframes_mapped", "Keyframes integrated into the map")),
      keyframes_dropped_counter_(
          registry.counter("keyframes_dropped", "Keyframes dropped by the full mapper queue")),
      unposed_frames_counter_(
          registry.counter("frames_without_pose", "Frames skipped by the mapper: no pose")),
      map_polygons_gauge_(registry.gauge("map_polygons", "Polygons in the map")),
      vo_failures_counter_(
          registry.counter("odometry_failures", "Frames whose pose vision could not estimate")),
      imu_fill_in_counter_(
          registry.counter("odometry_imu_fill_ins", "Frames whose rotation came from the gyro")),
      loop_closures_counter_(
          registry.counter("loop_closures", "Loop closures accepted into the pose graph")),
      loop_rejections_counter_(registry.counter(
          "loop_candidates_rejected", "Loop candidates refused by verification or consistency")),
      map_reposes_counter_(
          registry.counter("map_reposes", "Map updates that re-posed cells after a loop closure")),
      journal_errors_counter_(registry.counter(
          "journal_errors", "Map journal writes that failed (the map is not crash-safe then)")) {}

Pipeline::~Pipeline() { stop(); }

Status Pipeline::open() {
  // Process-wide: OpenCV's calls on their caller's thread (threads.opencv) or on its pool.
  cv::setNumThreads(config_.threads.opencv == 0 ? -1 : config_.threads.opencv);
  ASSIGN_OR_RETURN(source_, sensors::openSource(config_.source, config_.synthetic_noise));
  const auto& info = source_->info();
  if (info.kind == "none") {
    log::info("source none: serving the stored map only");
    if (!config_.persistence.state_dir.empty()) RETURN_IF_ERROR(openState());
    return okStatus();
  }
  if (info.has_right && !info.has_depth) {
    matcher_ = std::make_unique<stereo::StereoMatcher>(config_.stereo);
  }
  if (config_.odometry.pose_source == "visual") {
    odometry_ = std::make_unique<odometry::VisualOdometry>(config_.odometry, info.camera);
    if (config_.loop_closure.enabled) {
      loop_closer_ = std::make_unique<odometry::LoopCloser>(config_.loop_closure, config_.odometry,
                                                            info.camera);
    }
  } else if (!info.has_ground_truth) {
    return failedPrecondition("odometry.pose_source is ground_truth but source " + info.kind + ":" +
                              info.path + " has no ground truth");
  }
  const std::string images =
      info.camera.width > 0
          ? std::to_string(info.camera.width) + "x" + std::to_string(info.camera.height) + " images"
          : std::string("point clouds");
  log::info("source {}:{} opened: {}, {} frames{}{}", info.kind, info.path, images,
            info.frame_count ? std::to_string(*info.frame_count) : "?", info.has_imu ? ", IMU" : "",
            info.has_ground_truth ? ", ground truth" : "");
  if (!config_.persistence.state_dir.empty()) RETURN_IF_ERROR(openState());
  return okStatus();
}

Status Pipeline::openState() {
  RETURN_IF_ERROR(checkStateIdentity(config_.persistence.state_dir, config_));
  ASSIGN_OR_RETURN(journal_,
                   mapping::MapJournal::open(config_.persistence.state_dir,
                                             {config_.persistence.snapshot_every_keyframes,
                                              config_.persistence.snapshot_every_journal_mb << 20},
                                             *map_, &journal_errors_counter_));
  recordMapStatus(map_->memoryBytes());
  const auto& position = journal_->position();
  log::info("state folder {}: map version {} restored ({} journal records{})",
            config_.persistence.state_dir, map_->version(), journal_->recordsRestored(),
            journal_->tornBytes() > 0
                ? ", a torn last record of " + std::to_string(journal_->tornBytes()) + " bytes cut"
                : std::string());
  if (!position || !source_->info().frame_count || source_->info().kind == "none") {
    startKeyframeIdsAfterMap();  // a live source: a new session on the restored map
    return okStatus();
  }
  // A recording resumes after the last persisted keyframe, with the same keyframe ids, and the
  // keyframe gate and the odometry where that keyframe left them.
  keyframe_id_base_ = position->keyframe_id - static_cast<uint64_t>(position->frame_index);
  gate_.accept(position->T_W_C);
  resume_T_W_C_ = position->T_W_C;
  {
    std::lock_guard lock(mutex_);  // statusJson() reads it
    resumed_at_frame_ = position->frame_index + 1;
  }
  log::info("resuming the replay at frame {}", position->frame_index + 1);
  // The keyframe's own frame is read again, as the odometry's first image (not mapped again).
  resume_reference_frame_ = position->frame_index;
  return source_->skipTo(position->frame_index);  // not under the lock: it may read frames
}

void Pipeline::startKeyframeIdsAfterMap() {
  for (const auto& [key, cell] : map_->cells()) {
    for (const auto& p : cell.polygons)
      keyframe_id_base_ = std::max(keyframe_id_base_, p.keyframe_id + 1);
    for (const auto& s : cell.surfels)
      keyframe_id_base_ = std::max<uint64_t>(keyframe_id_base_, s.keyframe_id + 1);
  }
}

void Pipeline::start(bool realtime) {
  FLATLAND_CHECK(source_ != nullptr, "Pipeline::open() first");
  {
    std::lock_guard lock(mutex_);  // the server may already be answering status requests
    realtime_ = realtime;
  }
  mapper_thread_ = std::thread([this] { mapperLoop(); });
  if (loop_closer_) loop_thread_ = std::thread([this] { loopClosureLoop(); });
  frontend_thread_ = std::thread([this] { frontendLoop(); });
  source_thread_ = std::thread([this, realtime] { sourceLoop(realtime); });
}

void Pipeline::sourceLoop(bool realtime) {
  nameThisThread("fl-source");
  if (config_.source.thread_nice > 0) lowerThisThreadPriority(config_.source.thread_nice, "source");
  auto& timer = registry_.histogram(kStageMetric, kStageHelp, kSourceStage);
  const Clock::time_point wall_start = Clock::now();
  std::optional<double> first_stamp;
  while (!stopping_) {
    auto frame = std::make_shared<sensors::Frame>();
    StatusOr<bool> got = false;
    double source_ms = 0;
    {
      metrics::ScopedTimer t(timer);
      got = source_->next(*frame);
      source_ms = t.elapsedMs();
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
          wall_start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                           (frame->timestamp_s - *first_stamp) / config_.source.playback_speed));
      std::this_thread::sleep_until(due);
    }
    {
      std::lock_guard lock(mutex_);
      ++frames_read_;
    }
    frames_read_counter_.increment();
    if (trace_) trace_->read(frame->index, source_ms);
    if (realtime) {
      const uint64_t dropped_before = frames_.dropped();
      frames_.push(std::move(frame));
      if (frames_.dropped() > dropped_before) frames_dropped_counter_.increment();
    } else {
      frames_.pushWait(std::move(frame));  // a replay as fast as possible loses no frame
    }
  }
  frames_.close();
}

void Pipeline::frontendLoop() {
  nameThisThread("fl-frontend");
  auto& timer = registry_.histogram(kStageMetric, kStageHelp, kDepthStage);
  const auto& info = source_->info();
  while (auto frame = frames_.pop()) {
    sensors::Frame& f = **frame;
    std::optional<sensors::PointCloud> cloud;
    bool keyframe = false;
    {
      StageTimer t(timer, trace_, f.index, &FrameRecord::depth_ms);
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
        cloud = stereo::depthToCloud(f.depth, info.camera, f.color);
      } else if (!f.cloud.points_C.empty()) {
        cloud = std::move(f.cloud);
      }
    }
    if (resume_reference_frame_ && f.index == *resume_reference_frame_) {
      // The last persisted keyframe's frame: the odometry starts from its image at its pose,
      // as the unbroken replay went on from it. It is in the map already.
      resume_reference_frame_.reset();
      if (odometry_ && !f.gray.empty() && !f.depth.empty()) {
        odometry_->initialise(*resume_T_W_C_);
        odometry_->track(f.gray, f.depth, f.timestamp_s, f.imu, info.T_C_I);
        T_W_C_ = *resume_T_W_C_;
      }
      continue;
    }
    if (cloud) {
      levelGroundTruth(f, *cloud);
      size_t valid = 0;
      for (const auto& p : cloud->points_C) valid += std::isfinite(p.z()) ? 1 : 0;
      valid_depth_gauge_.set(static_cast<double>(valid) /
                             std::max<size_t>(1, cloud->points_C.size()));
      const std::optional<Pose> T_W_C = estimatePose(f, *cloud);
      if (!T_W_C) {
        unposed_frames_counter_.increment();
      } else if (gate_.accept(*T_W_C)) {
        keyframe = true;
        {
          std::lock_guard lock(mutex_);
          ++keyframes_gated_;
        }
        const uint64_t keyframe_id = keyframe_id_base_ + static_cast<uint64_t>(f.index);
        if (loop_closer_ && !f.gray.empty()) {  // places are recognised by their image
          {
            std::lock_guard lock(mutex_);
            keyframe_ids_.push_back(keyframe_id);
            keyframe_odometry_.push_back(*T_W_C);
            keyframe_optimised_.push_back(*T_W_C);
            trajectory_keyframes_.back() = keyframe_odometry_.size();
          }
          auto loop_item =
              std::make_shared<LoopItem>(LoopItem{keyframe_id, *T_W_C, f.gray, f.depth});
          if (realtime_) {
            loop_keyframes_.push(std::move(loop_item));
          } else {
            loop_keyframes_.pushWait(std::move(loop_item));
          }
        }
        auto item =
            std::make_shared<KeyframeItem>(KeyframeItem{keyframe_id, *T_W_C, std::move(*cloud)});
        if (realtime_) {
          const uint64_t dropped_before = keyframes_.dropped();
          keyframes_.push(std::move(item));
          if (keyframes_.dropped() > dropped_before) keyframes_dropped_counter_.increment();
        } else {
          keyframes_.pushWait(std::move(item));
        }
      }
    }
    if (trace_) trace_->frontendDone(f.index, keyframe);
    std::lock_guard lock(mutex_);
    ++frames_processed_;
    if (f.T_W_C_true) ground_truth_.push_back({f.timestamp_s, *f.T_W_C_true});
    frames_processed_counter_.increment();
  }
}

void Pipeline::levelGroundTruth(sensors::Frame& f, const sensors::PointCloud& cloud) {
  if (!f.T_W_C_true) return;
  if (!ground_truth_levelled_) {
    T_W_G_ = odometry::levelGroundTruth(source_->info().gravity_W, cloud.points_C, *f.T_W_C_true);
    ground_truth_levelled_ = true;
  }
  if (T_W_G_) f.T_W_C_true = *T_W_G_ * *f.T_W_C_true;
}

std::optional<Pose> Pipeline::estimatePose(const sensors::Frame& f,
                                           const sensors::PointCloud& cloud) {
  std::optional<Pose> T_W_C;
  if (!odometry_) {
    T_W_C = f.T_W_C_true;
  } else if (!f.gray.empty() && !f.depth.empty()) {
    auto& timer = registry_.histogram(kStageMetric, kStageHelp, kOdometryStage);
    StageTimer t(timer, trace_, f.index, &FrameRecord::odometry_ms);
    if (!T_W_C_) {
      // The world frame: a resumed replay's, the source's own when it has ground truth (so
      // trajectories compare),
      // else the floor under the first frame (z up, floor at z = 0) near the accelerometer's
      // up (a level camera's up without IMU), else gravity alone, else the first camera.
      const std::optional<Eigen::Vector3d> up_C =
          source_->info().T_C_I ? odometry::upFromAccelerometer(f.imu, *source_->info().T_C_I)
                                : std::nullopt;
      Pose start;
      if (resume_T_W_C_) {
        start = *resume_T_W_C_;  // a resumed replay: where its last persisted keyframe was
      } else if (f.T_W_C_true) {
        start = *f.T_W_C_true;
      } else if (auto floor = odometry::alignToFloor(cloud.points_C,
                                                     up_C.value_or(Eigen::Vector3d(0, -1, 0)));
                 floor.ok()) {
        start = *floor;
      } else if (up_C) {
        start = odometry::alignToGravity(*up_C);
        log::warn("world frame from gravity alone: {}", floor.status().message());
      } else {
        log::warn("world frame: {}", floor.status().message());
      }
      odometry_->initialise(start);
    }
    const odometry::VoResult r =
        odometry_->track(f.gray, f.depth, f.timestamp_s, f.imu, source_->info().T_C_I);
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
  if (T_W_C) {
    T_W_C_ = T_W_C;
    if (listeners_.robot && source_->info().T_B_C) {
      Pose odometry_to_world;
      {
        std::lock_guard lock(mutex_);
        odometry_to_world = odometry_to_world_;
      }
      listeners_.robot(odometry_to_world * *T_W_C * source_->info().T_B_C->inverse());
    }
    std::lock_guard lock(mutex_);
    trajectory_.push_back({f.timestamp_s, *T_W_C});
    trajectory_keyframes_.push_back(keyframe_odometry_.size());
  }
  return T_W_C;
}

void Pipeline::setListeners(Listeners listeners) { listeners_ = std::move(listeners); }

void Pipeline::mapperLoop() {
  nameThisThread("fl-mapper");
  auto& timer = registry_.histogram(kStageMetric, kStageHelp, kMapperStage);
  auto& publish_timer = registry_.histogram(kStageMetric, kStageHelp, kPublishStage);
  metrics::Histogram* persistence_timer =
      journal_ ? &registry_.histogram(kStageMetric, kStageHelp, kPersistenceStage) : nullptr;
  uint64_t published_version = 0;
  std::optional<mapping::MapJournal::Position> last_keyframe;  // of this session
  // The cells changed since the last publication go to the planner, the streamer and the
  // journal (a loaded or restored map before any keyframe goes to the first two only).
  // `frame`: the keyframe's frame index, for the trace (-1: not a keyframe's publication).
  auto publish = [&](int64_t frame) {
    const bool journal = journal_ && last_keyframe;
    std::vector<mapping::CellSnapshot> changed;
    {
      StageTimer t(publish_timer, trace_, frame, &FrameRecord::publish_ms);
      if (listeners_.terrain) {
        listeners_.terrain(
            std::make_shared<const std::vector<planning::TerrainPolygon>>(terrainOf(*map_)),
            map_->version());
      }
      if (listeners_.map || journal) changed = mapping::changedCells(*map_, published_version);
      if (listeners_.map) listeners_.map(map_->version(), changed);
    }
    if (journal) {
      StageTimer t(*persistence_timer, trace_, frame, &FrameRecord::persistence_ms);
      journal_->append(map_->version(), map_->nextPolygonId(), std::move(changed), *last_keyframe);
    }
    published_version = map_->version();
  };
  if (map_->version() > 0) publish(-1);                 // a loaded or restored map
  std::unordered_map<uint64_t, Pose> integrated_T_W_C;  // keyframe id -> pose it was mapped at
  while (auto item = keyframes_.pop()) {
    if (applyPoseCorrection(integrated_T_W_C)) publish(-1);
    if (!*item) continue;  // only a wake-up for the correction
    const KeyframeItem& kf = **item;
    const auto frame = static_cast<int64_t>(kf.id - keyframe_id_base_);
    Pose T_W_C;
    {
      StageTimer t(timer, trace_, frame, &FrameRecord::mapper_ms);
      {
        std::lock_guard lock(mutex_);
        T_W_C = odometry_to_world_ * kf.T_W_C;
      }
      map_->integrate(mapping::Keyframe{kf.id, T_W_C, kf.cloud.points_C, kf.cloud.colors,
                                        kf.cloud.organized() ? kf.cloud.width : 0});
      if (loop_closer_) integrated_T_W_C[kf.id] = T_W_C;
    }
    keyframes_counter_.increment();
    if (map_->cells().empty()) warnIfNothingMapped(kf.cloud.points_C);
    last_keyframe = {kf.id, frame, T_W_C};
    publish(frame);
    const size_t map_bytes = map_->memoryBytes();
    if (trace_) {
      trace_->mapped(frame, static_cast<int64_t>(map_bytes),
                     static_cast<int64_t>(map_->polygonCount()),
                     static_cast<int64_t>(map_->cells().size()));
    }
    recordMapStatus(map_bytes);
    std::lock_guard lock(mutex_);
    ++keyframes_mapped_;
  }
  if (applyPoseCorrection(integrated_T_W_C)) publish(-1);  // the last loop closure
}

void Pipeline::warnIfNothingMapped(const std::vector<Eigen::Vector3f>& points_C) {
  ++keyframes_without_cells_;
  if (keyframes_without_cells_ != kKeyframesBeforeEmptyMapWarning) return;
  const double max_range_m = config_.mapping.max_range_m;
  size_t finite = 0, beyond = 0;
  for (const Eigen::Vector3f& p : points_C) {
    if (!p.allFinite()) continue;
    ++finite;
    beyond += p.squaredNorm() > max_range_m * max_range_m;
  }
  if (finite == 0) {
    log::warn("{} keyframes mapped into no cells: their clouds hold no valid depth",
              keyframes_without_cells_);
  } else {
    log::warn(
        "{} keyframes mapped into no cells: {:.0f} % of the last one's points lie beyond "
        "mapping.max_range_m ({} m){}",
        keyframes_without_cells_, 100.0 * beyond / finite, max_range_m,
        source_->info().has_right ? " (a street seen in stereo: --config config/street.yaml)" : "");
  }
}

void Pipeline::recordMapStatus(size_t map_bytes) {
  map_polygons_gauge_.set(static_cast<double>(map_->polygonCount()));
  std::lock_guard lock(mutex_);
  map_version_ = map_->version();
  map_cells_ = map_->cells().size();
  map_polygons_ = map_->polygonCount();
  map_stairs_ = map_->stairs().size();
  map_bytes_ = map_bytes;
  map_points_ = map_->surfelCount();
}

bool Pipeline::applyPoseCorrection(std::unordered_map<uint64_t, Pose>& integrated_T_W_C) {
  std::shared_ptr<const PoseCorrection> correction;
  {
    std::lock_guard lock(mutex_);
    correction = std::move(pending_correction_);
    if (correction) odometry_to_world_ = correction->odometry_to_world;
  }
  if (!correction) return false;
  std::unordered_map<uint64_t, Pose> moves;  // T_W'_W per keyframe
  for (const auto& [id, T_W_C] : correction->T_W_C_by_keyframe) {
    const auto it = integrated_T_W_C.find(id);
    if (it == integrated_T_W_C.end()) continue;
    const Pose move = T_W_C * it->second.inverse();
    if (move.translation().norm() < kMinReposeM && move.angle() < kMinReposeRad) continue;
    moves.emplace(id, move);
    it->second = T_W_C;
  }
  if (moves.empty()) return false;
  const mapping::UpdateStats stats = map_->repose(moves);
  map_reposes_counter_.increment();
  log::info("map re-posed after loop closure: {} keyframes moved, {} cells changed", moves.size(),
            stats.cells_changed);
  return true;
}

void Pipeline::loopClosureLoop() {
  nameThisThread("fl-loop-closure");
  // Beside the mapper, never in its way: on a busy machine the scheduler serves the mapper first.
  lowerThisThreadPriority(config_.loop_closure.thread_nice, "loop closure");
  auto& timer = registry_.histogram(kStageMetric, kStageHelp, kLoopClosureStage);
  while (auto item = loop_keyframes_.pop()) {
    const LoopItem& kf = **item;
    std::vector<odometry::LoopClosure> closures;
    {
      metrics::ScopedTimer t(timer);
      closures = loop_closer_->addKeyframe(kf.id, kf.T_W_C_odometry, kf.gray, kf.depth);
    }
    const odometry::LoopClosureStats& stats = loop_closer_->stats();
    loop_rejections_counter_.increment(
        stats.rejected_by_verification + stats.rejected_by_consistency -
        loop_stats_.rejected_by_verification - loop_stats_.rejected_by_consistency);
    loop_closures_counter_.increment(static_cast<int64_t>(closures.size()));
    for (const auto& c : closures)
      log::info("loop closed: keyframe {} sees keyframe {} ({} inliers, {:.4f} m rms)",
                c.keyframe_id, c.matched_id, c.check.inliers, c.check.rms_m);
    if (!closures.empty() && listeners_.loop_closure) listeners_.loop_closure(closures);
    std::shared_ptr<PoseCorrection> correction;
    if (!closures.empty()) {
      correction = std::make_shared<PoseCorrection>();
      for (size_t i = 0; i < loop_closer_->size(); ++i)
        correction->T_W_C_by_keyframe.emplace_back(loop_closer_->keyframeId(i),
                                                   loop_closer_->pose(i));
      const size_t newest = loop_closer_->size() - 1;
      correction->odometry_to_world =
          loop_closer_->pose(newest) * loop_closer_->odometryPose(newest).inverse();
    }
    {
      std::lock_guard lock(mutex_);
      loop_stats_ = stats;
      if (!correction) continue;
      pending_correction_ = correction;
      // Keyframes the loop queue dropped, and those gated since, keep their odometry poses.
      for (size_t i = 0; i < loop_closer_->size(); ++i) {
        const auto at = std::lower_bound(keyframe_ids_.begin(), keyframe_ids_.end(),
                                         loop_closer_->keyframeId(i));
        keyframe_optimised_[at - keyframe_ids_.begin()] = loop_closer_->pose(i);
      }
    }
    // Wake the mapper. When its queue is full it is busy and takes the correction before its
    // next keyframe anyway.
    keyframes_.tryPush(nullptr);
  }
}

void Pipeline::waitUntilDone() {
  if (source_thread_.joinable()) source_thread_.join();
  if (frontend_thread_.joinable()) frontend_thread_.join();
  // Loop closure first: its last correction reaches the mapper before the mapper finishes.
  loop_keyframes_.close();
  if (loop_thread_.joinable()) loop_thread_.join();
  keyframes_.close();
  if (mapper_thread_.joinable()) mapper_thread_.join();
}

Status Pipeline::loadMap(const std::string& path) {
  FLATLAND_CHECK(!mapper_thread_.joinable(), "loadMap() before start()");
  if (journal_) {
    return failedPrecondition("--load-map " + path + " with the state folder " +
                              config_.persistence.state_dir + ", which holds the map");
  }
  ASSIGN_OR_RETURN(mapping::PolygonMap map, mapping::loadMap(path, config_.mapping));
  ASSIGN_OR_RETURN(loaded_map_source_, mapping::storedMapSource(path));
  *map_ = std::move(map);
  // This session's keyframe ids come after the anchors of the stored map, so that a loop
  // closure never moves what an earlier session mapped.
  startKeyframeIdsAfterMap();
  recordMapStatus(map_->memoryBytes());
  log::info("map {} loaded: version {}, {} cells, {} polygons", path, map_->version(),
            map_->cells().size(), map_->polygonCount());
  return okStatus();
}

Status Pipeline::saveMap(const std::string& path) const {
  FLATLAND_CHECK(!mapper_thread_.joinable(), "saveMap() after the mapper has stopped");
  // A map only served (source none) keeps the source it was made from.
  const bool served_only = config_.source.uri == "none";
  return mapping::saveMap(*map_, path, served_only ? loaded_map_source_ : config_.source.uri);
}

void Pipeline::stop() {
  stopping_ = true;
  frames_.close();
  waitUntilDone();
}

std::vector<Pipeline::StampedPose> Pipeline::trajectory() const {
  std::lock_guard lock(mutex_);
  if (keyframe_odometry_.empty()) return trajectory_;
  std::vector<StampedPose> corrected = trajectory_;
  for (size_t i = 0; i < corrected.size(); ++i) {
    const size_t keyframes = trajectory_keyframes_[i];
    if (keyframes == 0) continue;
    const size_t k = keyframes - 1;
    corrected[i].T_W_C = odometry::followKeyframe(keyframe_optimised_[k], keyframe_odometry_[k],
                                                  trajectory_[i].T_W_C);
  }
  return corrected;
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
            {"frame_count", info.frame_count.value_or(-1)},
            {"realtime", realtime_},
            {"playback_speed", config_.source.playback_speed}}},
          {"frames_processed", frames_processed_},
          {"map",
           {{"version", map_version_},
            {"cells", map_cells_},
            {"polygons", map_polygons_},
            {"stairs_flights", map_stairs_},
            {"memory_bytes", map_bytes_},
            // The mapped surface, as the occupied cells' cross-section.
            {"surface_m2", static_cast<double>(map_cells_) * config_.mapping.cell_size_m *
                               config_.mapping.cell_size_m},
            {"points", map_points_},
            {"keyframes", keyframes_mapped_},
            {"keyframes_gated", keyframes_gated_}}},
          {"loop_closure",
           {{"enabled", loop_closer_ != nullptr},
            {"keyframes", loop_stats_.keyframes},
            {"candidates", loop_stats_.candidates},
            {"rejected_by_verification", loop_stats_.rejected_by_verification},
            {"rejected_by_consistency", loop_stats_.rejected_by_consistency},
            {"closures", loop_stats_.closures},
            {"optimisations", loop_stats_.optimisations},
            {"keyframes_dropped", loop_keyframes_.dropped()}}},
          {"persistence",
           {{"state_dir", config_.persistence.state_dir},
            {"persisted_version", journal_ ? journal_->persistedVersion() : 0},
            {"resumed_at_frame", resumed_at_frame_}}},
          {"frames_dropped", frames_.dropped()},
          {"source_error", source_status_.ok() ? "" : source_status_.message()}};
}

Status writeTumTrajectory(const std::string& path,
                          const std::vector<Pipeline::StampedPose>& poses) {
  std::string text = "# timestamp tx ty tz qx qy qz qw\n";
  char line[256];
  for (const auto& p : poses) {
    const auto& t = p.T_W_C.translation();
    const auto& q = p.T_W_C.rotation();
    std::snprintf(line, sizeof line, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.timestamp_s,
                  t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
    text += line;
  }
  return writeFileAtomically(path, text);
}

}  // namespace flatland::app
