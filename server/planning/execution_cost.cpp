#include "planning/execution_cost.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace flatland::planning {
namespace {

struct Sample {
  double u, v, z;  // in the robot's frame
};
// A walking body's centre keeps this far from a drop of more than a step: on a flight the
// robot's pose and the map drift apart by up to about this much.
constexpr double kLedgeClearanceM = 0.10;
constexpr double kMaxStairSlopeDeg = 40;  // climbing: 0.17 m rise over 0.30 m run is 29.5 deg
constexpr int kFloorShift = 1 << 16;      // cells: far more than a footprint spans

}  // namespace

ExecutionCost::ExecutionCost(const TerrainGrid& grid, const RobotProfile& robot,
                             std::vector<double> weights)
    : grid_(grid), robot_(robot), weights_(std::move(weights)) {}

bool climbs(const GaitProfile& gait) {
  return gait.gait() == Gait::kStairClimb || gait.gait() == Gait::kObstacleClimb;
}

std::optional<FootprintCost> ExecutionCost::evaluate(const Eigen::Vector2d& xy, double theta,
                                                     double base_z_m,
                                                     const GaitProfile& gait) const {
  const auto terrain = evaluateTerrain(xy, theta, base_z_m, climbs(gait));
  if (!terrain) return std::nullopt;
  return withGait(*terrain, gait);
}

FootprintCost ExecutionCost::withGait(FootprintCost terrain, const GaitProfile& gait) const {
  terrain.features[6] = gait.cost_per_m;
  terrain.weighted += weights_[6] * gait.cost_per_m;
  return terrain;
}

std::optional<FootprintCost> ExecutionCost::evaluateTerrain(const Eigen::Vector2d& xy, double theta,
                                                            double base_z_m, bool climbing) const {
  const Eigen::Vector2d g = grid_.toGrid(xy);
  // Far off the grid, or not finite: no terrain under the footprint (and no cell index).
  if (!(g.cwiseAbs().maxCoeff() < 1e9)) return std::nullopt;
  const Eigen::Vector2d cell_g = g.array().floor();
  const GridCell cell{static_cast<int>(cell_g.x()), static_cast<int>(cell_g.y())};
  // Kept per thread: the sampling planners ask for a new pose every call.
  thread_local Footprint f;
  fillFootprint(theta, g - cell_g, climbing, f);
  return evaluateTerrain(cell, f, base_z_m, climbing);
}

Footprint ExecutionCost::footprint(double theta, const Eigen::Vector2d& offset_g,
                                   bool climbing) const {
  Footprint f;
  fillFootprint(theta, offset_g, climbing, f);
  return f;
}

void ExecutionCost::fillFootprint(double theta, const Eigen::Vector2d& offset_g, bool climbing,
                                  Footprint& f) const {
  const double step = grid_.resolution();
  // Climbing takes the footprint as it is: on 0.30 m treads a 0.55 m robot spans two already,
  // and a margin would stand it on the riser two steps up.
  f.samples.clear();
  f.forward = Eigen::Vector2d(std::cos(theta), std::sin(theta));
  f.left = Eigen::Vector2d(-f.forward.y(), f.forward.x());
  const double margin_m = climbing ? 0 : 2 * robot_.footprint_margin_m;
  const int nu = std::max(1, static_cast<int>(std::round((robot_.length_m + margin_m) / step)));
  const int nv = std::max(1, static_cast<int>(std::round((robot_.width_m + margin_m) / step)));
  // Samples one grid cell apart along the robot's axes: in grid units, `forward` and `left`.
  for (int i = 0; i < nu; ++i) {
    const double ui = i + 0.5 - 0.5 * nu;
    for (int j = 0; j < nv; ++j) {
      const double vj = j + 0.5 - 0.5 * nv;
      const Eigen::Vector2d at_g = offset_g + ui * f.forward + vj * f.left;
      // Floor by truncation after a shift: the sampling planners make a footprint for every
      // pose they check, and std::floor is a library call on the baseline x86-64 target.
      const int dx = static_cast<int>(at_g.x() + kFloorShift) - kFloorShift,
                dy = static_cast<int>(at_g.y() + kFloorShift) - kFloorShift;
      f.samples.push_back({dx, dy, ui * step, vj * step});
    }
  }
}

