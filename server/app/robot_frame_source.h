// `--source robot`: the frames a robot pushes over /robot (service/robot_link.h) as a live
// frame source for the pipeline. The robot declares its camera when it connects; a robot
// that reconnects must declare the same sensors (the map and the odometry were built on
// them). Frames wait in a bounded queue, decoded on the source thread: a live run drops the
// oldest when the queue is full and counts it, a lossless run (source.realtime false) holds
// the robot back instead. A bad frame is refused naming its field, counted, and the link goes
// on.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/bounded_queue.h"
#include "core/metrics.h"
#include "sensors/frame_source.h"
#include "service/robot_link.h"

namespace flatland::app {

class RobotFrameSource : public sensors::FrameSource, public service::RobotLink {
 public:
  // `needs_ground_truth`: poses come from ground truth (odometry.pose_source), so a robot
  // must declare it sends some.
  RobotFrameSource(bool lossless, bool needs_ground_truth, metrics::Registry& registry);

  // FrameSource: next() waits for a robot's frame; false once interrupted.
  const sensors::SourceInfo& info() const override { return info_; }
  StatusOr<bool> next(sensors::Frame& frame) override;
  void interrupt() override { queue_.close(); }

  // RobotLink (the server's network thread).
  Status connect(const v1::SensorInfo& info, std::function<void(const Status&)> report) override;
  Status push(v1::SensorFrame frame, size_t message_bytes) override;
  bool hasRoom() const override;
  void feedback(const v1::RobotFeedback& feedback) override;
  void disconnect(const std::string& reason) override;
  v1::RobotLinkState state() const override;

  // {state, robot, connects, frames_received, frames_rejected, frames_dropped,
  //  uplink_bytes_per_frame, offline_reason, feedback}
  nlohmann::json statusJson() const;

 private:
  // The declared sensors as a SourceInfo; InvalidArgument naming a bad field.
  static StatusOr<sensors::SourceInfo> sourceInfoOf(const v1::SensorInfo& info);
  Status checkFrame(const v1::SensorFrame& frame) const;  // with mutex_ held
  Status decode(const v1::SensorFrame& message, sensors::Frame& frame) const;

  static constexpr size_t kQueueFrames = 4;
  const bool lossless_, needs_ground_truth_;
  sensors::SourceInfo info_;  // complete once the first robot declared its sensors
  double depth_units_per_metre_ = 0;
  BoundedQueue<std::shared_ptr<const v1::SensorFrame>> queue_{kQueueFrames};
  int64_t next_index_ = 0;  // the source thread's

  mutable std::mutex mutex_;
  std::optional<v1::SensorInfo> declared_;  // the first robot's sensors
  bool online_ = false;
  std::string robot_name_, offline_reason_ = "no robot has connected";
  std::function<void(const Status&)> report_;
  double last_timestamp_s_ = 0;
  bool has_last_timestamp_ = false;
  v1::RobotFeedback feedback_;
  int64_t connects_ = 0, frames_received_ = 0, frames_rejected_ = 0, frames_dropped_ = 0;
  uint64_t frame_bytes_ = 0;

  metrics::Gauge& online_gauge_;
  metrics::Counter& frames_counter_;
  metrics::Counter& rejected_counter_;
  metrics::Counter& dropped_counter_;
};

}  // namespace flatland::app
