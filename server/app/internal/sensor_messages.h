// A frame source's sensors and frames as robot-link messages (SensorInfo, SensorFrame), as a
// robot's bridge would send them: flatland-robot pushes datasets this way.
#pragma once

#include <string>

#include "core/status.h"
#include "flatland/v1/flatland.pb.h"
#include "sensors/frame.h"

namespace flatland::app::internal {

// Metres per unit of the 16-bit depth the link carries.
inline constexpr double kLinkDepthScaleM = 0.001;

struct FrameEncoding {
  bool jpeg = true;       // colour and stereo images as JPEG (else PNG, lossless)
  int jpeg_quality = 90;  // 0..100
};

// InvalidArgument for a source the link cannot carry (point clouds, no depth or right image).
// The IMU's rate is read off the samples of `first_frame`.
StatusOr<v1::SensorInfo> sensorInfoOf(const sensors::SourceInfo& info,
                                      const sensors::Frame& first_frame, const std::string& name);
v1::SensorFrame sensorFrameOf(const sensors::Frame& frame, const sensors::SourceInfo& info,
                              const FrameEncoding& encoding);

}  // namespace flatland::app::internal
