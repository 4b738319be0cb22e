// Configuration of frame sources and the synthetic renderer's sensor noise.
#pragma once

#include <string>

#include "core/status.h"

namespace flatland::sensors {

struct SourceConfig {
  // KIND:PATH, e.g. "synthetic:two_level", "7scenes:../shared/data/rgbd/...", "tum:DIR"; or
  // "robot": the frames a robot pushes over /robot (the server's robot link); "none": no
  // frames, the server serves a stored map.
  std::string uri = "synthetic:two_level";
  int64_t max_frames = 0;   // 0 = all frames
  int64_t first_frame = 0;  // start at this frame of the recording (its index)
  // Replay at the recorded rate, dropping frames when behind (false: as fast as possible,
  // losing none; a robot is then held back instead).
  bool realtime = true;
  // The recorded rate times this when realtime: 1.5 plays a 10 Hz recording at 15 Hz.
  double playback_speed = 1.0;
  std::string worlds_dir = "config/worlds";
  // gst: the side-by-side stereo camera's calibration file (flatland-calibrate stereo).
  std::string stereo_calibration;
  // Nice value of the thread that reads frames: reading has slack within a frame's period,
  // while a keyframe's odometry and map update are its latency.
  int thread_nice = 5;

  template <typename F>
  void fields(F& f) {
    f("uri", uri);
    f("max_frames", max_frames);
    f("first_frame", first_frame);
    f("realtime", realtime);
    f("playback_speed", playback_speed);
    f("worlds_dir", worlds_dir);
    f("stereo_calibration", stereo_calibration);
    f("thread_nice", thread_nice);
  }
  Status validate() const;
};

struct SyntheticNoiseConfig {
  int64_t seed = 42;
  std::string depth_model = "stereo";  // none | stereo | kinect: noise of the depth image
  double max_depth_m = 10.0;           // farther depth pixels are invalid
  double image_noise_sigma = 2.0;      // grey-level noise of the rendered images
  double stereo_disparity_sigma_px = 0.25;
  double kinect_sigma_coefficient = 1.425e-3;  // sigma_z = c * z^2 (m), Khoshelham & Elberink
  double hole_fraction = 0.01;
  double gyro_noise_rad_s = 1.7e-4;
  double gyro_bias_rad_s = 2e-3;
  double accel_noise_m_s2 = 2e-3;
  double accel_bias_m_s2 = 3e-2;
  double imu_rate_hz = 200;
  // The right image of the stereo pair costs a second render and only stereo matching on
  // synthetic worlds reads it (the depth image is rendered, not matched).
  bool render_right_image = false;

  template <typename F>
  void fields(F& f) {
    f("seed", seed);
    f("depth_model", depth_model);
    f("max_depth_m", max_depth_m);
    f("image_noise_sigma", image_noise_sigma);
    f("stereo_disparity_sigma_px", stereo_disparity_sigma_px);
    f("kinect_sigma_coefficient", kinect_sigma_coefficient);
    f("hole_fraction", hole_fraction);
    f("gyro_noise_rad_s", gyro_noise_rad_s);
    f("gyro_bias_rad_s", gyro_bias_rad_s);
    f("accel_noise_m_s2", accel_noise_m_s2);
    f("accel_bias_m_s2", accel_bias_m_s2);
    f("imu_rate_hz", imu_rate_hz);
    f("render_right_image", render_right_image);
  }
  Status validate() const;
};

}  // namespace flatland::sensors
