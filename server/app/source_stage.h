// The source thread: reads frames from the frame source (at the recorded rate when paced) into
// the frontend's queue, until the source ends, fails or the pipeline stops.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>

#include "app/frame_trace.h"
#include "core/bounded_queue.h"
#include "core/metrics.h"
#include "sensors/frame_source.h"

namespace flatland::app {

class SourceStage {
 public:
  SourceStage(std::unique_ptr<sensors::FrameSource> source, const sensors::SourceConfig& config,
              metrics::Registry& registry);

  const sensors::SourceInfo& info() const { return source_->info(); }
  // Before run(): the next frame read is `frame_index` (a resumed replay).
  Status skipTo(int64_t frame_index) { return source_->skipTo(frame_index); }
  // From any thread: ends run() even while it waits for a live source.
  void interrupt() { source_->interrupt(); }
  // The thread's body. `realtime`: pace a recording at its timestamps, and drop the oldest
  // frame when the queue is full. Closes `frames` when done.
  void run(BoundedQueue<std::shared_ptr<sensors::Frame>>& frames, bool realtime, FrameTrace* trace,
           const std::atomic<bool>& stopping);

  int64_t framesRead() const { return frames_read_.load(); }
  // The error that ended the source, if any (a corrupt frame ends it).
  Status status() const;

 private:
  std::unique_ptr<sensors::FrameSource> source_;
  int thread_nice_;
  double playback_speed_;
  std::atomic<int64_t> frames_read_{0};
  mutable std::mutex mutex_;
  Status status_;
  metrics::Histogram& timer_;
  metrics::Counter& frames_read_counter_;
  metrics::Counter& frames_dropped_counter_;
};

}  // namespace flatland::app
