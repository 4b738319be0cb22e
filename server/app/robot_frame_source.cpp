#include "app/robot_frame_source.h"

#include <cmath>

#include "core/log.h"
#include "protocol/pose_proto.h"
#include "sensors/image_codec.h"

namespace flatland::app {
namespace {

std::string sizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

Status checkSize(int width, int height, const sensors::PinholeCamera& camera,
                 const std::string& what) {
  if (width == camera.width && height == camera.height) return okStatus();
  return invalidArgument(what + ": " + sizeText(width, height) + ", the declared camera is " +
                         sizeText(camera.width, camera.height));
}

}  // namespace

RobotFrameSource::RobotFrameSource(bool lossless, bool needs_ground_truth,
                                   metrics::Registry& registry)
    : lossless_(lossless),
      needs_ground_truth_(needs_ground_truth),
      online_gauge_(registry.gauge("robot_link_online", "1 while a robot is connected")),
      frames_counter_(registry.counter("robot_frames_received", "Frames the robot pushed")),
      rejected_counter_(
          registry.counter("robot_frames_rejected",
                           "Robot frames refused: a bad field or an image that does not decode")),
      dropped_counter_(registry.counter("robot_frames_dropped",
                                        "Robot frames dropped by the full queue (live runs)")) {
  info_.kind = "robot";
  info_.live = true;
}

StatusOr<sensors::SourceInfo> RobotFrameSource::sourceInfoOf(const v1::SensorInfo& info) {
  sensors::SourceInfo out;
  const v1::CameraIntrinsics& c = info.camera();
  if (c.width() == 0 || c.height() == 0 || c.width() > 16384 || c.height() > 16384)
    return invalidArgument("sensor_info.camera: size " + sizeText(c.width(), c.height()) +
                           " must be 1..16384 pixels a side");
  if (!(std::isfinite(c.fx()) && c.fx() > 0 && std::isfinite(c.fy()) && c.fy() > 0 &&
        std::isfinite(c.cx()) && std::isfinite(c.cy())))
    return invalidArgument("sensor_info.camera: fx and fy must be positive, cx and cy finite");
  out.camera.width = static_cast<int>(c.width());
  out.camera.height = static_cast<int>(c.height());
  out.camera.fx = c.fx();
  out.camera.fy = c.fy();
  out.camera.cx = c.cx();
  out.camera.cy = c.cy();
  const bool rgbd = info.depth_scale_m() > 0, stereo = info.stereo_baseline_m() > 0;
  if (rgbd == stereo || !std::isfinite(info.depth_scale_m()) ||
      !std::isfinite(info.stereo_baseline_m()))
    return invalidArgument(
        "sensor_info: declare exactly one of depth_scale_m (RGB-D) or stereo_baseline_m (stereo)");
  out.has_color = rgbd;
  out.has_depth = rgbd;
  out.has_right = stereo;
  if (stereo) out.baseline_m = info.stereo_baseline_m();
  if (!(std::isfinite(info.imu_rate_hz()) && info.imu_rate_hz() >= 0))
    return invalidArgument("sensor_info.imu_rate_hz: must be 0 (no IMU) or positive");
  out.has_imu = info.imu_rate_hz() > 0;
  if (out.has_imu) {
    if (!info.has_t_c_i()) return invalidArgument("sensor_info.t_c_i: needed with an IMU");
    ASSIGN_OR_RETURN(out.T_C_I, protocol::checkedFromProto(info.t_c_i(), "sensor_info.t_c_i"));
  }
  if (info.has_t_b_c()) {
    ASSIGN_OR_RETURN(out.T_B_C, protocol::checkedFromProto(info.t_b_c(), "sensor_info.t_b_c"));
  }
  if (info.has_ground_truth_gravity()) {
    ASSIGN_OR_RETURN(Eigen::Vector3d gravity,
                     protocol::checkedFromProto(info.ground_truth_gravity(),
                                                "sensor_info.ground_truth_gravity"));
    if (gravity.norm() < 1e-6)
      return invalidArgument("sensor_info.ground_truth_gravity: must be a direction, not zero");
    out.gravity_W = gravity.normalized();
    out.has_ground_truth = true;
  }
  if (!(std::isfinite(info.frame_rate_hz()) && info.frame_rate_hz() >= 0))
    return invalidArgument("sensor_info.frame_rate_hz: must be positive (or 0: unknown)");
  out.nominal_rate_hz = info.frame_rate_hz();
  return out;
}

Status RobotFrameSource::connect(const v1::SensorInfo& info,
                                 std::function<void(const Status&)> report) {
  ASSIGN_OR_RETURN(const sensors::SourceInfo declared, sourceInfoOf(info));
  if (needs_ground_truth_ && !declared.has_ground_truth)
    return failedPrecondition(
        "sensor_info: odometry.pose_source is ground_truth, and this robot declares no "
        "ground_truth_gravity (it sends no ground truth)");
  std::lock_guard lock(mutex_);
  if (declared_) {
    v1::SensorInfo first = *declared_, again = info;
    first.clear_robot_name();
    again.clear_robot_name();
    if (first.SerializeAsString() != again.SerializeAsString())
      return failedPrecondition("sensor_info: differs from the sensors this map is built on (" +
                                sizeText(info_.camera.width, info_.camera.height) +
                                (info_.has_right ? " stereo" : " RGB-D") +
                                "); restart the server to change sensors");
  } else {
    // Set once, before any frame: the pipeline's threads read these from the first frame on
    // (kind, path and frame_count, which status requests read at any time, stay as they are).
    info_.camera = declared.camera;
    info_.baseline_m = declared.baseline_m;
    info_.has_color = declared.has_color;
    info_.has_depth = declared.has_depth;
    info_.has_right = declared.has_right;
    info_.has_imu = declared.has_imu;
    info_.has_ground_truth = declared.has_ground_truth;
    info_.gravity_W = declared.gravity_W;
    info_.T_C_I = declared.T_C_I;
    info_.T_B_C = declared.T_B_C;
    info_.nominal_rate_hz = declared.nominal_rate_hz;
    depth_units_per_metre_ = declared.has_depth ? 1.0 / info.depth_scale_m() : 0;
    declared_ = info;
  }
  online_ = true;
  robot_name_ = info.robot_name();
  report_ = std::move(report);
  has_last_timestamp_ = false;  // a new connection may restart the robot's clock
  feedback_.Clear();
  ++connects_;
  online_gauge_.set(1);
  return okStatus();
}

Status RobotFrameSource::checkFrame(const v1::SensorFrame& frame) const {
  if (!std::isfinite(frame.timestamp_s()))
    return invalidArgument("sensor_frame.timestamp_s: not finite");
  if (has_last_timestamp_ && !(frame.timestamp_s() > last_timestamp_s_))
    return invalidArgument("sensor_frame.timestamp_s: " + std::to_string(frame.timestamp_s()) +
                           " is not after the previous frame's " +
                           std::to_string(last_timestamp_s_));
  if (info_.has_depth) {
    if (frame.color().empty()) return invalidArgument("sensor_frame.color: missing (RGB-D robot)");
    if (frame.depth().empty()) return invalidArgument("sensor_frame.depth: missing (RGB-D robot)");
  } else {
    if (frame.left().empty()) return invalidArgument("sensor_frame.left: missing (stereo robot)");
    if (frame.right().empty()) return invalidArgument("sensor_frame.right: missing (stereo robot)");
  }
  for (int i = 0; i < frame.imu_size(); ++i) {
    const v1::ImuReading& r = frame.imu(i);
    const std::string what = "sensor_frame.imu[" + std::to_string(i) + "]";
    if (!std::isfinite(r.timestamp_s())) return invalidArgument(what + ".timestamp_s: not finite");
    RETURN_IF_ERROR(protocol::checkedFromProto(r.gyro_rad_s(), what + ".gyro_rad_s").status());
    RETURN_IF_ERROR(protocol::checkedFromProto(r.accel_m_s2(), what + ".accel_m_s2").status());
  }
  if (frame.has_odometry_t_w_b()) {
    RETURN_IF_ERROR(
        protocol::checkedFromProto(frame.odometry_t_w_b(), "sensor_frame.odometry_t_w_b").status());
  }
  if (frame.odometry_covariance_size() != 0 && frame.odometry_covariance_size() != 36)
    return invalidArgument(
        "sensor_frame.odometry_covariance: " + std::to_string(frame.odometry_covariance_size()) +
        " values, 36 expected (6x6)");
  for (double v : frame.odometry_covariance())
    if (!std::isfinite(v)) return invalidArgument("sensor_frame.odometry_covariance: not finite");
  if (frame.has_ground_truth_t_w_c()) {
    RETURN_IF_ERROR(
        protocol::checkedFromProto(frame.ground_truth_t_w_c(), "sensor_frame.ground_truth_t_w_c")
            .status());
  }
  return okStatus();
}

Status RobotFrameSource::push(v1::SensorFrame frame, size_t message_bytes) {
  {
    std::lock_guard lock(mutex_);
    if (Status status = checkFrame(frame); !status.ok()) {
      ++frames_rejected_;
      rejected_counter_.increment();
      return status;
    }
    last_timestamp_s_ = frame.timestamp_s();
    has_last_timestamp_ = true;
    ++frames_received_;
    frame_bytes_ += message_bytes;
  }
  frames_counter_.increment();
  auto item = std::make_shared<const v1::SensorFrame>(std::move(frame));
  const uint64_t dropped_before = queue_.dropped();
  const bool queued = lossless_ ? queue_.tryPush(std::move(item)) : queue_.push(std::move(item));
  if (!queued || queue_.dropped() > dropped_before) {
    std::lock_guard lock(mutex_);
    ++frames_dropped_;
    dropped_counter_.increment();
  }
  return okStatus();
}

bool RobotFrameSource::hasRoom() const { return !lossless_ || queue_.size() < kQueueFrames; }

StatusOr<bool> RobotFrameSource::next(sensors::Frame& frame) {
  while (auto message = queue_.pop()) {
    frame = sensors::Frame();
    if (Status status = decode(**message, frame); !status.ok()) {
      log::warn("robot link: {}", status.message());
      std::function<void(const Status&)> report;
      {
        std::lock_guard lock(mutex_);
        ++frames_rejected_;
        report = report_;
      }
      rejected_counter_.increment();
      if (report) report(status);
      continue;
    }
    frame.index = next_index_++;
    return true;
  }
  return false;  // interrupted
}

Status RobotFrameSource::decode(const v1::SensorFrame& message, sensors::Frame& frame) const {
  frame.timestamp_s = message.timestamp_s();
  const sensors::PinholeCamera& camera = info_.camera;
  if (info_.has_depth) {
    ASSIGN_OR_RETURN(frame.color, sensors::decodeColor(message.color(), "sensor_frame.color"));
    RETURN_IF_ERROR(
        checkSize(frame.color.width(), frame.color.height(), camera, "sensor_frame.color"));
    frame.gray = sensors::toGray(frame.color);
    ASSIGN_OR_RETURN(frame.depth,
                     sensors::decodeDepth16(message.depth(), camera.width, camera.height,
                                            depth_units_per_metre_, "sensor_frame.depth"));
    RETURN_IF_ERROR(
        checkSize(frame.depth.width(), frame.depth.height(), camera, "sensor_frame.depth"));
  } else {
    ASSIGN_OR_RETURN(frame.gray, sensors::decodeGray(message.left(), "sensor_frame.left"));
    RETURN_IF_ERROR(
        checkSize(frame.gray.width(), frame.gray.height(), camera, "sensor_frame.left"));
    ASSIGN_OR_RETURN(frame.right_gray, sensors::decodeGray(message.right(), "sensor_frame.right"));
    RETURN_IF_ERROR(checkSize(frame.right_gray.width(), frame.right_gray.height(), camera,
                              "sensor_frame.right"));
  }
  for (const v1::ImuReading& r : message.imu()) {
    frame.imu.push_back({r.timestamp_s(), protocol::fromProto(r.gyro_rad_s()),
                         protocol::fromProto(r.accel_m_s2())});
  }
  if (message.has_ground_truth_t_w_c()) {
    ASSIGN_OR_RETURN(frame.T_W_C_true,
                     protocol::checkedFromProto(message.ground_truth_t_w_c(),
                                                "sensor_frame.ground_truth_t_w_c"));
  }
  return okStatus();
}

void RobotFrameSource::feedback(const v1::RobotFeedback& feedback) {
  std::lock_guard lock(mutex_);
  feedback_ = feedback;
}

void RobotFrameSource::disconnect(const std::string& reason) {
  std::lock_guard lock(mutex_);
  online_ = false;
  offline_reason_ = reason;
  report_ = nullptr;
  online_gauge_.set(0);
}

v1::RobotLinkState RobotFrameSource::state() const {
  std::lock_guard lock(mutex_);
  return online_ ? v1::ROBOT_LINK_ONLINE : v1::ROBOT_LINK_OFFLINE;
}

nlohmann::json RobotFrameSource::statusJson() const {
  std::lock_guard lock(mutex_);
  return {{"state", online_ ? "online" : "offline"},
          {"robot", robot_name_},
          {"offline_reason", online_ ? "" : offline_reason_},
          {"connects", connects_},
          {"frames_received", frames_received_},
          {"frames_rejected", frames_rejected_},
          {"frames_dropped", frames_dropped_},
          {"uplink_bytes_per_frame",
           frames_received_ > 0 ? static_cast<double>(frame_bytes_) / frames_received_ : 0.0},
          {"feedback", v1::RobotFeedback::State_Name(feedback_.state())}};
}

}  // namespace flatland::app