std::optional<FootprintCost> ExecutionCost::evaluateTerrain(const GridCell& cell,
                                                            const Footprint& footprint,
                                                            double base_z_m, bool climbing,
                                                            double max_missing_share) const {
  // Climbing gaits take terrain up to a stair rise above the base; walking gaits a step.
  const double reach = climbing ? robot_.max_stair_rise_m : robot_.max_step_m;
  const Eigen::Vector2d &forward = footprint.forward, &left = footprint.left;

  // Normal equations of z = a u + b v + c over the support samples, in the robot's frame.
  double su = 0, sv = 0, suu = 0, suv = 0, svv = 0, sz = 0, suz = 0, svz = 0;
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  int found = 0;
  const int total = static_cast<int>(footprint.samples.size());
  // Scratch kept per thread: the planners call this for every footprint pose they try.
  thread_local std::vector<Sample> samples;
  samples.clear();
  // Whether some sample has terrain only far below, and whether one near the centre has none
  // to stand on.
  bool footprint_drops = false, centre_unsupported = false;
  for (const Footprint::Sample& at : footprint.samples) {
    const int ix = cell.ix + at.dx, iy = cell.iy + at.dy;
    // Climbing, the body pitches with the flight (up or down it, so a footprint costs the same
    // both ways): its ends reach up to one more rise (as the simulated body does).
    const double reach_here =
        climbing ? reach * (1 + std::min(std::abs(at.u_m) / (0.5 * robot_.length_m), 1.0)) : reach;
    const double low = base_z_m + reach_here, high = low - reach + robot_.height_m;
    for (const ColumnObstacle& o : grid_.obstacles(ix, iy)) {
      if (o.top_m > low && o.bottom_m < high) return std::nullopt;  // a wall in the way
    }
    const ColumnSurface* support = nullptr;
    bool drop = false;  // terrain here, all of it more than the reach below the base
    for (const ColumnSurface& s : grid_.column(ix, iy)) {
      if (s.z_m > low && s.z_m < high) return std::nullopt;  // terrain too high to take
      if (s.z_m - base_z_m <= reach_here && base_z_m - s.z_m <= reach &&
          (!support || std::abs(s.z_m - base_z_m) < std::abs(support->z_m - base_z_m)))
        support = &s;
      drop |= base_z_m - s.z_m > reach;
    }
    // (Overhangs lower than the robot are surfaces in (low, high) above, caught here too.)
    if (!support) {
      footprint_drops |= drop;
      centre_unsupported |=
          std::abs(at.u_m) <= kLedgeClearanceM && std::abs(at.v_m) <= kLedgeClearanceM;
      continue;
    }
    const double u = at.u_m, v = at.v_m, z = support->z_m;
    samples.push_back({u, v, z});
    ++found;
    su += u, sv += v, suu += u * u, suv += u * v, svv += v * v;
    sz += z, suz += u * z, svz += v * z;
    const Eigen::Vector3f& n_W = support->normal_W;
    normal_sum += Eigen::Vector3d(n_W.x() * forward.x() + n_W.y() * forward.y(),
                                  n_W.x() * left.x() + n_W.y() * left.y(), n_W.z());
  }
  // A walking body's weight is over its centre: with the pose and the map apart as they drift
  // on a flight, a ledge that near it would be under it. Near a drop, a cell there the map has
  // no terrain for is taken for the ledge (a riser's edge is seen late, or not at all).
  if (!climbing && footprint_drops && centre_unsupported) return std::nullopt;
  const double missing = 1.0 - static_cast<double>(found) / total;
  if (missing > max_missing_share || found < 3) return std::nullopt;
  Eigen::Matrix3d A;
  A << suu, suv, su, suv, svv, sv, su, sv, found;
  const Eigen::Vector3d plane = A.ldlt().solve(Eigen::Vector3d(suz, svz, sz));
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
                   0};
  for (int k = 0; k < kCostFeatureCount; ++k) cost.weighted += weights_[k] * cost.features[k];
  return cost;
}

}  // namespace flatland::planning
