// synthetic:NAME — frames rendered from config/worlds/NAME.yaml along its trajectory: grey
// image (and the rectified stereo pair's right image and the left image's true disparity if
// render_right_image), depth (with the configured noise model), colour, IMU (noise and bias),
// the true pose and per-pixel ground-truth surface ids and labels. Deterministic for a given
// seed.
#pragma once

#include <memory>
#include <random>

#include "sensors/frame_source.h"
#include "sensors/internal/fast_random.h"
#include "sensors/renderer.h"
#include "sensors/synthetic_world.h"
#include "sensors/trajectory.h"

namespace flatland::sensors {

class SyntheticSource : public FrameSource {
 public:
  static StatusOr<std::unique_ptr<SyntheticSource>> open(const std::string& world_path,
                                                         const SyntheticNoiseConfig& noise,
                                                         int64_t max_frames);

  const SourceInfo& info() const override { return info_; }
  StatusOr<bool> next(Frame& frame) override;

  // The next call to next() renders frame `index` (frames are independent renders; its IMU
  // samples cover the interval since frame index - 1). Past the end, next() returns false.
  void seek(int64_t index) { next_index_ = std::max<int64_t>(0, index); }
  Status skipTo(int64_t index) override {
    seek(index);
    return okStatus();
  }

  // Frame `index` at time `t` seen from the robot base at T_W_B instead of the trajectory's
  // pose, with the configured noise; its IMU samples are `ideal_imu` (the motion's since the
  // previous frame) with the configured noise and biases (a simulated robot's sensors).
  void render(const Pose& T_W_B, double t, int64_t index, std::vector<ImuSample> ideal_imu,
              Frame& frame);
  double imuRateHz() const { return noise_.imu_rate_hz; }

  const SyntheticWorld& world() const { return *world_; }
  const Trajectory& trajectory() const { return trajectory_; }

 private:
  SyntheticSource(std::unique_ptr<SyntheticWorld> world, const SyntheticNoiseConfig& noise,
                  int64_t frame_count);
  // The images, depth and ground truth of frame `k`; the noise generator, to draw the IMU's.
  internal::FastRandom renderAt(const Pose& T_W_B, double t, int64_t k, Frame& frame);
  // The IMU's white noise and biases, drawn from `rng`.
  void addImuNoise(ImuSample& sample, internal::FastRandom& rng) const;

  std::unique_ptr<SyntheticWorld> world_;  // heap: the renderer keeps a reference
  SyntheticNoiseConfig noise_;
  Trajectory trajectory_;
  Renderer renderer_;
  SourceInfo info_;
  int64_t frame_count_;
  int64_t next_index_ = 0;
  Eigen::Vector3d gyro_bias_, accel_bias_;
  RenderedView left_, right_;
};

}  // namespace flatland::sensors
