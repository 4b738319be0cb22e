// The world frame W from gravity and the floor (docs/design.md, "Frames and units"): z up, along
// the floor normal when a floor is seen (else along the accelerometer's up), the floor at z = 0, x
// along the camera's forward direction projected on the floor.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>

#include "core/pose.h"
#include "core/status.h"
#include "sensors/frame.h"

namespace flatland::odometry {

struct FloorAlignmentOptions {
  double inlier_m = 0.02;
  int iterations = 300;
  int candidate_planes = 4;  // the largest planes considered
  double max_tilt_deg = 45;  // floor normal within this of the prior "up"
  double min_share_of_largest = 0.2;
  double parallel_deg = 5;  // level planes this close in normal are the same up
};

// T_W_C for a cloud in the camera frame C. `up_C` is the prior up direction in C (for a level
// camera in the OpenCV convention, -y; from a gravity vector g_C: -g_C). Fails with
// FailedPrecondition when no plane within max_tilt_deg of the prior has enough support.
StatusOr<Pose> alignToFloor(std::span<const Eigen::Vector3f> points_C, const Eigen::Vector3d& up_C,
                            const FloorAlignmentOptions& options = {});

// T_W_C with z along `up_C` and the camera `height_m` above z = 0.
Pose alignToGravity(const Eigen::Vector3d& up_C, double height_m = 0);

// A recording's ground-truth frame G made level: the least rotation that takes `gravity_G`
// (a unit vector in G) to -z, as T_W_G.
Pose levelFrame(const Eigen::Vector3d& gravity_G);

// levelFrame() shifted along z so that the floor under the camera at T_G_C, whose cloud is
// `points_C`, lies at z = 0 (the median height of the points alignToFloor() puts on it). Fails
// as alignToFloor() does.
StatusOr<Pose> levelFrameOnFloor(std::span<const Eigen::Vector3f> points_C, const Pose& T_G_C,
                                 const Eigen::Vector3d& gravity_G,
                                 const FloorAlignmentOptions& options = {});

// T_W_G for a recording's ground truth, from its first posed cloud: none when G is level
// already (gravity_G unknown or -z); levelFrameOnFloor(), else (with a warning) levelFrame().
std::optional<Pose> levelGroundTruth(const std::optional<Eigen::Vector3d>& gravity_G,
                                     std::span<const Eigen::Vector3f> points_C, const Pose& T_G_C);

// Up in the camera frame from accelerometer samples taken at rest or in steady motion (their
// mean specific force points up), rotated by T_C_I; none without samples or with a mean
// force far from 1 g (the device was accelerating).
std::optional<Eigen::Vector3d> upFromAccelerometer(std::span<const sensors::ImuSample> imu,
                                                   const Pose& T_C_I);

}  // namespace flatland::odometry
