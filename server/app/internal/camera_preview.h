// The robot camera's live view for viewers: the newest frame's colour (else its left grey
// image), downscaled as it arrives at most max_camera_rate_hz (source time), and JPEG-coded
// once when a viewer first asks for it, whatever the number of viewers.
#pragma once

#include <memory>
#include <mutex>
#include <optional>

#include "core/image.h"
#include "flatland/v1/flatland.pb.h"
#include "sensors/frame.h"
#include "streaming/streaming_config.h"

namespace flatland::app::internal {

class CameraPreview {
 public:
  explicit CameraPreview(const streaming::StreamingConfig& config);

  // Frontend thread: keeps a downscaled copy of `frame` when the last one kept is older than
  // the rate allows. Frames without an image are ignored.
  void offer(const sensors::Frame& frame);
  // Any thread: the newest kept frame as a CameraImage; null before the first.
  std::shared_ptr<const v1::CameraImage> latest();

 private:
  const int width_px_, jpeg_quality_;
  const double min_interval_s_;
  std::mutex mutex_;
  struct Kept {
    ColorImage image;
    double stamp_s;
    int64_t frame_index;
  };
  std::optional<Kept> kept_;  // not coded yet
  std::optional<double> kept_stamp_s_;
  std::shared_ptr<const v1::CameraImage> coded_;
};

}  // namespace flatland::app::internal
