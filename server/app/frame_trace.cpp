#include "app/frame_trace.h"

#include <cstdio>

#include "core/text_file.h"

namespace flatland::app {

FrameTrace::FrameTrace() : start_(std::chrono::steady_clock::now()) {}

double FrameTrace::sinceStartMs() const {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
      .count();
}

FrameRecord* FrameTrace::find(int64_t frame) {
  // Frames arrive in order and are finished soon after, so search from the back.
  for (auto it = records_.rbegin(); it != records_.rend(); ++it) {
    if (it->frame == frame) return &*it;
    if (it->frame < frame) break;
  }
  return nullptr;
}

void FrameTrace::read(int64_t frame, double source_ms) {
  const double now_ms = sinceStartMs();
  std::lock_guard lock(mutex_);
  FrameRecord& r = records_.emplace_back();
  r.frame = frame;
  r.read_s = now_ms / 1000;
  r.source_ms = source_ms;
}

void FrameTrace::addStage(int64_t frame, double FrameRecord::*stage_ms, double ms) {
  std::lock_guard lock(mutex_);
  if (FrameRecord* r = find(frame)) r->*stage_ms += ms;
}

void FrameTrace::frontendDone(int64_t frame, bool keyframe) {
  const double now_ms = sinceStartMs();
  const int64_t rss_bytes = metrics::currentRssBytes();
  std::lock_guard lock(mutex_);
  if (FrameRecord* r = find(frame)) {
    r->keyframe = keyframe;
    r->rss_bytes = rss_bytes;
    if (!keyframe) r->latency_ms = now_ms - r->read_s * 1000;
  }
}

void FrameTrace::mapped(int64_t frame, int64_t map_bytes, int64_t map_polygons, int64_t map_cells) {
  const double now_ms = sinceStartMs();
  std::lock_guard lock(mutex_);
  if (FrameRecord* r = find(frame)) {
    r->latency_ms = now_ms - r->read_s * 1000;
    r->map_bytes = map_bytes;
    r->map_polygons = map_polygons;
    r->map_cells = map_cells;
  }
}

std::deque<FrameRecord> FrameTrace::records() const {
  std::lock_guard lock(mutex_);
  return records_;
}

Status FrameTrace::writeCsv(const std::string& path) const {
  std::string text =
      "frame,read_s,source_ms,depth_ms,odometry_ms,mapper_ms,publish_ms,persistence_ms,latency_ms,"
      "keyframe,rss_bytes,map_bytes,map_polygons,map_cells\n";
  int64_t map_bytes = 0, map_polygons = 0, map_cells = 0;
  char row[320];
  for (const FrameRecord& r : records()) {
    if (r.map_bytes > 0) {  // else the map after the last mapped keyframe
      map_bytes = r.map_bytes;
      map_polygons = r.map_polygons;
      map_cells = r.map_cells;
    }
    std::snprintf(row, sizeof row,
                  "%lld,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%lld,%lld,%lld,%lld\n",
                  static_cast<long long>(r.frame), r.read_s, r.source_ms, r.depth_ms, r.odometry_ms,
                  r.mapper_ms, r.publish_ms, r.persistence_ms, r.latency_ms, r.keyframe ? 1 : 0,
                  static_cast<long long>(r.rss_bytes), static_cast<long long>(map_bytes),
                  static_cast<long long>(map_polygons), static_cast<long long>(map_cells));
    text += row;
  }
  return writeFileAtomically(path, text);
}

}  // namespace flatland::app
