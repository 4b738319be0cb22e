// A FrameSource over a list of per-frame files known up front (7-Scenes, TUM, Karlsruhe,
// EuRoC, Middlebury): the adapters parse their index files into FrameFiles, this class loads
// the images of one frame at a time.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sensors/frame_source.h"

namespace flatland::sensors::internal {

struct FrameFiles {
  double timestamp_s = 0;
  std::string color;  // colour image (grey is derived from it), or empty
  std::string gray;   // grey left image when there is no colour
  std::string right;  // grey right image, or empty
  std::string depth;  // 16-bit depth PNG, or empty
  std::optional<Pose> T_W_C_true;
  std::vector<ImuSample> imu;
};

class IndexedSource : public FrameSource {
 public:
  // Runs after the images are read, e.g. to rectify them or attach extra ground truth.
  using PostProcess = std::function<Status(Frame&)>;

  IndexedSource(SourceInfo info, std::vector<FrameFiles> frames, double depth_units_per_metre,
                PostProcess post = {});

  const SourceInfo& info() const override { return info_; }
  StatusOr<bool> next(Frame& frame) override;

 private:
  SourceInfo info_;
  std::vector<FrameFiles> frames_;
  double depth_units_per_metre_;
  PostProcess post_;
  size_t next_ = 0;
  bool failed_ = false;
};

// Keeps the first `max_frames` entries (0 = all).
void truncateFrames(std::vector<FrameFiles>& frames, int64_t max_frames);

// Checks that timestamps strictly increase; the error names the index file and frame.
Status checkIncreasing(const std::vector<FrameFiles>& frames, const std::string& index_path);

}  // namespace flatland::sensors::internal
