#include "odometry/rgbd_icp.h"

#include <algorithm>
#include <cmath>

namespace flatland::odometry {
namespace {

constexpr int kSourcePixelStride = 2;  // before voxel downsampling
constexpr int kNormalOffsetPx = 10;    // neighbours for the target normal
// A neighbour whose depth differs by more than this fraction marks a depth boundary.
constexpr double kBoundaryDepthJump = 0.05;
// Floors of the normalising RMS values, so that noise-free data does not divide by zero.
constexpr double kMinFeatureRmsPx = 0.1;
constexpr double kMinDenseRmsM = 0.001;

using Jacobian = Eigen::Matrix<double, 3, 6>;

// d(exp(xi) q)/d(xi) at xi = 0 for the twist [rho; phi].
Jacobian pointJacobian(const Eigen::Vector3d& q) {
  Jacobian J;
  J.leftCols<3>() = Eigen::Matrix3d::Identity();
  J.rightCols<3>() << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;
  return J;
}

}  // namespace

RgbdIcp::RgbdIcp(const OdometryConfig& config, const sensors::PinholeCamera& camera)
    : config_(config), camera_(camera) {}

void RgbdIcp::setSource(const DepthImage& depth) {
  // An open-addressing set of voxel keys, its room kept across frames: an std::unordered_set
  // allocating a node per voxel took half the time of the alignment.
  constexpr size_t kMaxVoxels = size_t{1} << 15;  // > 1.5 x the voxels of a VGA frame
  voxels_.clear(kMaxVoxels);
  source_C_.clear();
  const double inverse_voxel = 1.0 / config_.icp_downsample_m;
  for (int y = 0; y < depth.height(); y += kSourcePixelStride) {
    for (int x = 0; x < depth.width(); x += kSourcePixelStride) {
      const float z = depth.at(x, y);
      if (!(z > 0)) continue;
      const Eigen::Vector3d p = camera_.backProject(x, y, z);
      const Eigen::Vector3d v = (p * inverse_voxel).array().floor();
      // 21 bits per axis: +-10 km at 1 cm voxels.
      const uint64_t key = (static_cast<uint64_t>(static_cast<int64_t>(v.x()) & 0x1FFFFF) << 42) |
                           (static_cast<uint64_t>(static_cast<int64_t>(v.y()) & 0x1FFFFF) << 21) |
                           (static_cast<uint64_t>(static_cast<int64_t>(v.z()) & 0x1FFFFF));
      if (source_C_.size() < kMaxVoxels && voxels_.insert(key, 0).second) source_C_.push_back(p);
    }
  }
}

IcpResult RgbdIcp::align(const DepthImage& depth, const FeatureMatches& features, Pose T_cur_prev) {
  const double alpha = config_.icp_alpha;
  // The surface point and normal seen at a pixel, or false on a depth boundary or hole.
  auto surfaceAt = [&](int x, int y, Eigen::Vector3d& point, Eigen::Vector3d& normal) {
    const int k = kNormalOffsetPx;
    if (x < k || y < k || x >= depth.width() - k || y >= depth.height() - k) return false;
    const float z = depth.at(x, y);
    if (!(z > 0)) return false;
    const float neighbours[4] = {depth.at(x - k, y), depth.at(x + k, y), depth.at(x, y - k),
                                 depth.at(x, y + k)};
    for (float n : neighbours) {
      if (!(n > 0)) return false;
      if (config_.icp_reject_boundary && std::abs(n - z) > kBoundaryDepthJump * z) return false;
    }
    point = camera_.backProject(x, y, z);
    const Eigen::Vector3d dx =
        camera_.backProject(x + k, y, neighbours[1]) - camera_.backProject(x - k, y, neighbours[0]);
    const Eigen::Vector3d dy =
        camera_.backProject(x, y + k, neighbours[3]) - camera_.backProject(x, y - k, neighbours[2]);
    normal = dx.cross(dy);
    const double length = normal.norm();
    if (!(length > 0)) return false;
    normal /= length;
    return true;
  };

  std::vector<Pair>& pairs = pairs_;
  IcpResult result;
  double dense_scale2 = 1, feature_scale2 = 1;  // squared RMS of each term at the guess
  const double max_distance2 = config_.icp_max_correspondence_m * config_.icp_max_correspondence_m;
  for (int iteration = 0; iteration < config_.icp_iterations; ++iteration) {
    pairs.clear();
    if (alpha < 1) {
      for (const auto& s : source_C_) {
        const Eigen::Vector3d q = T_cur_prev * s;
        if (q.z() <= 0) continue;
        const Eigen::Vector2d uv = camera_.project(q);
        Pair pair;
        if (!surfaceAt(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())),
                       pair.p, pair.n)) {
          continue;
        }
        if ((q - pair.p).squaredNorm() > max_distance2) continue;
        pair.q = q;
        pair.residual = std::abs(pair.n.dot(q - pair.p));
        pairs.push_back(pair);
      }
      // Trim the worst fraction of the dense pairs.
      const size_t keep = static_cast<size_t>(
          std::ceil(static_cast<double>(pairs.size()) * (1 - config_.icp_outlier_fraction)));
      if (keep < pairs.size()) {
        std::nth_element(pairs.begin(), pairs.begin() + keep, pairs.end(),
                         [](const Pair& a, const Pair& b) { return a.residual < b.residual; });
        pairs.resize(keep);
      }
    }
    const size_t n_features = features.previous_C.size();
    if (pairs.empty() && n_features == 0) break;

