#include "sensors/internal/indexed_source.h"

#include "sensors/internal/dataset_io.h"

namespace flatland::sensors::internal {

IndexedSource::IndexedSource(SourceInfo info, std::vector<FrameFiles> frames,
                             double depth_units_per_metre, PostProcess post)
    : info_(std::move(info)),
      frames_(std::move(frames)),
      depth_units_per_metre_(depth_units_per_metre),
      post_(std::move(post)) {
  info_.frame_count = static_cast<int64_t>(frames_.size());
}

StatusOr<bool> IndexedSource::next(Frame& frame) {
  if (failed_ || next_ >= frames_.size()) return false;
  const FrameFiles& files = frames_[next_];
  auto load = [&]() -> Status {
    frame = Frame{};
    frame.index = static_cast<int64_t>(next_);
    frame.timestamp_s = files.timestamp_s;
    frame.T_W_C_true = files.T_W_C_true;
    frame.imu = files.imu;
    if (!files.color.empty()) {
      ASSIGN_OR_RETURN(frame.color, readColor(files.color));
      frame.gray = toGray(frame.color);
    } else {
      ASSIGN_OR_RETURN(frame.gray, readGray(files.gray));
    }
    if (!files.right.empty()) {
      ASSIGN_OR_RETURN(frame.right_gray, readGray(files.right));
      if (frame.right_gray.width() != frame.gray.width() ||
          frame.right_gray.height() != frame.gray.height()) {
        return invalidArgument(files.right + ": right image size differs from the left image");
      }
    }
    if (!files.depth.empty()) {
      ASSIGN_OR_RETURN(frame.depth, readDepth16(files.depth, depth_units_per_metre_));
      if (frame.depth.width() != frame.gray.width() ||
          frame.depth.height() != frame.gray.height()) {
        return invalidArgument(files.depth + ": depth image size differs from the colour image");
      }
    }
    if (frame.gray.width() != info_.camera.width || frame.gray.height() != info_.camera.height) {
      return invalidArgument(
          "frame " + std::to_string(next_) + ": image is " + std::to_string(frame.gray.width()) +
          "x" + std::to_string(frame.gray.height()) + ", the camera model says " +
          std::to_string(info_.camera.width) + "x" + std::to_string(info_.camera.height));
    }
    return post_ ? post_(frame) : okStatus();
  };
  if (Status status = load(); !status.ok()) {
    failed_ = true;
    return status;
  }
  ++next_;
  return true;
}

void truncateFrames(std::vector<FrameFiles>& frames, int64_t max_frames) {
  if (max_frames > 0 && static_cast<int64_t>(frames.size()) > max_frames) frames.resize(max_frames);
}

Status checkIncreasing(const std::vector<FrameFiles>& frames, const std::string& index_path) {
  for (size_t i = 1; i < frames.size(); ++i) {
    if (!(frames[i].timestamp_s > frames[i - 1].timestamp_s)) {
      return invalidArgument(index_path + ": timestamps out of order at frame " +
                             std::to_string(i) + " (" + std::to_string(frames[i].timestamp_s) +
                             " after " + std::to_string(frames[i - 1].timestamp_s) + ")");
    }
  }
  return okStatus();
}

}  // namespace flatland::sensors::internal
