#include "odometry/loop_closure.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>

#include "core/check.h"
#include "core/log.h"
#include "odometry/place_recognition.h"
#include "odometry/rgbd_icp.h"

namespace flatland::odometry {

struct KeyframeFeatures {
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points_C;  // NaN without depth
  cv::Mat descriptors;                    // one 32-byte ORB row per pixel
  std::vector<Eigen::Vector3d> cloud_C;   // downsampled, for RGBD-ICP
};

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kOrbFeatures = 1000;
constexpr double kRatioTest = 0.8;  // Lowe's ratio on the two nearest descriptors
constexpr double kPnpInlierPx = 2.0;
constexpr int kPnpIterations = 300;
constexpr double kLoopCloudVoxelM = 0.05;  // coarser than odometry's: kept for every keyframe
// A 10 m synthetic view has 17,000 such voxels (400 kB a keyframe); 4000 verify as well.
constexpr size_t kMaxLoopCloudPoints = 4000;
constexpr double kMaxViewAngleRad = M_PI / 3;  // pose candidates look roughly the same way
// Floors of the odometry deviations: even a keyframe that barely moved has some noise.
constexpr double kMinOdometrySigmaM = 0.002;
constexpr double kRotationSigmaPerRad = 0.02;
constexpr double kDriftGateSigmas = 3;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

struct LoopCloser::Impl {
  Impl(const LoopClosureConfig& c, const OdometryConfig& odometry, const sensors::PinholeCamera& k)
      : config(c), camera(k), icp(coarse(odometry), k), places(c.vocabulary_words) {}

  static OdometryConfig coarse(OdometryConfig odometry) {
    odometry.icp_downsample_m = kLoopCloudVoxelM;
    return odometry;
  }

  struct Stored {
    uint64_t id;
    Pose T_W_C_odometry;
    double path_m;  // odometry path length from the first keyframe
    std::shared_ptr<const KeyframeFeatures> features;
  };

