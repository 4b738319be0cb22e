// Trajectory accuracy with the TUM RGB-D benchmark's definitions (Sturm et al. 2012):
// association by timestamp, rigid (or similarity) alignment, absolute trajectory error (ATE)
// and relative pose error (RPE). Reads TUM, KITTI, EuRoC csv and 7-Scenes pose folders.
#pragma once

#include <string>
#include <vector>

#include "core/pose.h"
#include "core/status.h"

namespace flatland::odometry {

struct TimedPose {
  double timestamp_s;
  Pose pose;  // T_W_C (or the body) in the trajectory's own world frame
};
using Trajectory = std::vector<TimedPose>;

// Reads `path`, detecting the format: a folder of frame-N.pose.txt (7-Scenes, 30 Hz), a .csv
// file (EuRoC: timestamp_ns, p, q_wxyz), lines of 12 numbers (KITTI 3x4; timestamp = line
// index, or from `times_path` when given) or of 8 numbers (TUM). Errors name file and line;
// timestamps must not decrease.
StatusOr<Trajectory> readTrajectory(const std::string& path, const std::string& times_path = {});

// Pairs (estimate index, ground-truth index): every pose of the shorter trajectory with the
// nearest-in-time pose of the longer one, at most `max_dt_s` apart (evo's association; for
// trajectories without duplicates it equals TUM associate.py's).
std::vector<std::pair<size_t, size_t>> associate(const Trajectory& estimate,
                                                 const Trajectory& ground_truth, double max_dt_s);

enum class Alignment { kNone, kSe3, kSim3 };
StatusOr<Alignment> parseAlignment(const std::string& name);  // none | se3 | sim3

struct AteResult {
  size_t pairs = 0;
  double rmse_m = 0, mean_m = 0, median_m = 0, max_m = 0;
  double scale = 1;  // sim3 only
  Pose T_gt_est;     // the alignment applied to the estimate
};
// Fails when fewer than 3 pairs associate (alignment is undetermined).
StatusOr<AteResult> computeAte(const Trajectory& estimate, const Trajectory& ground_truth,
                               double max_dt_s, Alignment alignment);

struct RpeResult {
  size_t pairs = 0;
  double translation_rmse_m = 0, translation_mean_m = 0, translation_median_m = 0;
  double rotation_rmse_deg = 0, rotation_mean_deg = 0;
};
// Relative error over a fixed offset: `delta` seconds (delta_in_frames false) or frames.
StatusOr<RpeResult> computeRpe(const Trajectory& estimate, const Trajectory& ground_truth,
                               double max_dt_s, double delta, bool delta_in_frames);

}  // namespace flatland::odometry
