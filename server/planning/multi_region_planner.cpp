#include "planning/multi_region_planner.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include "planning/astar_planner.h"
#include "planning/early_termination.h"
#include "planning/internal/transition_graph.h"
#include "planning/ompl_planner.h"
#include "planning/stairs_planner.h"

namespace flatland::planning {
namespace {

// The early-termination penalty's unit, as the A* search takes it: the cheapest cost per
// metre of any gait that moves.
double cheapestMovingCostPerM(const RobotProfile& robot) {
  double cheapest = std::numeric_limits<double>::infinity();
  for (const GaitProfile& g : robot.gaits)
    if (g.gait() != Gait::kTurnInPlace) cheapest = std::min(cheapest, g.cost_per_m);
  return std::isfinite(cheapest) ? cheapest : 1;
}

constexpr double kTransitionMargin_m = 0.05;  // beyond half a robot length from the boundary
constexpr double kFlatFallLine = 0.09;        // gradients under about 5 degrees are no slope
constexpr int kMaxRefinements = 200;

double elapsedMs(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

}  // namespace

RlsCostModel::RlsCostModel(double a0, double b0, double forgetting)
    : theta_(a0, b0), P_(Eigen::Matrix2d::Identity() * 100), forgetting_(forgetting) {}

void RlsCostModel::update(double distance_m, double cost) {
  const Eigen::Vector2d x(distance_m, 1);
  const Eigen::Vector2d k = P_ * x / (forgetting_ + x.dot(P_ * x));
  theta_ += k * (cost - x.dot(theta_));
  P_ = (P_ - k * x.transpose() * P_) / forgetting_;
}

struct MultiRegionPlanner::Transition {
  int a = -1, b = -1;  // the regions it joins
  RobotState state;    // heading from a towards b
};

MultiRegionPlanner::MultiRegionPlanner(RobotProfile robot, PlanningConfig config)
    : robot_(std::move(robot)), config_(std::move(config)) {
  // Initial models: the cheapest gait's cost per metre (execution), 1 ms per metre (planning).
  for (Label label : {Label::kGround, Label::kStairs, Label::kUnknown}) {
    const GaitProfile* gait =
        label == Label::kStairs ? robot_.find(Gait::kStairClimb) : robot_.cheapestOn(label);
    const double per_m = (gait ? gait->cost_per_m : 1.0) * config_.cost_weights[6];
    cost_models_.emplace_back(per_m, 0, config_.rls_forgetting);
    time_models_.emplace_back(1.0, 1.0, config_.rls_forgetting);
  }
}

PrimitiveKind MultiRegionPlanner::kindOf(Label label) const {
  if (label == Label::kGround || label == Label::kLevel) return PrimitiveKind::kFlat;
  if (label == Label::kStairs) return PrimitiveKind::kStairs;
  return PrimitiveKind::kAStar;
}

void MultiRegionPlanner::setTerrain(std::span<const TerrainPolygon> polygons) {
  terrain_ = decompose(polygons, robot_, config_.grid_resolution_m);
  // Each region's fall line from a plane z = a x + b y + c fitted to its surfaces.
  fall_line_.assign(terrain_.regions.size(), Eigen::Vector2d::Zero());
  std::vector<Eigen::Matrix3d> A(terrain_.regions.size(), Eigen::Matrix3d::Zero());
  std::vector<Eigen::Vector3d> rhs(terrain_.regions.size(), Eigen::Vector3d::Zero());
  const TerrainGrid& grid = terrain_.grid;
  for (int iy = 0; iy < grid.ny(); ++iy) {
    for (int ix = 0; ix < grid.nx(); ++ix) {
      for (const ColumnSurface& s : grid.column(ix, iy)) {
        if (s.region < 0) continue;
        const Eigen::Vector2d c = grid.centre(ix, iy);
        const Eigen::Vector3d x(c.x(), c.y(), 1);
        A[s.region] += x * x.transpose();
        rhs[s.region] += x * s.z_m;
      }
    }
  }
  for (size_t r = 0; r < terrain_.regions.size(); ++r) {
    if (terrain_.regions[r].cells < 3) continue;
    const Eigen::Vector3d plane = A[r].ldlt().solve(rhs[r]);
    if (plane.allFinite() && plane.head<2>().norm() > kFlatFallLine)
      fall_line_[r] = plane.head<2>().normalized();
  }
}

std::vector<MultiRegionPlanner::Transition> MultiRegionPlanner::sampleTransitions() const {
  const TerrainGrid& grid = terrain_.grid;
  const double min_area = robot_.length_m * robot_.width_m;
  auto usable = [&](int r) { return r >= 0 && terrain_.regions[r].area_m2 >= min_area; };
  struct Crossing {
    Eigen::Vector3d from, to;  // column centres on the a side and the b side
  };
  std::map<std::pair<int, int>, std::vector<Crossing>> crossings;
  constexpr int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
  for (int iy = 0; iy < grid.ny(); ++iy) {
    for (int ix = 0; ix < grid.nx(); ++ix) {
      for (const ColumnSurface& here : grid.column(ix, iy)) {
        if (!usable(here.region)) continue;
        for (int k = 0; k < 4; ++k) {
          const auto next = neighbourAcrossGap(grid, robot_, ix, iy, kDx[k], kDy[k], here.z_m,
                                               robot_.max_stair_rise_m, kMaxGapCells);
          if (!next) continue;
          const ColumnSurface& there = grid.column(next->cell.ix, next->cell.iy)[next->index];
          if (!usable(there.region) || there.region <= here.region) continue;
          const Eigen::Vector2d c0 = grid.centre(ix, iy),
                                c1 = grid.centre(next->cell.ix, next->cell.iy);
          crossings[{here.region, there.region}].push_back(
              {{c0.x(), c0.y(), here.z_m}, {c1.x(), c1.y(), there.z_m}});
        }
      }
    }
  }
  std::vector<Transition> out;
  const double back = 0.5 * robot_.length_m + robot_.footprint_margin_m + kTransitionMargin_m;
  const ExecutionCost cost(grid, robot_, config_.cost_weights);
  for (auto& [pair, list] : crossings) {
    const auto [a, b] = pair;
    Eigen::Vector2d direction = Eigen::Vector2d::Zero();  // mean crossing direction a -> b
    Eigen::Vector2d lo = list.front().from.head<2>(), hi = lo;
    for (const Crossing& c : list) {
      direction += (c.to - c.from).head<2>();
      lo = lo.cwiseMin(c.from.head<2>()), hi = hi.cwiseMax(c.from.head<2>());
    }
    if (!(direction.norm() > 0)) continue;
    direction.normalize();
    // Spread the samples along the boundary's longer extent.
    const int axis = (hi - lo).x() >= (hi - lo).y() ? 0 : 1;
    std::sort(list.begin(), list.end(),
              [axis](const Crossing& l, const Crossing& r) { return l.from[axis] < r.from[axis]; });
    const size_t samples = std::min<size_t>(list.size(), config_.transition_samples);
    const bool flat_a = kindOf(terrain_.regions[a].label) == PrimitiveKind::kFlat;
    const bool flat_b = kindOf(terrain_.regions[b].label) == PrimitiveKind::kFlat;
    for (size_t k = 0; k < samples; ++k) {
      const Crossing& c = list[(2 * k + 1) * list.size() / (2 * samples)];
      // On the flat side, half a robot back from the boundary, so that the flat planner can
      // reach it with its walking gait and the other mode's planner makes the crossing.
      Eigen::Vector2d xy = c.from.head<2>();
      double z = c.from.z();
      int region = a;
      if (flat_b && !flat_a) {
        xy = c.to.head<2>() + back * direction, z = c.to.z(), region = b;
      } else if (flat_a && !flat_b) {
        xy = c.from.head<2>() - back * direction;
      }
      const auto cell = grid.cellAt(xy);
      if (!cell) continue;
      const int s = grid.surfaceNear(cell->ix, cell->iy, z, robot_.max_step_m);
      if (s < 0) continue;
      const ColumnSurface& surface = grid.column(cell->ix, cell->iy)[s];
      const double heading = std::atan2(direction.y(), direction.x());
      // The robot must fit there with the gait of its side's mode.
      const GaitProfile* gait = kindOf(surface.label) == PrimitiveKind::kStairs
                                    ? robot_.find(Gait::kStairClimb)
                                    : robot_.cheapestOn(surface.label);
      if (surface.region != region || !gait || !cost.evaluate(xy, heading, surface.z_m, *gait))
        continue;
      out.push_back({a, b, {{xy.x(), xy.y(), surface.z_m}, heading}});
    }
  }
  return out;
}

double MultiRegionPlanner::expectedCost(PrimitiveKind kind, double distance_m) const {
  // Execution plus planning, divided by the chance that this primitive planner succeeds
  // (Laplace-smoothed), so that routes through unreliable edges are tried last.
  const int k = static_cast<int>(kind);
  const double success = (successes_[k] + 1.0) / (attempts_[k] + 2.0);
  return (cost_models_[k].predict(distance_m) +
          config_.planning_time_weight * time_models_[k].predict(distance_m)) /
         success;
}

StatusOr<Plan> MultiRegionPlanner::solveEdge(PrimitiveKind kind, const RobotState& from,
                                             const RobotState& to, std::vector<int> allowed,
                                             const PlanRequest& request) const {
  PrimitiveQuery query;
  query.request = request;
  query.request.start = from;
  query.request.goal_W = to.position_W;
  query.request.direction.reset();
  query.allowed_regions = std::move(allowed);
  switch (kind) {
    case PrimitiveKind::kFlat:
      query.goal_theta_rad = to.theta_rad;
      return OmplPlanner(terrain_, robot_, config_).plan(query);
    case PrimitiveKind::kStairs:
      return StairsPlanner(terrain_, robot_, config_, fall_line_).plan(query);
    case PrimitiveKind::kAStar:
      return AStarPlanner(terrain_, robot_, config_).plan(query);
  }
  return invalidArgument("plan: unknown primitive planner");
}

Status MultiRegionPlanner::checkGoalNearTerrain(const Eigen::Vector3d& goal_W) const {
  const TerrainGrid& grid = terrain_.grid;
  const double outside_m = grid.distanceOutside(goal_W.head<2>());
  if (outside_m <= config_.max_goal_outside_map_m) return okStatus();
  const Eigen::Vector2d lo = grid.minCorner(), hi = grid.maxCorner();
  return failedPrecondition(
      fmt::format("plan: the goal ({:.6g}, {:.6g}, {:.6g}) is {:.3g} m outside the mapped terrain "
                  "(x {:.2f} to {:.2f}, y {:.2f} to {:.2f} m; planning.max_goal_outside_map_m "
                  "is {:g})",
                  goal_W.x(), goal_W.y(), goal_W.z(), outside_m, lo.x(), hi.x(), lo.y(), hi.y(),
                  config_.max_goal_outside_map_m));
}

int MultiRegionPlanner::startRegion(const Eigen::Vector3d& start_W) const {
  const auto standing = standingSurface(terrain_.grid, robot_, start_W);
  return standing
             ? terrain_.grid.column(standing->cell.ix, standing->cell.iy)[standing->index].region
             : -1;
}

Status MultiRegionPlanner::checkRequest(const PlanRequest& request) const {
  if (!request.start.position_W.allFinite() || !std::isfinite(request.start.theta_rad))
    return invalidArgument("plan: the start pose is not finite");
  if (!request.direction && !request.goal_W.allFinite())
    return invalidArgument("plan: the goal is not finite");
  if (!(request.aggressiveness >= 0 && request.aggressiveness <= 1))
    return invalidArgument("plan: aggressiveness must be within [0, 1]");
  if (startRegion(request.start.position_W) < 0)
    return failedPrecondition("plan: the start is not on mapped terrain the robot can stand on");
  if (!request.direction) RETURN_IF_ERROR(checkGoalNearTerrain(request.goal_W));
  return okStatus();
}

internal::TransitionGraph MultiRegionPlanner::buildGraph(const PlanRequest& request,
                                                         int start_region, int goal_region) const {
  std::vector<internal::GraphNode> nodes{{{start_region}, request.start, -1},
                                         {{goal_region}, {request.goal_W, 0}, -1}};
  for (const Transition& t : sampleTransitions()) nodes.push_back({{t.a, t.b}, t.state, t.a});
  internal::TransitionGraph graph(std::move(nodes));
  const int n = graph.nodeCount();
  using G = internal::TransitionGraph;
  for (int u = 0; u < n; ++u) {
    for (int v = 0; v < n; ++v) {
      if (u == v || v == G::kStart || u == G::kGoal) continue;  // nothing leaves the goal
      const std::vector<int>& from_regions = graph.node(u).regions;
      const std::vector<int>& to_regions = graph.node(v).regions;
      // Moving along one boundary (two transitions of the same region pair) gets nowhere.
      if (u >= 2 && v >= 2 && from_regions == to_regions) continue;
      for (int m : from_regions) {
        if (std::find(to_regions.begin(), to_regions.end(), m) == to_regions.end()) continue;
        const PrimitiveKind kind = kindOf(terrain_.regions[m].label);
        const Eigen::Vector3d line =
            graph.node(v).state.position_W - graph.node(u).state.position_W;
        // VALID for the stairs mode: a line up or down the fall line.
        if (kind == PrimitiveKind::kStairs && !fall_line_[m].isZero() &&
            std::abs(fall_line_[m].dot(line.head<2>().normalized())) <
                std::cos(kMaxStairHeadingDeg * M_PI / 180))
          continue;
        internal::GraphEdge edge;
        edge.from = u, edge.to = v, edge.region = m;
        edge.cost = expectedCost(kind, line.norm());
        graph.addEdge(std::move(edge));
      }
    }
  }
  return graph;
}

bool MultiRegionPlanner::solveRoute(const std::vector<int>& route, internal::TransitionGraph& graph,
                                    const PlanRequest& request, MultiRegionStats& stats,
                                    size_t& expansions) {
  bool complete = true;
  for (int e : route) {
    internal::GraphEdge& edge = graph.edge(e);
    if (edge.solved) continue;
    const PrimitiveKind kind = kindOf(terrain_.regions[edge.region].label);
    std::vector<int> allowed = graph.node(edge.from).regions;
    const std::vector<int>& to_regions = graph.node(edge.to).regions;
    allowed.insert(allowed.end(), to_regions.begin(), to_regions.end());
    const RobotState from = graph.stateAt(edge.from, edge.region, false);
    const RobotState to = graph.stateAt(edge.to, edge.region, true);
    const auto solve_started = std::chrono::steady_clock::now();
    auto solved = solveEdge(kind, from, to, std::move(allowed), request);
    const double ms = elapsedMs(solve_started);
    ++stats.refinements;
    const double d = (to.position_W - from.position_W).norm();
    time_models_[int(kind)].update(d, ms);
    attempts_[int(kind)] += 1;
    if (!solved.ok() || !solved->reached_goal) {
      edge.removed = true;
      ++stats.failed_edges;
      return false;
    }
    expansions += solved->expansions;
    successes_[int(kind)] += 1;
    cost_models_[int(kind)].update(d, solved->cost);
    edge.cost = solved->cost;  // its planning time is spent
    edge.solved = true;
    edge.plan = std::move(*solved);
    complete = false;  // its true cost may change the cheapest route: check again
  }
  return complete;
}

StatusOr<Plan> MultiRegionPlanner::plan(const PlanRequest& request, MultiRegionStats* stats) {
  const auto started = std::chrono::steady_clock::now();
  MultiRegionStats local;
  MultiRegionStats& st = stats ? *stats : local;
  st = {};
  RETURN_IF_ERROR(checkRequest(request));
  const double tolerance = robot_.max_stair_rise_m;
  const int start_region = startRegion(request.start.position_W);
  // A joystick line that ends in another region (up a flight, down a ramp) or on the flight
  // the robot is on is routed there like a point goal, then cut where the climb stops paying
  // for the aggressiveness.
  PlanRequest routed = request;
  std::optional<Eigen::Vector3d> line_goal_W;
  if (request.direction) {
    PrimitiveQuery query;
    query.request = request;
    ASSIGN_OR_RETURN(line_goal_W, AStarPlanner(terrain_, robot_, config_).lineGoal(query));
    routed.direction.reset();
    routed.line_origin_W.reset();
    routed.goal_W = *line_goal_W;
  }
  int goal_region = terrain_.regionAt(routed.goal_W, tolerance);
  // Within one flat region the A* search follows the line itself; up a flight the stairs
  // planner climbs it along the fall line.
  if (line_goal_W && goal_region == start_region && goal_region >= 0 &&
      kindOf(terrain_.regions[goal_region].label) != PrimitiveKind::kStairs)
    goal_region = -1;
  if (goal_region >= 0) {
    internal::TransitionGraph graph = buildGraph(routed, start_region, goal_region);
    st.transitions = static_cast<size_t>(graph.nodeCount() - 2);
    st.graph_edges = graph.edgeCount();
    // Lazy refinement: solve the cheapest route's edges until one route is solved throughout.
    size_t expansions = 0;
    for (int round = 0; round < kMaxRefinements; ++round) {
      const std::vector<int> route = graph.cheapestRoute();
      if (route.empty()) break;
      if (!solveRoute(route, graph, routed, st, expansions)) continue;
      Plan plan;
      plan.planner = "multi_region";
      plan.reached_goal = true;
      for (int e : route) {
        const Plan& part = graph.edge(e).plan;
        plan.segments.insert(plan.segments.end(), part.segments.begin(), part.segments.end());
        plan.cost += part.cost;
      }
      plan.expansions = expansions;
      if (line_goal_W) {
        plan = cutWhereProgressStopsPaying(
            std::move(plan), *line_goal_W,
            earlyTerminationWeight(request.aggressiveness, cheapestMovingCostPerM(robot_)));
        plan.planner = "multi_region/line";
      }
      plan.planning_ms = elapsedMs(started);
      return plan;
    }
  }
  // A joystick direction, a goal off the regions or no route: A* over the whole terrain.
  st.fell_back_to_astar = true;
  PrimitiveQuery query;
  query.request = request;
  ASSIGN_OR_RETURN(Plan plan, AStarPlanner(terrain_, robot_, config_).plan(query));
  // The search reached the virtual goal whatever the climb cost: cut as a routed line is.
  if (line_goal_W && plan.reached_goal) {
    plan = cutWhereProgressStopsPaying(
        std::move(plan), *line_goal_W,
        earlyTerminationWeight(request.aggressiveness, cheapestMovingCostPerM(robot_)));
  }
  plan.planner = "multi_region/astar";
  plan.planning_ms = elapsedMs(started);
  return plan;
}

}  // namespace flatland::planning