  LoopClosureConfig config;
  sensors::PinholeCamera camera;
  cv::Ptr<cv::ORB> orb = cv::ORB::create(kOrbFeatures);
  RgbdIcp icp;  // scratch: its source is set per verification
  PlaceRecognizer places;
  std::vector<Stored> keyframes;
  cv::BFMatcher matcher{cv::NORM_HAMMING};
};

LoopCloser::LoopCloser(const LoopClosureConfig& config, const OdometryConfig& odometry,
                       const sensors::PinholeCamera& camera)
    : impl_(std::make_unique<Impl>(config, odometry, camera)) {}

LoopCloser::~LoopCloser() = default;

size_t LoopCloser::size() const { return impl_->keyframes.size(); }

uint64_t LoopCloser::keyframeId(size_t index) const { return impl_->keyframes[index].id; }

const Pose& LoopCloser::odometryPose(size_t index) const {
  return impl_->keyframes[index].T_W_C_odometry;
}

std::shared_ptr<const KeyframeFeatures> LoopCloser::extract(const GrayImage& gray,
                                                            const DepthImage& depth) {
  auto features = std::make_shared<KeyframeFeatures>();
  const cv::Mat image(gray.height(), gray.width(), CV_8UC1, const_cast<uint8_t*>(gray.data()));
  std::vector<cv::KeyPoint> keypoints;
  impl_->orb->detectAndCompute(image, cv::noArray(), keypoints, features->descriptors);
  for (const cv::KeyPoint& k : keypoints) {
    const int x = static_cast<int>(std::lround(k.pt.x)), y = static_cast<int>(std::lround(k.pt.y));
    const float z = depth.contains(x, y) ? depth.at(x, y) : NAN;
    features->pixels.emplace_back(k.pt.x, k.pt.y);
    features->points_C.push_back(z > 0 ? impl_->camera.backProject(k.pt.x, k.pt.y, z)
                                       : Eigen::Vector3d::Constant(NAN));
  }
  impl_->icp.setSource(depth);
  // Every keyframe's cloud is kept: an even sample of at most kMaxLoopCloudPoints voxels.
  const std::vector<Eigen::Vector3d>& cloud_C = impl_->icp.source();
  const size_t step =
      std::max<size_t>(1, (cloud_C.size() + kMaxLoopCloudPoints - 1) / kMaxLoopCloudPoints);
  features->cloud_C.reserve(cloud_C.size() / step + 1);
  for (size_t i = 0; i < cloud_C.size(); i += step) features->cloud_C.push_back(cloud_C[i]);
  return features;
}

LoopCheck LoopCloser::verify(size_t index, const KeyframeFeatures& current,
                             const DepthImage& depth) {
  const KeyframeFeatures& old = *impl_->keyframes[index].features;
  const int min_inliers = impl_->config.min_inliers;
  LoopCheck check;
  std::vector<cv::Point3f> old_points;
  std::vector<cv::Point2f> current_pixels;
  std::vector<Eigen::Vector3d> current_points;
  if (!old.descriptors.empty() && !current.descriptors.empty()) {
    std::vector<std::vector<cv::DMatch>> knn;
    impl_->matcher.knnMatch(current.descriptors, old.descriptors, knn, 2);
    for (const auto& m : knn) {
      if (m.size() < 2 || m[0].distance >= kRatioTest * m[1].distance) continue;
      const Eigen::Vector3d& X = old.points_C[m[0].trainIdx];
      if (!X.allFinite()) continue;
      old_points.emplace_back(X.x(), X.y(), X.z());
      const Eigen::Vector2d& u = current.pixels[m[0].queryIdx];
      current_pixels.emplace_back(u.x(), u.y());
      current_points.push_back(current.points_C[m[0].queryIdx]);
    }
  }
  check.matches = static_cast<int>(old_points.size());
  if (check.matches < min_inliers) {
    check.reason = "only " + std::to_string(check.matches) + " descriptor matches";
    return check;
  }
  const cv::Matx33d K(impl_->camera.fx, 0, impl_->camera.cx, 0, impl_->camera.fy, impl_->camera.cy,
                      0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const bool solved =
      cv::solvePnPRansac(old_points, current_pixels, K, cv::noArray(), rvec, tvec, false,
                         kPnpIterations, kPnpInlierPx, 0.99, inliers, cv::SOLVEPNP_AP3P);
  check.inliers = solved ? static_cast<int>(inliers.size()) : 0;
  if (check.inliers < min_inliers) {
    check.reason = "only " + std::to_string(check.inliers) + " PnP inliers of " +
                   std::to_string(check.matches) + " matches";
    return check;
  }
  cv::Matx33d R_cv;
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  cv::cv2eigen(cv::Mat(R_cv), R);
  Pose T_new_old(R, Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));

  // RGBD-ICP against the current depth, with the PnP inliers as the feature term.
  FeatureMatches features;
  for (int i : inliers) {
    const cv::Point3f& X = old_points[i];
    features.previous_C.emplace_back(X.x, X.y, X.z);
    features.current_px.emplace_back(current_pixels[i].x, current_pixels[i].y);
  }
  impl_->icp.setSource(old.cloud_C);
  T_new_old = impl_->icp.align(depth, features, T_new_old).T_cur_prev;

  double sum2 = 0;
  int with_depth = 0;
  for (size_t k = 0; k < inliers.size(); ++k) {
    const Eigen::Vector3d& Y = current_points[inliers[k]];
    if (!Y.allFinite()) continue;
    // Depth noise grows with the square of the range (stereo and Kinect alike): each distance
    // is scaled to what it would be at 1 m.
    const double range2 = std::max(1.0, Y.squaredNorm());
    sum2 += (T_new_old * features.previous_C[k] - Y).squaredNorm() / (range2 * range2);
    ++with_depth;
  }
  check.rms_m = with_depth > 0 ? std::sqrt(sum2 / with_depth) : INFINITY;
  if (with_depth < min_inliers || check.rms_m > impl_->config.max_inlier_rms_m) {
    check.reason = "inliers disagree in 3D: rms " + std::to_string(check.rms_m) + " m over " +
                   std::to_string(with_depth) + " with depth";
    return check;
  }
  check.accepted = true;
  check.T_old_new = T_new_old.inverse();
  return check;
}

std::vector<size_t> LoopCloser::candidates(size_t index) const {
  const auto& config = impl_->config;
  const size_t gap = static_cast<size_t>(config.min_keyframe_gap);
  if (index <= gap) return {};
  const size_t newest_allowed = index - 1 - gap;
  const Pose& current = graph_.pose(index);
  std::vector<std::pair<double, size_t>> near;
  for (size_t j = 0; j <= newest_allowed; ++j) {
    const Pose& other = graph_.pose(j);
    const double distance = (other.translation() - current.translation()).norm();
    const double view_angle = std::acos(
        std::clamp(other.rotationMatrix().col(2).dot(current.rotationMatrix().col(2)), -1.0, 1.0));
    if (distance <= config.candidate_radius_m && view_angle <= kMaxViewAngleRad)
      near.emplace_back(distance, j);
  }
  std::sort(near.begin(), near.end());
  const auto similar =
      impl_->places.query(index, newest_allowed, static_cast<size_t>(config.max_candidates));
  // Nearest by pose and most similar by appearance in turn, each keyframe once.
  std::vector<size_t> chosen;
  auto take = [&](size_t j) {
    if (chosen.size() < static_cast<size_t>(config.max_candidates) &&
        std::find(chosen.begin(), chosen.end(), j) == chosen.end())
      chosen.push_back(j);
  };
  for (size_t k = 0; k < std::max(near.size(), similar.size()); ++k) {
    if (k < near.size()) take(near[k].second);
    if (k < similar.size()) take(similar[k].place);
  }
  return chosen;
}

std::vector<LoopClosure> LoopCloser::addKeyframe(uint64_t id, const Pose& T_W_C_odometry,
                                                 const GrayImage& gray, const DepthImage& depth) {
  const Clock::time_point start = Clock::now();
  Impl& s = *impl_;
  auto features = extract(gray, depth);
  double path_m = 0;
  if (s.keyframes.empty()) {
    graph_.addNode(T_W_C_odometry);
  } else {
    const Impl::Stored& previous = s.keyframes.back();
    const Pose T_prev_cur = previous.T_W_C_odometry.inverse() * T_W_C_odometry;
    path_m = previous.path_m + T_prev_cur.translation().norm();
    const size_t node = graph_.addNode(graph_.pose(graph_.size() - 1) * T_prev_cur);
    const double sigma_m =
        kMinOdometrySigmaM + s.config.odometry_drift_fraction * T_prev_cur.translation().norm();
    const Status added =
        graph_.addEdge({node - 1, node, T_prev_cur, sigma_m,
                        sigma_m + kRotationSigmaPerRad * T_prev_cur.angle(), false});
    FLATLAND_CHECK(added.ok(), added.message());
  }
  std::vector<OrbDescriptor> descriptors(static_cast<size_t>(features->descriptors.rows));
  for (size_t r = 0; r < descriptors.size(); ++r)
    std::memcpy(descriptors[r].data(), features->descriptors.ptr(static_cast<int>(r)), 32);
  s.places.add(std::move(descriptors));
  s.keyframes.push_back({id, T_W_C_odometry, path_m, features});
  ++stats_.keyframes;

  const size_t index = s.keyframes.size() - 1;
  std::vector<LoopClosure> closures;
  for (size_t j : candidates(index)) {
    ++stats_.candidates;
    LoopCheck check = verify(j, *features, depth);
    if (!check.accepted) {
      log::debug("loop candidate {} for keyframe {} refused: {}", s.keyframes[j].id, id,
                 check.reason);
      ++stats_.rejected_by_verification;
      continue;
    }
    // Perceptual aliasing (repeated texture, look-alike walls) passes verification: a closure
    // must also agree with the graph in position within the drift the odometry can have built up
    // since.
    const double sigma = s.config.loop_sigma_m;
    const Pose predicted = graph_.pose(j).inverse() * graph_.pose(index);
    const double drift_m =
        kDriftGateSigmas *
        (s.config.odometry_drift_fraction * (path_m - s.keyframes[j].path_m) + sigma);
    if ((predicted.translation() - check.T_old_new.translation()).norm() > drift_m) {
      log::debug(
          "loop candidate {} for keyframe {} refused: {:.3f} m from the graph, drift "
          "bound {:.3f} m",
          s.keyframes[j].id, id, (predicted.translation() - check.T_old_new.translation()).norm(),
          drift_m);
      ++stats_.rejected_by_consistency;
      continue;
    }
    const Status added = graph_.addEdge({j, index, check.T_old_new, sigma, sigma, true});
    FLATLAND_CHECK(added.ok(), added.message());
    closures.push_back({id, s.keyframes[j].id, std::move(check)});
  }
  stats_.check_ms_total += msSince(start);
  if (closures.empty()) return closures;

  PoseGraphOptions options;
  options.huber_scale = s.config.huber_scale;
  const auto summary = graph_.optimize(options);
  ++stats_.optimisations;
  if (!summary.ok()) return {};  // the graph keeps its poses; the edges stay for the next solve
  stats_.optimise_ms_total += summary->solve_ms;
  for (const PoseGraphEdge& rejected : summary->rejected_loops) {
    ++stats_.rejected_by_consistency;
    std::erase_if(closures, [&](const LoopClosure& c) {
      return rejected.to == index && s.keyframes[rejected.from].id == c.matched_id;
    });
  }
  stats_.closures = static_cast<int>(std::count_if(graph_.edges().begin(), graph_.edges().end(),
                                                   [](const PoseGraphEdge& e) { return e.loop; }));
  return closures;
}

}  // namespace flatland::odometry
