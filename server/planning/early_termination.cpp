#include "planning/early_termination.h"

#include <cmath>
#include <vector>

namespace flatland::planning {
namespace {

double distanceLeft(const Eigen::Vector3d& p, const Eigen::Vector3d& target_W) {
  return (target_W.head<2>() - p.head<2>()).norm() + std::abs(target_W.z() - p.z());
}

// Path length from the first waypoint to each waypoint.
std::vector<double> lengthsAlong(const std::vector<RobotState>& waypoints) {
  std::vector<double> along_m(waypoints.size(), 0);
  for (size_t j = 1; j < waypoints.size(); ++j)
    along_m[j] = along_m[j - 1] + (waypoints[j].position_W - waypoints[j - 1].position_W).norm();
  return along_m;
}

}  // namespace

Plan cutWhereProgressStopsPaying(Plan plan, const Eigen::Vector3d& target_W, double penalty_per_m) {
  if (plan.segments.empty() || plan.segments.front().waypoints.empty()) return plan;
  // The best place to stop: (segment, waypoint, fraction of the segment's cost spent there).
  struct Cut {
    size_t segment = 0, waypoint = 0;
    double fraction = 0;
  } best;
  double best_score =
      penalty_per_m * distanceLeft(plan.segments.front().waypoints.front().position_W, target_W);
  double cost_before = 0;
  for (size_t s = 0; s < plan.segments.size(); ++s) {
    const PlanSegment& segment = plan.segments[s];
    const size_t n = segment.waypoints.size();
    const std::vector<double> along_m = lengthsAlong(segment.waypoints);
    for (size_t j = 1; j < n; ++j) {
      // A turn in place spends its cost as it turns, waypoint by waypoint.
      const double fraction = along_m.back() > 0
                                  ? along_m[j] / along_m.back()
                                  : static_cast<double>(j) / static_cast<double>(n - 1);
      const double score = cost_before + fraction * segment.cost +
                           penalty_per_m * distanceLeft(segment.waypoints[j].position_W, target_W);
      if (score < best_score) {
        best_score = score;
        best = {s, j, fraction};
      }
    }
    cost_before += segment.cost;
  }
  const PlanSegment& last = plan.segments.back();
  if (best.segment + 1 == plan.segments.size() && best.waypoint + 1 == last.waypoints.size())
    return plan;
  plan.segments.resize(best.segment + 1);
  PlanSegment& cut = plan.segments.back();
  if (best.waypoint == 0) {
    plan.segments.pop_back();
  } else {
    cut.waypoints.resize(best.waypoint + 1);
    cut.cost *= best.fraction;
    cut.length_m *= best.fraction;
    for (double& f : cut.features) f *= best.fraction;
  }
  plan.cost = 0;
  for (const PlanSegment& s : plan.segments) plan.cost += s.cost;
  plan.reached_goal = false;
  return plan;
}

}  // namespace flatland::planning
