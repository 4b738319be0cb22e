// What the pipeline's stages pass each other through their bounded queues
// (docs/design.md, "Data flow and threads").
#pragma once

#include <cstdint>

#include "core/bounded_queue.h"
#include "core/image.h"
#include "core/metrics.h"
#include "core/pose.h"
#include "sensors/frame.h"

namespace flatland::app {

// A keyframe for the mapper, posed in the odometry's frame (before loop-closure corrections).
struct KeyframeItem {
  uint64_t id;
  int64_t frame_index;
  Pose T_W_C;
  sensors::PointCloud cloud;
};

// A keyframe for loop closure: its odometry pose and images.
struct LoopItem {
  uint64_t id;
  Pose T_W_C_odometry;
  GrayImage gray;
  DepthImage depth;
};

// Live pacing (`realtime`): a full queue drops its oldest item and counts it in `dropped`.
// A replay as fast as possible waits for room instead and loses nothing.
template <typename T>
void enqueue(BoundedQueue<T>& queue, T item, bool realtime, metrics::Counter* dropped) {
  if (!realtime) {
    queue.pushWait(std::move(item));
    return;
  }
  const uint64_t dropped_before = queue.dropped();
  queue.push(std::move(item));
  if (dropped && queue.dropped() > dropped_before) dropped->increment();
}

}  // namespace flatland::app
