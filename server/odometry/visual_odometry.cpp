#include "odometry/visual_odometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <random>

#include "odometry/gravity_tilt_filter.h"
#include "odometry/rgbd_icp.h"

namespace flatland::odometry {
namespace {

constexpr double kForwardBackwardMaxPx = 1.0;
constexpr int kMinFeatureSpacingPx = 10;
constexpr int kRefineIterations = 6;
constexpr int kMinIcpPairs = 500;            // ICP-only tracking fails below this many dense pairs
constexpr size_t kKeyframeInlierMargin = 2;  // times min_inliers, to keep a keyframe

cv::Mat wrap(const GrayImage& image) {
  return cv::Mat(image.height(), image.width(), CV_8UC1, const_cast<uint8_t*>(image.data()));
}

// Depth at a sub-pixel location: the nearest pixel, NaN outside or without a measurement.
double depthAt(const DepthImage& depth, const cv::Point2f& p) {
  const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  if (!depth.contains(x, y)) return std::numeric_limits<double>::quiet_NaN();
  return depth.at(x, y);
}

// Rigid T with T * a_i ~ b_i (least squares, Umeyama without scale).
Pose absoluteOrientation(const std::vector<Eigen::Vector3d>& a,
                         const std::vector<Eigen::Vector3d>& b) {
  Eigen::Matrix3Xd A(3, a.size()), B(3, b.size());
  for (size_t i = 0; i < a.size(); ++i) A.col(i) = a[i], B.col(i) = b[i];
  const Eigen::Matrix4d T = Eigen::umeyama(A, B, false);
  return Pose(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), T.topRightCorner<3, 1>());
}

}  // namespace

struct VisualOdometry::Impl {
  Impl(const OdometryConfig& c, const sensors::PinholeCamera& k)
      : config(c), camera(k), icp(c, k), tilt(c.imu_tilt_window_s, c.imu_tilt_time_constant_s) {}

  OdometryConfig config;
  sensors::PinholeCamera camera;
  RgbdIcp icp;  // its source: the keyframe's depth
  GravityTiltFilter tilt;
  Pose T_W_C;
  Pose velocity;  // T_prev_cur of the last step
  bool has_keyframe = false;
  // The frame tracked against: its image pyramid (with derivatives), its features and their
  // 3D points in its camera frame K, and its pose. Buffers live across frames.
  std::vector<cv::Mat> pyramid_keyframe, pyramid_current;
  std::vector<cv::Point2f> points;        // features in the keyframe image
  std::vector<Eigen::Vector3d> points_K;  // their 3D points in the keyframe camera
  Pose T_W_K;
  Pose T_K_prev;        // the previous frame in the keyframe
  cv::Mat mask, taken;  // scratch of detect()
  std::mt19937 rng{17};

  Eigen::Vector2d project(const Eigen::Vector3d& p) const { return camera.project(p); }

  void detect(const cv::Mat& image, const DepthImage& depth) {
    const int wanted = config.max_features - static_cast<int>(points.size());
    if (wanted <= config.max_features / 4) return;
    mask.create(image.size(), CV_8UC1);
    mask.setTo(cv::Scalar(255));
    for (const auto& p : points) cv::circle(mask, p, kMinFeatureSpacingPx, cv::Scalar(0), -1);
    std::vector<cv::Point2f> fresh;
    if (config.detector == "gftt") {
      cv::goodFeaturesToTrack(image, fresh, wanted, 0.01, kMinFeatureSpacingPx, mask);
    } else {
      std::vector<cv::KeyPoint> keypoints;
      if (config.detector == "orb") {
        cv::ORB::create(wanted)->detect(image, keypoints, mask);
      } else {
        cv::FAST(image, keypoints, config.fast_threshold, true);
        keypoints.erase(std::remove_if(keypoints.begin(), keypoints.end(),
                                       [&](const cv::KeyPoint& k) {
                                         return mask.at<uint8_t>(cvRound(k.pt.y),
                                                                 cvRound(k.pt.x)) == 0;
                                       }),
                        keypoints.end());
        // Spread them: the strongest per 32 px bucket first.
        cv::KeyPointsFilter::retainBest(keypoints, wanted * 3);
      }
      std::sort(
          keypoints.begin(), keypoints.end(),
          [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response > b.response; });
      taken.create(image.size(), CV_8UC1);
      taken.setTo(cv::Scalar(0));
      for (const auto& k : keypoints) {
        if (static_cast<int>(fresh.size()) >= wanted) break;
        if (taken.at<uint8_t>(cvRound(k.pt.y), cvRound(k.pt.x))) continue;
        cv::circle(taken, k.pt, kMinFeatureSpacingPx, cv::Scalar(1), -1);
        fresh.push_back(k.pt);
      }
    }
    for (const auto& p : fresh) {
      const double z = depthAt(depth, p);
      if (!(z > 0)) continue;
      points.push_back(p);
      points_K.push_back(camera.backProject(p.x, p.y, z));
    }
  }
  // The current frame (pyramid_current, `depth`, pose T_W_C) becomes the keyframe, with
  // `points` / `points_K` already holding the tracks it keeps, topped up with new corners.
  void makeKeyframe(const cv::Mat& image, const DepthImage& depth) {
    detect(image, depth);
    std::swap(pyramid_keyframe, pyramid_current);
    if (config.icp_alpha < 1) icp.setSource(depth);
    T_W_K = T_W_C;
    T_K_prev = Pose();
    has_keyframe = true;
  }
};

