// Per-frame record of a replay (`flatland-server --trace FILE`): what each pipeline stage spent
// on each frame, how long the frame took from the source to the map, and the memory after it.
// The benchmark harness plots time per stage per frame and memory per frame from it (the
// analogues of JFR 2009 figures 7, 8, 15 and 16). Off unless asked for: a live server would
// grow it without bound.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>

#include "core/metrics.h"
#include "core/status.h"

namespace flatland::app {

struct FrameRecord {
  int64_t frame = -1;
  double read_s = 0;  // when the source delivered it, since the trace began
  // Per stage (ms); the mapper's, publication's (to the planner and the streamer) and
  // persistence's only on keyframes.
  double source_ms = 0, depth_ms = 0, odometry_ms = 0, mapper_ms = 0, publish_ms = 0,
         persistence_ms = 0;
  // From delivery to the frontend's end, or for a keyframe to its cells published to the
  // streamer; negative for a frame the full frontend queue dropped.
  double latency_ms = -1;
  bool keyframe = false;
  // After the frame: resident memory, and the map's size (after the last mapped keyframe).
  int64_t rss_bytes = 0, map_bytes = 0, map_polygons = 0, map_cells = 0;
};

// Filled by the pipeline's threads; thread-safe. Frames are added in increasing index order.
class FrameTrace {
 public:
  FrameTrace();

  // A frame the source delivered (source thread).
  void read(int64_t frame, double source_ms);
  // Adds `ms` to one stage's time of `frame` (no-op for a frame not read).
  void addStage(int64_t frame, double FrameRecord::*stage_ms, double ms);
  // The frontend is done with `frame`; `keyframe`: it went to the mapper.
  void frontendDone(int64_t frame, bool keyframe);
  // The mapper published keyframe `frame`'s cells; the map's size then.
  void mapped(int64_t frame, int64_t map_bytes, int64_t map_polygons, int64_t map_cells);

  std::deque<FrameRecord> records() const;
  // CSV with a header row, one row per frame; map sizes carry forward to later frames.
  Status writeCsv(const std::string& path) const;

 private:
  FrameRecord* find(int64_t frame);  // under mutex_
  double sinceStartMs() const;

  mutable std::mutex mutex_;
  std::chrono::steady_clock::time_point start_;
  std::deque<FrameRecord> records_;
};

// Times one stage of one frame into the stage's histogram and, when tracing, the frame's
// record.
class StageTimer {
 public:
  StageTimer(metrics::Histogram& histogram, FrameTrace* trace, int64_t frame,
             double FrameRecord::*stage_ms)
      : timer_(histogram), trace_(trace), frame_(frame), stage_ms_(stage_ms) {}
  ~StageTimer() {
    if (trace_) trace_->addStage(frame_, stage_ms_, timer_.elapsedMs());
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  metrics::ScopedTimer timer_;
  FrameTrace* trace_;
  int64_t frame_;
  double FrameRecord::*stage_ms_;
};

}  // namespace flatland::app
