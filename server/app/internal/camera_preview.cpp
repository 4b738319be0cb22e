#include "app/internal/camera_preview.h"

#include "sensors/image_codec.h"

namespace flatland::app::internal {

CameraPreview::CameraPreview(const streaming::StreamingConfig& config)
    : width_px_(config.camera_width_px),
      jpeg_quality_(config.camera_jpeg_quality),
      min_interval_s_(config.max_camera_rate_hz > 0 ? 1.0 / config.max_camera_rate_hz : 0) {}

void CameraPreview::offer(const sensors::Frame& frame) {
  if (frame.color.empty() && frame.gray.empty()) return;
  {
    std::lock_guard lock(mutex_);
    // A source clock that went backwards (a reconnected robot) starts the spacing again.
    if (kept_stamp_s_ && frame.timestamp_s >= *kept_stamp_s_ &&
        frame.timestamp_s - *kept_stamp_s_ < min_interval_s_)
      return;
    kept_stamp_s_ = frame.timestamp_s;
  }
  Kept kept{frame.color.empty() ? sensors::downscaled(sensors::toColor(frame.gray), width_px_)
                                : sensors::downscaled(frame.color, width_px_),
            frame.timestamp_s, frame.index};
  std::lock_guard lock(mutex_);
  kept_ = std::move(kept);
}

std::shared_ptr<const v1::CameraImage> CameraPreview::latest() {
  std::lock_guard lock(mutex_);
  if (kept_) {
    auto image = std::make_shared<v1::CameraImage>();
    image->set_stamp_s(kept_->stamp_s);
    image->set_frame_index(kept_->frame_index);
    image->set_width(static_cast<uint32_t>(kept_->image.width()));
    image->set_height(static_cast<uint32_t>(kept_->image.height()));
    image->set_jpeg(sensors::encodeJpeg(kept_->image, jpeg_quality_));
    coded_ = std::move(image);
    kept_.reset();
  }
  return coded_;
}

}  // namespace flatland::app::internal
