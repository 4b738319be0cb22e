// Planning against JFR 2009's figures and OMPL's planners alone, on terrain mapped by the real
// pipeline from the synthetic worlds: decomposition of a 20,000-polygon terrain, 5 m on flat
// ground labelled (multi-region planner) and unlabelled (A*), the two-level problem labelled
// and unlabelled, and OMPL SBL and RRTConnect alone on the flat problem; the multi-region
// planner also with SBL for every flat-ground query (no direct curve first). Median of 5 runs.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>

#include "planning/multi_region_planner.h"
#include "planning/ompl_planner.h"
#include "planning/terrain_maps.h"

namespace flatland::planning {
namespace {

struct Timing {
  double median_ms = 0;
  bool reached = false;
  double cost = 0;
  size_t expansions = 0;
};

Timing measure(const std::function<Plan()>& run, int repeats = 5) {
  std::vector<double> ms;
  Timing t;
  for (int k = 0; k < repeats; ++k) {
    const auto start = std::chrono::steady_clock::now();
    const Plan plan = run();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count());
    t.reached = plan.reached_goal;
    t.cost = plan.cost;
    t.expansions = plan.expansions;
  }
  std::sort(ms.begin(), ms.end());
  t.median_ms = ms[ms.size() / 2];
  return t;
}

// Rough hilly terrain of 0.1 m cells, one tilted polygon each.
std::vector<TerrainPolygon> roughTerrain(int cells_per_side) {
  std::mt19937 rng(5);
  std::normal_distribution<double> tilt(0, 0.05);
  std::vector<TerrainPolygon> out;
  for (int i = 0; i < cells_per_side; ++i) {
    for (int j = 0; j < cells_per_side; ++j) {
      const double x = 0.1 * i, y = 0.1 * j;
      const double z = 0.3 * std::sin(0.3 * x) * std::cos(0.25 * y);
      const Eigen::Vector3d n = Eigen::Vector3d(tilt(rng), tilt(rng), 1).normalized();
      const Eigen::Vector3d c(x + 0.05, y + 0.05, z);
      std::vector<Eigen::Vector3d> corners;
      for (auto [dx, dy] : {std::pair{0.0, 0.0}, {0.1, 0.0}, {0.1, 0.1}, {0.0, 0.1}}) {
        const Eigen::Vector2d p(x + dx, y + dy);
        corners.emplace_back(p.x(), p.y(),
                             c.z() - (n.x() * (p.x() - c.x()) + n.y() * (p.y() - c.y())) / n.z());
      }
      out.push_back({static_cast<uint64_t>(out.size() + 1), Label::kGround,
                     *ConvexPolygon::fromPoints(Plane::throughPoint(n, c), corners)});
    }
  }
  return out;
}

std::vector<TerrainPolygon> unlabelled(std::vector<TerrainPolygon> polygons) {
  for (auto& p : polygons) {
    if (p.label != Label::kVertical) p.label = Label::kUnknown;
  }
  return polygons;
}

}  // namespace
}  // namespace flatland::planning

