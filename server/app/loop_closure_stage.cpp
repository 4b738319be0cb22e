#include "app/loop_closure_stage.h"

#include "app/pipeline_metrics.h"
#include "core/log.h"
#include "core/threads.h"

namespace flatland::app {

LoopClosureStage::LoopClosureStage(const AppConfig& config, const sensors::SourceInfo& info,
                                   TrajectoryLog& trajectory, WorldCorrection& correction,
                                   metrics::Registry& registry)
    : thread_nice_(config.loop_closure.thread_nice),
      loop_config_(config.loop_closure),
      odometry_config_(config.odometry),
      info_(info),
      trajectory_(trajectory),
      correction_(correction),
      timer_(stageHistogram(registry, "loop_closure")),
      closures_counter_(
          registry.counter("loop_closures", "Loop closures accepted into the pose graph")),
      rejections_counter_(registry.counter(
          "loop_candidates_rejected", "Loop candidates refused by verification or consistency")) {}

void LoopClosureStage::run(
    const std::function<void(const std::vector<odometry::LoopClosure>&)>& closed,
    const std::function<void()>& wake_mapper) {
  nameThisThread("fl-loop-closure");
  // On a busy machine the scheduler serves the mapper first.
  lowerThisThreadPriority(thread_nice_, "loop closure");
  while (auto item = keyframes_.pop()) {
    if (!loop_closer_) {
      loop_closer_ =
          std::make_unique<odometry::LoopCloser>(loop_config_, odometry_config_, info_.camera);
    }
    const LoopItem& kf = **item;
    std::vector<odometry::LoopClosure> closures;
    {
      metrics::ScopedTimer t(timer_);
      closures = loop_closer_->addKeyframe(kf.id, kf.T_W_C_odometry, kf.gray, kf.depth);
    }
    const odometry::LoopClosureStats& stats = loop_closer_->stats();
    {
      std::lock_guard lock(mutex_);
      rejections_counter_.increment(stats.rejected_by_verification + stats.rejected_by_consistency -
                                    stats_.rejected_by_verification -
                                    stats_.rejected_by_consistency);
      stats_ = stats;
    }
    closures_counter_.increment(static_cast<int64_t>(closures.size()));
    if (closures.empty()) continue;
    for (const auto& c : closures)
      log::info("loop closed: keyframe {} sees keyframe {} ({} inliers, {:.4f} m rms)",
                c.keyframe_id, c.matched_id, c.check.inliers, c.check.rms_m);
    if (closed) closed(closures);
    std::shared_ptr<PoseCorrection> optimised = correction();
    // Keyframes the loop queue dropped, and those gated since, keep their odometry poses.
    for (const auto& [id, T_W_C] : optimised->T_W_C_by_keyframe)
      trajectory_.setOptimised(id, T_W_C);
    correction_.post(std::move(optimised));
    wake_mapper();
  }
}

std::shared_ptr<PoseCorrection> LoopClosureStage::correction() const {
  auto correction = std::make_shared<PoseCorrection>();
  for (size_t i = 0; i < loop_closer_->size(); ++i)
    correction->T_W_C_by_keyframe.emplace_back(loop_closer_->keyframeId(i), loop_closer_->pose(i));
  const size_t newest = loop_closer_->size() - 1;
  correction->odometry_to_world =
      loop_closer_->pose(newest) * loop_closer_->odometryPose(newest).inverse();
  return correction;
}

nlohmann::json LoopClosureStage::statusJson() const {
  std::lock_guard lock(mutex_);
  return toJson(true, stats_, keyframes_.dropped());
}

nlohmann::json LoopClosureStage::disabledStatusJson() { return toJson(false, {}, 0); }

nlohmann::json LoopClosureStage::toJson(bool enabled, const odometry::LoopClosureStats& stats,
                                        uint64_t keyframes_dropped) {
  return {{"enabled", enabled},
          {"keyframes", stats.keyframes},
          {"candidates", stats.candidates},
          {"rejected_by_verification", stats.rejected_by_verification},
          {"rejected_by_consistency", stats.rejected_by_consistency},
          {"closures", stats.closures},
          {"optimisations", stats.optimisations},
          {"keyframes_dropped", keyframes_dropped}};
}

}  // namespace flatland::app
