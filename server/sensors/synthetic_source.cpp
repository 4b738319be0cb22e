#include "sensors/synthetic_source.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sensors/internal/fast_random.h"

namespace flatland::sensors {
namespace {

using internal::FastRandom;

Eigen::Vector3d randomDirection(FastRandom& rng) {
  Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
  return v.normalized();
}

void addImageNoise(GrayImage& image, double sigma, FastRandom& rng) {
  if (sigma <= 0) return;
  uint8_t* p = image.data();
  for (size_t i = 0; i < image.size(); ++i) {
    p[i] = static_cast<uint8_t>(std::clamp(std::lround(p[i] + sigma * rng.fastNormal()), 0L, 255L));
  }
}

}  // namespace

StatusOr<std::unique_ptr<SyntheticSource>> SyntheticSource::open(const std::string& world_path,
                                                                 const SyntheticNoiseConfig& noise,
                                                                 int64_t max_frames) {
  ASSIGN_OR_RETURN(SyntheticWorld world, SyntheticWorld::load(world_path));
  auto owned = std::make_unique<SyntheticWorld>(std::move(world));
  const TrajectorySpec& t = owned->spec().trajectory;
  const Trajectory trajectory(t);
  int64_t count = t.waypoints.size() == 1
                      ? t.static_frames
                      : static_cast<int64_t>(
                            std::floor(trajectory.duration_s() * owned->spec().camera.rate_hz)) +
                            1;
  if (max_frames > 0) count = std::min(count, max_frames);
  auto source =
      std::unique_ptr<SyntheticSource>(new SyntheticSource(std::move(owned), noise, count));
  source->info_.path = world_path;
  return source;
}

SyntheticSource::SyntheticSource(std::unique_ptr<SyntheticWorld> world,
                                 const SyntheticNoiseConfig& noise, int64_t frame_count)
    : world_(std::move(world)),
      noise_(noise),
      trajectory_(world_->spec().trajectory),
      renderer_(*world_),
      frame_count_(frame_count) {
  info_.kind = "synthetic";
  info_.camera = world_->camera();
  info_.baseline_m = world_->spec().camera.baseline_m;
  info_.has_color = info_.has_depth = true;
  info_.has_right = info_.has_disparity_truth = noise_.render_right_image;
  info_.has_imu = info_.has_ground_truth = true;
  info_.gravity_W = Eigen::Vector3d(0, 0, -1);
  info_.T_B_C = world_->T_B_C();
  info_.T_C_I = info_.T_B_C->inverse();  // the IMU sits at the base origin
  info_.nominal_rate_hz = world_->spec().camera.rate_hz;
  info_.frame_count = frame_count_;
  FastRandom rng(static_cast<uint64_t>(noise_.seed) * 0x51ED2705ull + 1);
  gyro_bias_ = noise_.gyro_bias_rad_s * randomDirection(rng);
  accel_bias_ = noise_.accel_bias_m_s2 * randomDirection(rng);
}

StatusOr<bool> SyntheticSource::next(Frame& frame) {
  if (next_index_ >= frame_count_) return false;
  const int64_t k = next_index_++;
  const double rate = info_.nominal_rate_hz;
  const double t = k / rate;
  FastRandom rng = renderAt(trajectory_.T_W_B(t), t, k, frame);

  // IMU samples on the IMU clock in (t_prev, t]; the first frame gets none.
  frame.imu.clear();
  if (k > 0) {
    const double dt = 1.0 / noise_.imu_rate_hz;
    const double t_prev = (k - 1) / rate;
    for (int64_t j = static_cast<int64_t>(std::floor(t_prev / dt)) + 1; j * dt <= t + 1e-12; ++j) {
      ImuSample s = trajectory_.idealImu(j * dt, dt);
      addImuNoise(s, rng);
      frame.imu.push_back(s);
    }
  }
  return true;
}

void SyntheticSource::render(const Pose& T_W_B, double t, int64_t index,
                             std::vector<ImuSample> ideal_imu, Frame& frame) {
  FastRandom rng = renderAt(T_W_B, t, index, frame);
  for (ImuSample& s : ideal_imu) addImuNoise(s, rng);
  frame.imu = std::move(ideal_imu);
}

void SyntheticSource::addImuNoise(ImuSample& sample, FastRandom& rng) const {
  for (int a = 0; a < 3; ++a) {
    sample.gyro_rad_s[a] += gyro_bias_[a] + noise_.gyro_noise_rad_s * rng.normal();
    sample.accel_m_s2[a] += accel_bias_[a] + noise_.accel_noise_m_s2 * rng.normal();
  }
}

FastRandom SyntheticSource::renderAt(const Pose& T_W_B, double t, int64_t k, Frame& frame) {
  const Pose T_W_C = T_W_B * *info_.T_B_C;
  const PinholeCamera& camera = info_.camera;
  const double baseline = *info_.baseline_m;

  renderer_.render(camera, T_W_C, left_);
  if (info_.has_right) {
    renderer_.render(camera,
                     T_W_C * Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(baseline, 0, 0)),
                     right_);
  }

  FastRandom rng(static_cast<uint64_t>(noise_.seed) * 1000003ull + static_cast<uint64_t>(k) + 7);
  frame.index = k;
  frame.timestamp_s = t;
  frame.T_W_C_true = T_W_C;
  frame.gray = left_.gray;
  frame.color = left_.color;
  frame.right_gray = info_.has_right ? right_.gray : GrayImage{};
  frame.surface_id = left_.surface_id;
  frame.label = left_.label;
  frame.cloud = {};
  addImageNoise(frame.gray, noise_.image_noise_sigma, rng);
  // The right image's noise is drawn or skipped, so that the depth noise after it, and so the
  // left frame, is the same whether or not the right image is rendered.
  if (info_.has_right) {
    addImageNoise(frame.right_gray, noise_.image_noise_sigma, rng);
  } else if (noise_.image_noise_sigma > 0) {
    rng.discard(frame.gray.size());
  }

  frame.depth = left_.depth;
  const double fb = camera.fx * baseline;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (info_.has_right) {
    frame.disparity_true_px = Image<float>(left_.depth.width(), left_.depth.height());
    for (size_t i = 0; i < left_.depth.size(); ++i) {
      const float z = left_.depth.data()[i];
      frame.disparity_true_px.data()[i] =
          std::isfinite(z) && z > 0 ? static_cast<float>(fb / z) : nan;
    }
  } else {
    frame.disparity_true_px = {};
  }
  float* depth = frame.depth.data();
  for (size_t i = 0; i < frame.depth.size(); ++i) {
    double z = depth[i];
    if (!std::isfinite(z)) continue;
    if (noise_.depth_model == "stereo") {
      const double disparity = fb / z + noise_.stereo_disparity_sigma_px * rng.fastNormal();
      z = disparity > 0 ? fb / disparity : std::numeric_limits<double>::infinity();
    } else if (noise_.depth_model == "kinect") {
      z += noise_.kinect_sigma_coefficient * z * z * rng.fastNormal();
    }
    const bool hole = noise_.hole_fraction > 0 && rng.uniform() < noise_.hole_fraction;
    depth[i] = (hole || !(z > 0) || z > noise_.max_depth_m) ? nan : static_cast<float>(z);
  }
  return rng;
}

}  // namespace flatland::sensors