int main() {
  using namespace flatland::planning;
  const RobotProfile robot =
      *loadRobotProfile(flatland::testing::sourcePath("config/robots/rhex.yaml"));
  PlanningConfig config;
  config.max_planning_time_ms = 5000;

  const auto rough = roughTerrain(142);
  const Timing decomposition = measure([&] {
    const Decomposition d = decompose(rough, robot, config.grid_resolution_m);
    Plan p;
    p.reached_goal = !d.regions.empty();
    return p;
  });

  // The peers sample every flat-ground query (no direct curve first), as the paper's planner.
  PlanningConfig sampling_only = config;
  sampling_only.flat_ground_direct_first = false;
  auto multiRegion = [&](const std::vector<TerrainPolygon>& terrain, const PlanRequest& request,
                         const PlanningConfig& with) {
    return measure([&] {
      MultiRegionPlanner planner(robot, with);
      planner.setTerrain(terrain);
      return *planner.plan(request);
    });
  };
  auto astar = [&](const std::vector<TerrainPolygon>& terrain, const PlanRequest& request) {
    const Decomposition d = decompose(terrain, robot, config.grid_resolution_m);
    return measure([&] {
      PrimitiveQuery q;
      q.request = request;
      return *AStarPlanner(d, robot, config).plan(q);
    });
  };
  auto ompl = [&](const std::vector<TerrainPolygon>& terrain, const PlanRequest& request,
                  SamplingPlanner algorithm) {
    const Decomposition d = decompose(terrain, robot, config.grid_resolution_m);
    return measure([&] {
      PrimitiveQuery q;
      q.request = request;
      return *OmplPlanner(d, robot, sampling_only, algorithm).plan(q);
    });
  };

  PlanRequest flat;
  flat.start = {{1, 0, 0}, 0};
  flat.goal_W = {6, 0, 0};
  PlanRequest two_level;
  two_level.start = {{2.0, -1.0, 0}, 0};
  two_level.goal_W = {7.0, -0.8, 1.02};
  two_level.aggressiveness = 1.0;  // the unlabelled A* needs its full budget here
  const auto& flat_map = flatland::planning::testing::mappedWorld("flat");
  const auto& two_map = flatland::planning::testing::mappedWorld("two_level");

  // The multi-region planner's time includes decomposing the map.
  const Timing flat_labelled = multiRegion(flat_map, flat, config);
  const Timing flat_labelled_sampling = multiRegion(flat_map, flat, sampling_only);
  const Timing flat_unlabelled = astar(unlabelled(flat_map), flat);
  const Timing flat_sbl = ompl(flat_map, flat, SamplingPlanner::kSbl);
  const Timing flat_rrt = ompl(flat_map, flat, SamplingPlanner::kRrtConnect);
  const Timing two_labelled = multiRegion(two_map, two_level, config);
  const Timing two_labelled_sampling = multiRegion(two_map, two_level, sampling_only);
  const Timing two_unlabelled = astar(unlabelled(two_map), two_level);

  std::printf(
      "| problem | planner | ms (median of 5) | JFR 2009 ms | ratio to paper | reached | cost | "
      "expansions |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  auto row = [](const char* problem, const char* planner, const Timing& t, double paper_ms) {
    char paper[32] = "-", ratio[32] = "-";
    if (paper_ms > 0) {
      std::snprintf(paper, sizeof paper, "%.0f", paper_ms);
      std::snprintf(ratio, sizeof ratio, "%.3f", t.median_ms / paper_ms);
    }
    std::printf("| %s | %s | %.1f | %s | %s | %s | %.2f | %zu |\n", problem, planner, t.median_ms,
                paper, ratio, t.reached ? "yes" : "no", t.cost, t.expansions);
  };
  std::printf("| decomposition, %zu polygons | Flatland | %.1f | 220 | %.3f | - | - | - |\n",
              rough.size(), decomposition.median_ms, decomposition.median_ms / 220);
  row("flat 5 m, labelled", "Flatland multi-region (incl. decomposition)", flat_labelled, 53);
  row("flat 5 m, labelled", "Flatland multi-region, SBL for every flat query",
      flat_labelled_sampling, 53);
  row("flat 5 m, labelled", "OMPL SBL alone", flat_sbl, 0);
  row("flat 5 m, labelled", "OMPL RRTConnect alone", flat_rrt, 0);
  row("flat 5 m, unlabelled", "Flatland A*", flat_unlabelled, 184);
  row("two-level, labelled", "Flatland multi-region (incl. decomposition)", two_labelled, 134);
  row("two-level, labelled", "Flatland multi-region, SBL for every flat query",
      two_labelled_sampling, 134);
  row("two-level, unlabelled", "Flatland A*", two_unlabelled, 886);
  std::printf("\nSBL / multi-region on flat: %.2f; RRTConnect / multi-region: %.2f\n",
              flat_sbl.median_ms / flat_labelled.median_ms,
              flat_rrt.median_ms / flat_labelled.median_ms);
  return 0;
}
