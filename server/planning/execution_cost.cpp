#include "planning/execution_cost.h"

#include <Eigen/Dense>
#include <cmath>

namespace flatland::planning {
namespace {

constexpr double kMaxMissingShare = 0.5;
constexpr double kMaxStairSlopeDeg = 40;  // climbing: 0.17 m rise over 0.30 m run is 29.5 deg

}  // namespace

ExecutionCost::ExecutionCost(const TerrainGrid& grid, const RobotProfile& robot,
                             std::vector<double> weights)
    : grid_(grid), robot_(robot), weights_(std::move(weights)) {}

std::optional<FootprintCost> ExecutionCost::evaluate(const Eigen::Vector2d& xy, double theta,
                                                     double base_z_m,
                                                     const GaitProfile& gait) const {
  const double step = grid_.resolution();
  const Eigen::Vector2d forward(std::cos(theta), std::sin(theta)), left(-forward.y(), forward.x());
  const int nu = std::max(1, static_cast<int>(std::round(robot_.length_m / step)));
  const int nv = std::max(1, static_cast<int>(std::round(robot_.width_m / step)));
  // Climbing gaits take terrain up to a stair rise above the base; walking gaits a step.
  const bool climbing = gait.gait() == Gait::kStairClimb || gait.gait() == Gait::kObstacleClimb;
  const double reach = climbing ? robot_.max_stair_rise_m : robot_.max_step_m;
  const double low = base_z_m + reach, high = base_z_m + robot_.height_m;

  // Normal equations of z = a u + b v + c over the support samples, in the robot's frame.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  int found = 0, total = 0;
  struct Sample {
    double u, v, z;
  };
  // Scratch kept per thread: the planners call this for every footprint pose they try.
  thread_local std::vector<Sample> samples;
  samples.clear();
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const double u = (i + 0.5) * step - 0.5 * nu * step, v = (j + 0.5) * step - 0.5 * nv * step;
      const auto cell = grid_.cellAt(xy + u * forward + v * left);
      ++total;
      if (!cell) continue;
      for (const ColumnObstacle& o : grid_.obstacles(cell->ix, cell->iy)) {
        if (o.top_m > low && o.bottom_m < high) return std::nullopt;  // a wall in the way
      }
      const auto column = grid_.column(cell->ix, cell->iy);
      const ColumnSurface* support = nullptr;
      for (const ColumnSurface& s : column) {
        if (s.z_m > low && s.z_m < high) return std::nullopt;  // terrain too high to take
        if (std::abs(s.z_m - base_z_m) <= reach &&
            (!support || std::abs(s.z_m - base_z_m) < std::abs(support->z_m - base_z_m)))
          support = &s;
      }
      // (Overhangs lower than the robot are surfaces in (low, high) above, caught here too.)
      if (!support) continue;
      samples.push_back({u, v, support->z_m});
      ++found;
      const Eigen::Vector3d x(u, v, 1);
      A += x * x.transpose();
      rhs += x * support->z_m;
      const Eigen::Vector3d n_W = support->normal_W.cast<double>();
      const Eigen::Vector3d n_R(n_W.head<2>().dot(forward), n_W.head<2>().dot(left), n_W.z());
      normal_sum += n_R;
    }
  }
  const double missing = 1.0 - static_cast<double>(found) / total;
  if (missing > kMaxMissingShare || found < 3) return std::nullopt;
  const Eigen::Vector3d plane = A.ldlt().solve(rhs);
  if (!plane.allFinite()) return std::nullopt;
  const double tilt = std::atan(plane.x()), roll = std::atan(plane.y());
  const double slope_deg = std::atan(plane.head<2>().norm()) * 180 / M_PI;
  if (slope_deg > (climbing ? kMaxStairSlopeDeg : robot_.max_slope_deg)) return std::nullopt;

  double sum2 = 0, max_deviation = 0;
  for (const Sample& s : samples) {
    const double r = s.z - (plane.x() * s.u + plane.y() * s.v + plane.z());
    sum2 += r * r;
    max_deviation = std::max(max_deviation, std::abs(r));
  }
  const double scale = std::max(robot_.max_step_m, 1e-3);
  FootprintCost cost;
  cost.features = {std::abs(tilt) + std::abs(roll),
                   sum2 / found / (scale * scale),
                   max_deviation / scale,
                   std::abs(std::atan2(normal_sum.x(), normal_sum.z())) +
                       std::abs(std::atan2(normal_sum.y(), normal_sum.z())),
                   1.0 - normal_sum.norm() / found,
                   missing,
                   gait.cost_per_m};
  for (int k = 0; k < kCostFeatureCount; ++k) cost.weighted += weights_[k] * cost.features[k];
  return cost;
}

}  // namespace flatland::planning
