#include "app/internal/sensor_messages.h"

#include "protocol/pose_proto.h"
#include "sensors/image_codec.h"

namespace flatland::app::internal {
namespace {

std::string encodeImage(const ColorImage& image, const FrameEncoding& encoding) {
  return encoding.jpeg ? sensors::encodeJpeg(image, encoding.jpeg_quality)
                       : sensors::encodePng(image);
}

// A grey image for a colour field: the same grey in every channel.
ColorImage colorOf(const GrayImage& gray) {
  ColorImage color(gray.width(), gray.height());
  for (int y = 0; y < gray.height(); ++y)
    for (int x = 0; x < gray.width(); ++x) {
      const uint8_t v = gray.at(x, y);
      color.at(x, y) = {v, v, v};
    }
  return color;
}

std::string encodeGray(const GrayImage& image, const FrameEncoding& encoding) {
  return encoding.jpeg ? sensors::encodeJpeg(colorOf(image), encoding.jpeg_quality)
                       : sensors::encodePng(image);
}

}  // namespace

StatusOr<v1::SensorInfo> sensorInfoOf(const sensors::SourceInfo& info,
                                      const sensors::Frame& first_frame, const std::string& name) {
  const bool rgbd = info.has_depth, stereo = info.has_right && info.baseline_m;
  if (!rgbd && !stereo)
    return invalidArgument("source " + info.kind + ":" + info.path +
                           " has neither depth nor a stereo pair: the robot link carries RGB-D "
                           "or stereo frames");
  v1::SensorInfo out;
  out.set_robot_name(name);
  v1::CameraIntrinsics* camera = out.mutable_camera();
  camera->set_width(static_cast<uint32_t>(info.camera.width));
  camera->set_height(static_cast<uint32_t>(info.camera.height));
  camera->set_fx(info.camera.fx);
  camera->set_fy(info.camera.fy);
  camera->set_cx(info.camera.cx);
  camera->set_cy(info.camera.cy);
  if (rgbd) {
    out.set_depth_scale_m(kLinkDepthScaleM);
  } else {
    out.set_stereo_baseline_m(*info.baseline_m);
  }
  const std::vector<sensors::ImuSample>& imu = first_frame.imu;
  if (info.has_imu && info.T_C_I && imu.size() >= 2 &&
      imu.back().timestamp_s > imu.front().timestamp_s) {
    out.set_imu_rate_hz(static_cast<double>(imu.size() - 1) /
                        (imu.back().timestamp_s - imu.front().timestamp_s));
    *out.mutable_t_c_i() = protocol::toProto(*info.T_C_I);
  }
  if (info.T_B_C) *out.mutable_t_b_c() = protocol::toProto(*info.T_B_C);
  out.set_frame_rate_hz(info.nominal_rate_hz);
  if (info.has_ground_truth) {
    *out.mutable_ground_truth_gravity() =
        protocol::toProto(info.gravity_W.value_or(Eigen::Vector3d(0, 0, -1)));
  }
  return out;
}

v1::SensorFrame sensorFrameOf(const sensors::Frame& frame, const sensors::SourceInfo& info,
                              const FrameEncoding& encoding) {
  v1::SensorFrame out;
  out.set_timestamp_s(frame.timestamp_s);
  if (info.has_depth) {
    out.set_color(frame.color.empty() ? encodeGray(frame.gray, encoding)
                                      : encodeImage(frame.color, encoding));
    out.set_depth(sensors::encodeDepth16Png(frame.depth, 1.0 / kLinkDepthScaleM));
  } else {
    out.set_left(encodeGray(frame.gray, encoding));
    out.set_right(encodeGray(frame.right_gray, encoding));
  }
  for (const sensors::ImuSample& s : frame.imu) {
    v1::ImuReading* reading = out.add_imu();
    reading->set_timestamp_s(s.timestamp_s);
    *reading->mutable_gyro_rad_s() = protocol::toProto(s.gyro_rad_s);
    *reading->mutable_accel_m_s2() = protocol::toProto(s.accel_m_s2);
  }
  if (frame.T_W_C_true) *out.mutable_ground_truth_t_w_c() = protocol::toProto(*frame.T_W_C_true);
  return out;
}

}  // namespace flatland::app::internal
