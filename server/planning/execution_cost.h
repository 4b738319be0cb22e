// The execution cost of JFR 2009 section 6.3: how hard it is for the robot to stand at a pose,
// from the terrain under its footprint. Seven features, in the paper's order:
//   0 roll + tilt of the plane fitted under the footprint (rad, in the robot's frame)
//   1 mean squared deviation of the terrain from that plane (in units of max_step_m squared)
//   2 maximum deviation from it (in units of max_step_m)
//   3 |pitch| + |roll| of the mean surface normal (rad, robot frame)
//   4 normal spread (1 - length of the mean unit normal)
//   5 projected-area ratio of missing data (share of the footprint with no surface)
//   6 the gait's constant (its cost per metre)
// The cost of moving a distance d is d * sum_k w_k f_k (weights: planning.cost_weights).
#pragma once

#include <optional>
#include <vector>

#include "planning/plan.h"
#include "planning/terrain.h"

namespace flatland::planning {

struct FootprintCost {
  CostFeatures features{};
  double weighted = 0;  // sum_k w_k f_k, per metre
};

// Stair and obstacle climbing: they take terrain up to a stair rise above their base.
bool climbs(const GaitProfile& gait);

// The grid cells under the footprint at one heading, one sample per cell along the robot's
// axes, relative to the cell its centre is in; a search makes one per heading bin.
struct Footprint {
  struct Sample {
    int dx, dy;       // cells from the centre's cell
    double u_m, v_m;  // in the robot's frame
  };
  Eigen::Vector2d forward = Eigen::Vector2d::UnitX(), left = Eigen::Vector2d::UnitY();
  std::vector<Sample> samples;
};

class ExecutionCost {
 public:
  ExecutionCost(const TerrainGrid& grid, const RobotProfile& robot, std::vector<double> weights);

  // The robot standing at `xy` with heading `theta` on terrain near height `base_z_m`, using
  // `gait`. None when that is impossible: something between a step above its base and its
  // height (a wall, an overhang lower than the robot), a plane under it steeper than it can
  // walk (stairs for the stair gait), or more than half the footprint without terrain.
  std::optional<FootprintCost> evaluate(const Eigen::Vector2d& xy, double theta, double base_z_m,
                                        const GaitProfile& gait) const;
  // evaluate() in two parts, for searches that try several gaits at one pose: the terrain's
  // features (0-5, feature 6 left at 0) and their weighted sum for a climbing gait or a
  // walking one, and that cost with a gait's constant added.
  std::optional<FootprintCost> evaluateTerrain(const Eigen::Vector2d& xy, double theta,
                                               double base_z_m, bool climbing) const;
  // The footprint at heading `theta` centred at `offset_g` (grid units) in its cell (walking:
  // grown by the robot's footprint margin), and evaluateTerrain() for it centred in `cell`.
  Footprint footprint(double theta, const Eigen::Vector2d& offset_g, bool climbing) const;
  // `max_missing_share`: of the footprint's samples, the most the map may have no terrain for.
  static constexpr double kMaxMissingShare = 0.5;
  std::optional<FootprintCost> evaluateTerrain(const GridCell& cell, const Footprint& footprint,
                                               double base_z_m, bool climbing,
                                               double max_missing_share = kMaxMissingShare) const;
  FootprintCost withGait(FootprintCost terrain, const GaitProfile& gait) const;
  double weight(int feature) const { return weights_[feature]; }

 private:
  const TerrainGrid& grid_;
  const RobotProfile& robot_;
  std::vector<double> weights_;

  void fillFootprint(double theta, const Eigen::Vector2d& offset_g, bool climbing,
                     Footprint& out) const;
};

}  // namespace flatland::planning
