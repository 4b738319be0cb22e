// The primitive planners of JFR 2009 section 6.3 behind one interface (as OMPL's Planner): each
// plans one query inside the regions it may use. The multi-region planner (section 6.4) asks
// them for the edges of its transition graph; A* (any terrain), OMPL SBL (flat ground) and the
// stairs planner implement it.
#pragma once

#include <algorithm>
#include <optional>
#include <vector>

#include "core/status.h"
#include "planning/plan.h"

namespace flatland::planning {

struct PrimitiveQuery {
  PlanRequest request;
  std::vector<int> allowed_regions;      // empty: every region
  std::optional<double> goal_theta_rad;  // heading wanted at the goal (within one lattice bin)

  // A surface of `region` may be used (a region id; -1, no region, never may).
  bool allows(int region) const {
    return region >= 0 &&
           (allowed_regions.empty() || std::find(allowed_regions.begin(), allowed_regions.end(),
                                                 region) != allowed_regions.end());
  }
};

class PrimitivePlanner {
 public:
  virtual ~PrimitivePlanner() = default;
  // A plan reaching the goal (reached_goal), else one with reached_goal false (the best
  // partial plan, or no segments when the planner found none); InvalidArgument or
  // FailedPrecondition naming what is wrong with the query (a start off the terrain).
  virtual StatusOr<Plan> plan(const PrimitiveQuery& query) const = 0;
};

}  // namespace flatland::planning
