#include "app/pipeline.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/core/utility.hpp>

#include "core/log.h"
#include "core/text_file.h"
#include "mapping/map_file.h"

namespace flatland::app {

Pipeline::Pipeline(const AppConfig& config, metrics::Registry& registry)
    : config_(config), registry_(registry), mapper_(config, correction_, registry) {}

Pipeline::~Pipeline() { stop(); }

Status Pipeline::open() {
  // Process-wide: OpenCV's calls on their caller's thread (threads.opencv) or on its pool.
  cv::setNumThreads(config_.threads.opencv == 0 ? -1 : config_.threads.opencv);
  const bool visual = config_.odometry.pose_source == "visual";
  std::unique_ptr<sensors::FrameSource> source;
  if (config_.source.uri == "robot" || config_.source.uri.starts_with("sim:")) {
    auto robot = std::make_unique<RobotFrameSource>(/*lossless=*/!config_.source.realtime,
                                                    /*needs_ground_truth=*/!visual, registry_);
    robot_ = robot.get();
    source = std::move(robot);
  } else {
    ASSIGN_OR_RETURN(source, sensors::openSource(config_.source, config_.synthetic_noise));
  }
  source_ = std::make_unique<SourceStage>(std::move(source), config_.source, registry_);
  const auto& info = source_->info();
  if (info.kind == "none") {
    log::info("source none: serving the stored map only");
    if (!config_.persistence.state_dir.empty()) RETURN_IF_ERROR(openState());
    return okStatus();
  }
  if (!visual && !info.has_ground_truth && !info.live) {
    return failedPrecondition("odometry.pose_source is ground_truth but source " + info.kind + ":" +
                              info.path + " has no ground truth");
  }
  mapper_.setStereoSource(info.has_right);
  frontend_ = std::make_unique<FrontendStage>(config_, info, trajectory_, correction_, registry_);
  if (visual && config_.loop_closure.enabled) {
    loop_closure_ =
        std::make_unique<LoopClosureStage>(config_, info, trajectory_, correction_, registry_);
  }
  if (info.live) {
    log::info("source {}: waiting for a robot on /robot", config_.source.uri);
  } else {
    logOpened(info);
  }
  if (!config_.persistence.state_dir.empty()) RETURN_IF_ERROR(openState());
  return okStatus();
}

void Pipeline::logOpened(const sensors::SourceInfo& info) {
  const std::string images =
      info.camera.width > 0
          ? std::to_string(info.camera.width) + "x" + std::to_string(info.camera.height) + " images"
          : std::string("point clouds");
  log::info("source {}:{} opened: {}, {} frames{}{}", info.kind, info.path, images,
            info.frame_count ? std::to_string(*info.frame_count) : "?", info.has_imu ? ", IMU" : "",
            info.has_ground_truth ? ", ground truth" : "");
}

Status Pipeline::openState() {
  ASSIGN_OR_RETURN(persistence_, PersistenceStage::open(config_, mapper_.map(), registry_));
  mapper_.setPersistence(persistence_.get());
  mapper_.recordMapStatus();
  const auto& last_keyframe = persistence_->lastKeyframe();
  if (!last_keyframe || !frontend_ || !source_->info().frame_count) {
    startKeyframeIdsAfterMap();  // a live source: a new session on the restored map
    return okStatus();
  }
  // A recording resumes after the last persisted keyframe, with the same keyframe ids, and the
  // keyframe gate and the odometry where that keyframe left them; that keyframe's own frame is
  // read again.
  frontend_->resumeAfter(*last_keyframe);
  persistence_->resumedAt(last_keyframe->frame_index + 1);
  log::info("resuming the replay at frame {}", last_keyframe->frame_index + 1);
  return source_->skipTo(last_keyframe->frame_index);
}

void Pipeline::startKeyframeIdsAfterMap() {
  if (!frontend_) return;
  uint64_t base = 0;
  for (const auto& [key, cell] : mapper_.map().cells()) {
    for (const auto& p : cell.polygons) base = std::max(base, p.keyframe_id + 1);
    for (const auto& s : cell.surfels) base = std::max<uint64_t>(base, s.keyframe_id + 1);
  }
  frontend_->setKeyframeIdBase(base);
}

void Pipeline::start(bool realtime) {
  FLATLAND_CHECK(source_ != nullptr, "Pipeline::open() first");
  realtime_ = realtime;
  mapper_thread_ =
      std::thread([this] { mapper_.run(listeners_.mapper, loop_closure_ != nullptr, trace_); });
  if (loop_closure_) {
    loop_thread_ = std::thread([this] {
      // When the mapper's queue is full it is busy and takes the correction before its next
      // keyframe anyway.
      loop_closure_->run(listeners_.loop_closure, [this] { mapper_.keyframes().tryPush(nullptr); });
    });
  }
  if (frontend_) {
    frontend_thread_ = std::thread([this, realtime] {
      frontend_->run(frames_,
                     {mapper_.keyframes(), loop_closure_ ? &loop_closure_->keyframes() : nullptr,
                      listeners_.robot, listeners_.frame, listeners_.sensors},
                     realtime, trace_);
    });
  }
  source_thread_ =
      std::thread([this, realtime] { source_->run(frames_, realtime, trace_, stopping_); });
}

void Pipeline::waitUntilDone() {
  if (source_thread_.joinable()) source_thread_.join();
  if (frontend_thread_.joinable()) frontend_thread_.join();
  // Loop closure first: its last correction reaches the mapper before the mapper finishes.
  if (loop_closure_) loop_closure_->keyframes().close();
  if (loop_thread_.joinable()) loop_thread_.join();
  mapper_.keyframes().close();
  if (mapper_thread_.joinable()) mapper_thread_.join();
}

void Pipeline::stop() {
  stopping_ = true;
  if (source_) source_->interrupt();
  frames_.close();
  waitUntilDone();
}

Status Pipeline::loadMap(const std::string& path) {
  FLATLAND_CHECK(!mapper_thread_.joinable(), "loadMap() before start()");
  if (persistence_) {
    return failedPrecondition("--load-map " + path + " with the state folder " +
                              config_.persistence.state_dir + ", which holds the map");
  }
  ASSIGN_OR_RETURN(mapping::PolygonMap map, mapping::loadMap(path, config_.mapping));
  ASSIGN_OR_RETURN(loaded_map_source_, mapping::storedMapSource(path));
  mapper_.map() = std::move(map);
  // This session's keyframe ids come after the anchors of the stored map, so that a loop
  // closure never moves what an earlier session mapped.
  startKeyframeIdsAfterMap();
  mapper_.recordMapStatus();
  log::info("map {} loaded: version {}, {} cells, {} polygons", path, mapper_.map().version(),
            mapper_.map().cells().size(), mapper_.map().polygonCount());
  return okStatus();
}

Status Pipeline::saveMap(const std::string& path) const {
  FLATLAND_CHECK(!mapper_thread_.joinable(), "saveMap() after the mapper has stopped");
  // A map only served (source none) keeps the source it was made from.
  const bool served_only = config_.source.uri == "none";
  return mapping::saveMap(mapper_.map(), path,
                          served_only ? loaded_map_source_ : config_.source.uri);
}

nlohmann::json Pipeline::statusJson() const {
  const auto& info = source_->info();
  const Status source_status = source_->status();
  nlohmann::json map = mapper_.statusJson();
  map["keyframes_gated"] = frontend_ ? frontend_->keyframesGated() : 0;
  return {{"source",
           {{"kind", info.kind},
            {"path", info.path},
            {"frames_read", source_->framesRead()},
            {"frame_count", info.frame_count.value_or(-1)},
            {"realtime", realtime_.load()},
            {"playback_speed", config_.source.playback_speed}}},
          {"frames_processed", frontend_ ? frontend_->framesProcessed() : 0},
          {"map", std::move(map)},
          {"loop_closure",
           loop_closure_ ? loop_closure_->statusJson() : LoopClosureStage::disabledStatusJson()},
          {"persistence", persistence_ ? persistence_->statusJson()
                                       : nlohmann::json{{"state_dir", ""},
                                                        {"persisted_version", 0},
                                                        {"resumed_at_frame", -1}}},
          {"frames_dropped", frames_.dropped()},
          {"robot_link", robot_ ? robot_->statusJson() : nlohmann::json{{"state", "none"}}},
          {"source_error", source_status.ok() ? "" : source_status.message()}};
}

Status writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses) {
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
