#include "app/source_stage.h"

#include <chrono>
#include <thread>

#include "app/pipeline_items.h"
#include "app/pipeline_metrics.h"
#include "core/log.h"
#include "core/threads.h"

namespace flatland::app {

SourceStage::SourceStage(std::unique_ptr<sensors::FrameSource> source,
                         const sensors::SourceConfig& config, metrics::Registry& registry)
    : source_(std::move(source)),
      thread_nice_(config.thread_nice),
      playback_speed_(config.playback_speed),
      timer_(stageHistogram(registry, "source")),
      frames_read_counter_(registry.counter("frames_read", "Frames read from the source")),
      frames_dropped_counter_(
          registry.counter("frames_dropped", "Frames dropped by the full frontend queue")) {}

void SourceStage::run(BoundedQueue<std::shared_ptr<sensors::Frame>>& frames, bool realtime,
                      FrameTrace* trace, const std::atomic<bool>& stopping) {
  using Clock = std::chrono::steady_clock;
  nameThisThread("fl-source");
  if (thread_nice_ > 0) lowerThisThreadPriority(thread_nice_, "source");
  const Clock::time_point wall_start = Clock::now();
  std::optional<double> first_stamp;
  while (!stopping) {
    auto frame = std::make_shared<sensors::Frame>();
    StatusOr<bool> got = false;
    double source_ms = 0;
    {
      metrics::ScopedTimer t(timer_);
      got = source_->next(*frame);
      source_ms = t.elapsedMs();
    }
    if (!got.ok()) {
      log::error("source: {}", got.status().message());
      std::lock_guard lock(mutex_);
      status_ = got.status();
      break;
    }
    if (!*got) break;
    if (realtime && !source_->info().live) {  // pace at the recorded rate
      if (!first_stamp) first_stamp = frame->timestamp_s;
      const auto due =
          wall_start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                           (frame->timestamp_s - *first_stamp) / playback_speed_));
      std::this_thread::sleep_until(due);
    }
    ++frames_read_;
    frames_read_counter_.increment();
    if (trace) trace->read(frame->index, source_ms);
    enqueue(frames, std::move(frame), realtime, &frames_dropped_counter_);
  }
  frames.close();
}

Status SourceStage::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

}  // namespace flatland::app