VisualOdometry::VisualOdometry(const OdometryConfig& config, const sensors::PinholeCamera& camera)
    : impl_(std::make_unique<Impl>(config, camera)) {}

VisualOdometry::~VisualOdometry() = default;

void VisualOdometry::initialise(const Pose& T_W_C0) {
  impl_->T_W_C = T_W_C0;
  impl_->has_keyframe = false;
  impl_->points.clear();
  impl_->points_K.clear();
  impl_->velocity = Pose();
  impl_->tilt.reset();
}

VoResult VisualOdometry::track(const GrayImage& gray, const DepthImage& depth, double timestamp_s,
                               const std::vector<sensors::ImuSample>& imu,
                               const std::optional<Pose>& T_C_I) {
  Impl& s = *impl_;
  const cv::Mat current = wrap(gray);  // only used during this call
  const cv::Size window(s.config.klt_window_px, s.config.klt_window_px);
  // A copy (tryReuseInputImage false): the caller's image does not outlive this call.
  cv::buildOpticalFlowPyramid(current, s.pyramid_current, window, s.config.klt_pyramid_levels - 1,
                              /*withDerivatives=*/true, cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT,
                              /*tryReuseInputImage=*/false);
  VoResult result;
  if (!s.has_keyframe) {
    s.makeKeyframe(current, depth);
    result.T_W_C = s.T_W_C;
    result.visual_ok = true;
    return result;
  }

  // Track the keyframe's features into this frame from where the constant-velocity guess
  // puts them, and back again to reject unreliable tracks.
  const Pose T_cur_K_guess = (s.T_K_prev * s.velocity).inverse();
  std::vector<cv::Point2f> forward(s.points.size()), backward = s.points;
  for (size_t i = 0; i < s.points.size(); ++i) {
    const Eigen::Vector3d p = T_cur_K_guess * s.points_K[i];
    const Eigen::Vector2d u = p.z() > 0 ? s.project(p) : Eigen::Vector2d(-1, -1);
    const bool inside = u.x() >= 0 && u.y() >= 0 && u.x() < gray.width() && u.y() < gray.height();
    forward[i] =
        inside ? cv::Point2f(static_cast<float>(u.x()), static_cast<float>(u.y())) : s.points[i];
  }
  std::vector<uint8_t> ok_f, ok_b;
  std::vector<float> err;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01);
  if (!s.points.empty()) {
    cv::calcOpticalFlowPyrLK(s.pyramid_keyframe, s.pyramid_current, s.points, forward, ok_f, err,
                             window, s.config.klt_pyramid_levels - 1, criteria,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    cv::calcOpticalFlowPyrLK(s.pyramid_current, s.pyramid_keyframe, forward, backward, ok_b, err,
                             window, s.config.klt_pyramid_levels - 1, criteria,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
  }
  std::vector<Eigen::Vector3d> X_prev, Y_cur;  // 3D in the keyframe and current camera
  std::vector<Eigen::Vector2d> u_cur;
  std::vector<cv::Point2f> kept;
  std::vector<bool> has_depth;
  for (size_t i = 0; i < forward.size(); ++i) {
    if (!ok_f[i] || !ok_b[i] || cv::norm(backward[i] - s.points[i]) > kForwardBackwardMaxPx)
      continue;
    const cv::Point2f& p = forward[i];
    if (p.x < 0 || p.y < 0 || p.x >= gray.width() - 1 || p.y >= gray.height() - 1) continue;
    const double z = depthAt(depth, p);
    X_prev.push_back(s.points_K[i]);
    u_cur.emplace_back(p.x, p.y);
    Y_cur.push_back(z > 0 ? s.camera.backProject(p.x, p.y, z) : Eigen::Vector3d::Constant(NAN));
    kept.push_back(p);
  }
  result.tracked = static_cast<int>(X_prev.size());

  // RANSAC over three-point absolute-orientation hypotheses, scored by reprojection error.
  std::vector<size_t> with_depth;
  for (size_t i = 0; i < Y_cur.size(); ++i) {
    if (Y_cur[i].allFinite()) with_depth.push_back(i);
  }
  const double threshold2 = s.config.ransac_inlier_px * s.config.ransac_inlier_px;
  auto inliersOf = [&](const Pose& T_cur_prev) {
    std::vector<size_t> inliers;
    for (size_t i = 0; i < X_prev.size(); ++i) {
      const Eigen::Vector3d p = T_cur_prev * X_prev[i];
      if (p.z() <= 0) continue;
      if ((s.project(p) - u_cur[i]).squaredNorm() < threshold2) inliers.push_back(i);
    }
    return inliers;
  };
  Pose best;
  std::vector<size_t> best_inliers;
  if (with_depth.size() >= 3) {
    std::uniform_int_distribution<size_t> pick(0, with_depth.size() - 1);
    for (int it = 0; it < s.config.ransac_iterations; ++it) {
      const size_t a = with_depth[pick(s.rng)], b = with_depth[pick(s.rng)],
                   c = with_depth[pick(s.rng)];
      if (a == b || b == c || a == c) continue;
      const Pose hypothesis =
          absoluteOrientation({X_prev[a], X_prev[b], X_prev[c]}, {Y_cur[a], Y_cur[b], Y_cur[c]});
      auto inliers = inliersOf(hypothesis);
      if (inliers.size() > best_inliers.size()) {
        best = hypothesis;
        best_inliers = std::move(inliers);
      }
    }
  }

  // Gauss-Newton on reprojection error over the inliers (left perturbation).
  if (s.config.refine_nonlinear &&
      best_inliers.size() >= static_cast<size_t>(s.config.min_inliers)) {
    for (int iteration = 0; iteration < kRefineIterations; ++iteration) {
      Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      for (size_t i : best_inliers) {
        const Eigen::Vector3d p = best * X_prev[i];
        const double iz = 1.0 / p.z();
        const Eigen::Vector2d r = s.project(p) - u_cur[i];
        Eigen::Matrix<double, 2, 3> du_dp;
        du_dp << s.camera.fx * iz, 0, -s.camera.fx * p.x() * iz * iz, 0, s.camera.fy * iz,
            -s.camera.fy * p.y() * iz * iz;
        Eigen::Matrix<double, 3, 6> dp_dx;
        dp_dx.leftCols<3>() = Eigen::Matrix3d::Identity();
        dp_dx.rightCols<3>() << 0, p.z(), -p.y(), -p.z(), 0, p.x(), p.y(), -p.x(), 0;
        const Eigen::Matrix<double, 2, 6> J = du_dp * dp_dx;
        H += J.transpose() * J;
        g += J.transpose() * r;
      }
      const Eigen::Matrix<double, 6, 1> step = -H.ldlt().solve(g);
      if (!step.allFinite()) break;
      best = Pose::exp(step) * best;
      if (step.norm() < 1e-8) break;
    }
    best_inliers = inliersOf(best);
  }

  const size_t min_inliers = static_cast<size_t>(s.config.min_inliers);
  bool visual_ok = best_inliers.size() >= min_inliers;
  // RGBD-ICP: the feature inliers and dense point-to-plane pairs together (ICP alone when
  // alpha is 0, from the constant-velocity guess). With too few inliers for vision alone (a
  // close, smooth surface), the dense pairs and what inliers there are still track the frame.
  const double alpha = s.config.icp_alpha;
  if (alpha < 1 && s.icp.hasSource()) {
    FeatureMatches matches;
    for (size_t i : best_inliers) {
      if (alpha == 0) break;
      matches.previous_C.push_back(X_prev[i]);
      matches.current_px.push_back(u_cur[i]);
    }
    // From RANSAC's best hypothesis where it has inliers, else the constant-velocity guess.
    const IcpResult icp = s.icp.align(depth, matches, best_inliers.empty() ? T_cur_K_guess : best);
    result.icp_pairs = icp.dense_pairs;
    result.icp_rms_m = icp.dense_rms_m;
    best = icp.T_cur_prev;
    best_inliers = inliersOf(best);
    if (alpha == 0 || !visual_ok) visual_ok = icp.dense_pairs >= kMinIcpPairs;
  }

  Pose T_K_cur;
  if (visual_ok) {
    T_K_cur = best.inverse();
    result.visual_ok = true;
    double sum2 = 0;
    for (size_t i : best_inliers) sum2 += (s.project(best * X_prev[i]) - u_cur[i]).squaredNorm();
    result.rms_reprojection_px = best_inliers.empty() ? 0 : std::sqrt(sum2 / best_inliers.size());
  } else {
    result.failure = alpha == 0 ? "only " + std::to_string(result.icp_pairs) + " ICP pairs"
                                : "only " + std::to_string(best_inliers.size()) + " inliers of " +
                                      std::to_string(X_prev.size()) + " tracks";
    Pose T_prev_cur = s.velocity;  // constant velocity
    if (s.config.imu_fill_in && T_C_I && !imu.empty()) {
      // Rotation of the IMU from the previous frame to this one, turned into the camera.
      Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
      double t_prev =
          imu.front().timestamp_s - (imu.size() > 1 ? imu[1].timestamp_s - imu[0].timestamp_s : 0);
      for (const auto& sample : imu) {
        const Eigen::Vector3d angle = sample.gyro_rad_s * (sample.timestamp_s - t_prev);
        t_prev = sample.timestamp_s;
        if (angle.norm() > 0)
          q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angle.norm(), angle.normalized()));
      }
      const Eigen::Quaterniond q_C = T_C_I->rotation() * q * T_C_I->rotation().conjugate();
      T_prev_cur = Pose(q_C, s.velocity.translation());
      result.imu_fill_in = true;
    }
    T_K_cur = s.T_K_prev * T_prev_cur;
  }
  result.inliers = static_cast<int>(best_inliers.size());
  s.velocity = s.T_K_prev.inverse() * T_K_cur;
  s.T_K_prev = T_K_cur;
  s.T_W_C = s.T_W_K * T_K_cur;
  if (s.config.imu_tilt_time_constant_s > 0 && T_C_I) {
    const Eigen::Quaterniond correction = s.tilt.update(timestamp_s, s.T_W_C, imu, *T_C_I);
    // About the camera: the correction turns the keyframe (and so this frame) in place.
    s.T_W_C = Pose(correction * s.T_W_C.rotation(), s.T_W_C.translation());
    s.T_W_K = s.T_W_C * T_K_cur.inverse();
  }
  result.T_W_C = s.T_W_C;

  // The keyframe stays while enough of its features are inliers, and well more than tracking
  // needs (so that it is replaced before it fails); else this frame takes over, keeping the
  // inlier tracks (every track when vision failed) that have depth here.
  const double kept_fraction =
      s.points.empty() ? 0 : static_cast<double>(best_inliers.size()) / s.points.size();
  if (visual_ok && kept_fraction >= s.config.keyframe_min_inlier_fraction &&
      best_inliers.size() >= kKeyframeInlierMargin * min_inliers)
    return result;
  std::vector<bool> inlier(X_prev.size(), false);
  for (size_t i : best_inliers) inlier[i] = true;
  s.points.clear();
  s.points_K.clear();
  for (size_t i = 0; i < kept.size(); ++i) {
    if ((result.visual_ok ? inlier[i] : true) && Y_cur[i].allFinite()) {
      s.points.push_back(kept[i]);
      s.points_K.push_back(Y_cur[i]);
    }
  }
  s.makeKeyframe(current, depth);
  return result;
}

}  // namespace flatland::odometry