    Eigen::Matrix<double, 6, 6> H_dense = Eigen::Matrix<double, 6, 6>::Zero(), H_feature = H_dense;
    Eigen::Matrix<double, 6, 1> g_dense = Eigen::Matrix<double, 6, 1>::Zero(), g_feature = g_dense;
    double dense_sum2 = 0, feature_sum2 = 0;
    for (const Pair& pair : pairs) {
      const Eigen::Matrix<double, 1, 6> J = pair.n.transpose() * pointJacobian(pair.q);
      const double r = pair.n.dot(pair.q - pair.p);
      H_dense += J.transpose() * J;
      g_dense += J.transpose() * r;
      dense_sum2 += r * r;
    }
    for (size_t i = 0; i < n_features; ++i) {
      const Eigen::Vector3d q = T_cur_prev * features.previous_C[i];
      if (q.z() <= 0) continue;
      const double iz = 1.0 / q.z();
      Eigen::Matrix<double, 2, 3> du_dq;
      du_dq << camera_.fx * iz, 0, -camera_.fx * q.x() * iz * iz, 0, camera_.fy * iz,
          -camera_.fy * q.y() * iz * iz;
      const Eigen::Matrix<double, 2, 6> J = du_dq * pointJacobian(q);
      const Eigen::Vector2d r = camera_.project(q) - features.current_px[i];
      H_feature += J.transpose() * J;
      g_feature += J.transpose() * r;
      feature_sum2 += r.squaredNorm();
    }
    result.dense_pairs = static_cast<int>(pairs.size());
    result.dense_rms_m = pairs.empty() ? 0 : std::sqrt(dense_sum2 / pairs.size());
    if (iteration == 0) {
      dense_scale2 =
          std::max(dense_sum2 / std::max<size_t>(pairs.size(), 1), kMinDenseRmsM * kMinDenseRmsM);
      feature_scale2 = std::max(feature_sum2 / std::max<size_t>(n_features, 1),
                                kMinFeatureRmsPx * kMinFeatureRmsPx);
    }
    // With one term empty the other carries the whole weight.
    const double w_dense =
        pairs.empty() ? 0 : (n_features == 0 ? 1 : 1 - alpha) / (pairs.size() * dense_scale2);
    const double w_feature =
        n_features == 0 ? 0 : (pairs.empty() ? 1 : alpha) / (n_features * feature_scale2);
    const Eigen::Matrix<double, 6, 6> H = w_dense * H_dense + w_feature * H_feature;
    const Eigen::Matrix<double, 6, 1> g = w_dense * g_dense + w_feature * g_feature;
    const Eigen::Matrix<double, 6, 1> step = -H.ldlt().solve(g);
    if (!step.allFinite()) break;
    T_cur_prev = Pose::exp(step) * T_cur_prev;
    if (step.norm() < 1e-7) break;
  }
  result.T_cur_prev = T_cur_prev;
  return result;
}

}  // namespace flatland::odometry
