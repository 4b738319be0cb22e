// Loop closure for keyframes (Henry et al. 2010 section III-C; Leaving Flatland leaves it to
// future work): every keyframe's ORB features with their 3D points and a coarse cloud go into a
// keyframe database; loop candidates are older keyframes near the current pose estimate and the
// most similar by appearance (PlaceRecognizer); a candidate is verified by PnP RANSAC on the
// descriptor matches, refined by RGBD-ICP against the current depth, and accepted when enough
// inliers agree in 3D. Accepted closures become loop edges of a pose graph over all keyframes
// (odometry edges between consecutive ones), optimised with Ceres; edges the optimised graph
// disagrees with are removed again (PoseGraph's consistency check). Runs on its own thread,
// beside the mapper.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/pose.h"
#include "odometry/odometry_config.h"
#include "odometry/pose_graph.h"
#include "sensors/camera.h"

namespace flatland::odometry {

// What one keyframe contributes to loop detection, in its camera frame C.
struct KeyframeFeatures;

// The outcome of verifying that two keyframes see the same place.
struct LoopCheck {
  bool accepted = false;
  std::string reason;  // why it was refused, empty when accepted
  int matches = 0;     // descriptor matches
  int inliers = 0;     // PnP RANSAC inliers
  double rms_m = 0;    // 3D distance of the inliers after RGBD-ICP, scaled to 1 m range
  Pose T_old_new;      // the measured relative pose
};

struct LoopClosure {
  uint64_t keyframe_id = 0, matched_id = 0;
  LoopCheck check;
};

struct LoopClosureStats {
  int keyframes = 0;
  int candidates = 0;  // verified
  int rejected_by_verification = 0;
  int rejected_by_consistency = 0;  // verified, then removed by the pose graph
  int closures = 0;                 // loop edges kept
  int optimisations = 0;
  double check_ms_total = 0;     // candidate search and verification
  double optimise_ms_total = 0;  // pose graph solves
};

// A frame's pose once the keyframe it follows has moved: the odometry's motion since that
// keyframe applied to its optimised pose, T_W_C = T_W_K' T_W_K^-1 T_W_C (odometry).
inline Pose followKeyframe(const Pose& T_W_K_optimised, const Pose& T_W_K_odometry,
                           const Pose& T_W_C_odometry) {
  return T_W_K_optimised * T_W_K_odometry.inverse() * T_W_C_odometry;
}

class LoopCloser {
 public:
  LoopCloser(const LoopClosureConfig& config, const OdometryConfig& odometry,
             const sensors::PinholeCamera& camera);
  ~LoopCloser();

  // Adds a keyframe with its odometry pose T_W_C (uncorrected), looks for loops to older
  // keyframes, and re-optimises the graph when one closes. Returns the loops kept.
  std::vector<LoopClosure> addKeyframe(uint64_t id, const Pose& T_W_C_odometry,
                                       const GrayImage& gray, const DepthImage& depth);

  // The ORB features of an image with their 3D points (NaN without depth) and a coarse cloud.
  // Not const, as verify(): both use the closer's scratch buffers (one thread at a time).
  std::shared_ptr<const KeyframeFeatures> extract(const GrayImage& gray, const DepthImage& depth);
  // Verifies that `current` (with its depth) sees the place of the keyframe at `index`.
  LoopCheck verify(size_t index, const KeyframeFeatures& current, const DepthImage& depth);

  size_t size() const;
  uint64_t keyframeId(size_t index) const;
  // The optimised T_W_C of the keyframe at `index` (order of addKeyframe), and the odometry's.
  const Pose& pose(size_t index) const { return graph_.pose(index); }
  const Pose& odometryPose(size_t index) const;
  const LoopClosureStats& stats() const { return stats_; }

 private:
  std::vector<size_t> candidates(size_t index) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
  PoseGraph graph_;
  LoopClosureStats stats_;
};

}  // namespace flatland::odometry
