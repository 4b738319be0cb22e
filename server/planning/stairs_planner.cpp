#include "planning/stairs_planner.h"

#include <chrono>
#include <cmath>
#include <vector>

#include "planning/astar_planner.h"
#include "planning/execution_cost.h"

namespace flatland::planning {

StairsPlanner::StairsPlanner(const Decomposition& terrain, const RobotProfile& robot,
                             const PlanningConfig& config,
                             std::span<const Eigen::Vector2d> fall_line_by_region)
    : terrain_(terrain), robot_(robot), config_(config), fall_line_(fall_line_by_region) {}

StatusOr<Plan> StairsPlanner::plan(const PrimitiveQuery& query) const {
  const auto started = std::chrono::steady_clock::now();
  const RobotState& from = query.request.start;
  const Eigen::Vector3d& to_W = query.request.goal_W;
  Plan plan;
  plan.planner = "stairs";
  const GaitProfile* climb = robot_.find(Gait::kStairClimb);
  const GaitProfile* turn = robot_.find(Gait::kTurnInPlace);
  if (!climb) return plan;  // this robot does not climb stairs
  const Eigen::Vector2d line = (to_W - from.position_W).head<2>();
  const double length = line.norm();
  if (!(length > 0)) return plan;
  const Eigen::Vector2d heading_dir = line / length;
  const double heading = std::atan2(heading_dir.y(), heading_dir.x());
  // The heading must be up or down the fall line of the stairs crossed.
  const double cos_max = std::cos(kMaxStairHeadingDeg * M_PI / 180);
  for (int r : query.allowed_regions) {
    if (terrain_.regions[r].label != Label::kStairs || fall_line_[r].isZero()) continue;
    if (std::abs(fall_line_[r].dot(heading_dir)) < cos_max) return plan;
  }
  const ExecutionCost cost(terrain_.grid, robot_, config_.cost_weights);
  const TerrainGrid& grid = terrain_.grid;
  std::vector<RobotState> states{from};
  std::vector<Gait> gaits{Gait::kTurnInPlace};
  std::vector<Label> labels{Label::kUnknown};
  std::vector<double> costs{0};
  std::vector<CostFeatures> features{CostFeatures{}};
  // Turn in place towards the line first, unless the climb can steer that little as it goes
  // (on a flight, where the body spans two treads, it could not turn in place).
  const double dtheta = std::remainder(heading - from.theta_rad, 2 * M_PI);
  if (std::abs(dtheta) > kSteerWhileClimbingDeg * M_PI / 180) {
    if (!turn) return plan;
    const int steps = static_cast<int>(std::ceil(std::abs(dtheta) / (10 * M_PI / 180)));
    for (int k = 1; k <= steps; ++k) {
      const double theta = from.theta_rad + dtheta * k / steps;
      if (!cost.evaluate(from.position_W.head<2>(), theta, from.position_W.z(), *turn)) return plan;
    }
    states.push_back({from.position_W, heading});
    gaits.push_back(Gait::kTurnInPlace);
    const int region = terrain_.regionAt(from.position_W, robot_.max_step_m);
    labels.push_back(region >= 0 ? terrain_.regions[region].label : Label::kUnknown);
    costs.push_back(std::abs(dtheta) * turn->turn_cost_per_rad);
    features.push_back(CostFeatures{});
  }
  // The 1D check along the line, following the surface height step by step.
  const double step = grid.resolution();
  const int n = std::max(1, static_cast<int>(std::ceil(length / step)));
  double z = from.position_W.z();
  const bool up = to_W.z() >= z;
  int gap = 0;  // columns in a row without terrain under the line (riser gaps)
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector2d xy = from.position_W.head<2>() + heading_dir * (length * k / n);
    const auto cell = grid.cellAt(xy);
    if (!cell) return plan;
    // The body stands on the highest tread its legs reach, a rise up or down (where two
    // treads' polygons overlap at a nose, the upper one). A riser's column has none, or only
    // one the robot cannot stand on (the floor under a tread's nose): a gap the legs step over.
    // Going up, nothing lower than a step below is stood on (going down, nothing higher):
    // a tread's polygon reaching under the next one is a ghost of the map's, not a way.
    const ColumnSurface* reached = nullptr;
    for (const ColumnSurface& c : grid.column(cell->ix, cell->iy)) {
      const double dz = c.z_m - z;
      const bool onward = up ? dz >= -robot_.max_step_m : dz <= robot_.max_step_m;
      if (std::abs(dz) <= robot_.max_stair_rise_m && onward && standable(c, robot_) &&
          (!reached || c.z_m > reached->z_m))
        reached = &c;
    }
    if (!reached) {
      if (++gap > kMaxGapCells) return plan;
      continue;
    }
    gap = 0;
    const ColumnSurface& surface = *reached;
    if (!query.allows(surface.region)) return plan;
    const auto footprint = cost.evaluate(xy, heading, surface.z_m, *climb);
    if (!footprint) return plan;
    z = surface.z_m;
    const RobotState state{{xy.x(), xy.y(), z}, heading};
    const double d = (state.position_W - states.back().position_W).norm();
    CostFeatures f = footprint->features;
    for (double& v : f) v *= d;
    states.push_back(state);
    gaits.push_back(Gait::kStairClimb);
    labels.push_back(surface.label);
    costs.push_back(d * footprint->weighted);
    features.push_back(f);
  }
  plan.segments = segmentsFrom(states, gaits, labels, costs, features);
  for (const auto& segment : plan.segments) plan.cost += segment.cost;
  plan.reached_goal = true;
  plan.expansions = static_cast<size_t>(n);
  plan.planning_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  return plan;
}

}  // namespace flatland::planning
