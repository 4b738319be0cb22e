#include "planning/ompl_planner.h"

#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <mutex>

#include "core/log.h"

namespace flatland::planning {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

constexpr double kWaypointSpacing_m = 0.1;

// A yaw as OMPL's SO2 space holds it, in [-pi, pi): its motion checks assert that range, and
// a goal straight behind along -x has atan2's +pi.
double omplYaw(double yaw_rad) {
  const double wrapped = std::remainder(yaw_rad, 2 * M_PI);
  return wrapped >= M_PI ? wrapped - 2 * M_PI : wrapped;
}

// OMPL's messages into Flatland's log.
class OmplLog : public ompl::msg::OutputHandler {
 public:
  void log(const std::string& text, ompl::msg::LogLevel level, const char*, int) override {
    if (level >= ompl::msg::LOG_WARN) {
      log::warn("ompl: {}", text);
    } else {
      log::debug("ompl: {}", text);
    }
  }
};

void setUpOmplOnce(int64_t seed) {
  static std::once_flag once;
  std::call_once(once, [seed] {
    static OmplLog handler;
    ompl::msg::useOutputHandler(&handler);
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed));
  });
}

}  // namespace

OmplPlanner::OmplPlanner(const Decomposition& terrain, const RobotProfile& robot,
                         const PlanningConfig& config, SamplingPlanner algorithm)
    : terrain_(terrain),
      robot_(robot),
      config_(config),
      algorithm_(algorithm),
      cost_(terrain.grid, robot, config.cost_weights) {
  setUpOmplOnce(config.ompl_seed);
}

StatusOr<Plan> OmplPlanner::plan(const PrimitiveQuery& query) const {
  const auto started = std::chrono::steady_clock::now();
  const PlanRequest& request = query.request;
  const TerrainGrid& grid = terrain_.grid;
  if (!request.start.position_W.allFinite() || !request.goal_W.allFinite() ||
      !std::isfinite(request.start.theta_rad))
    return invalidArgument("plan: the start or goal is not finite");
  if (request.direction) return invalidArgument("plan: the flat-ground planner needs a point goal");
  const GaitProfile* walk = robot_.find(Gait::kFastWalk);
  if (!walk) walk = robot_.cheapestOn(Label::kGround);
  if (!walk) return failedPrecondition("plan: the robot has no gait for flat ground");

  // The allowed surface under (x, y) near height z, or none.
  auto surfaceUnder = [&](double x, double y, double z) -> const ColumnSurface* {
    const auto cell = grid.cellAt({x, y});
    if (!cell) return nullptr;
    const int s = grid.surfaceNear(cell->ix, cell->iy, z, robot_.max_step_m);
    if (s < 0) return nullptr;
    const ColumnSurface& surface = grid.column(cell->ix, cell->iy)[s];
    return query.allows(surface.region) && walk->allows(surface.label) ? &surface : nullptr;
  };
  const double z0 = request.start.position_W.z();
  if (!surfaceUnder(request.start.position_W.x(), request.start.position_W.y(), z0))
    return failedPrecondition("plan: the start is not on the allowed flat terrain");
  if (!surfaceUnder(request.goal_W.x(), request.goal_W.y(), request.goal_W.z()))
    return failedPrecondition("plan: the goal is not on the allowed flat terrain");

  // Fail fast on a start or goal pose the robot cannot take (OMPL would sample until timeout).
  const double goal_theta =
      query.goal_theta_rad.value_or(std::atan2(request.goal_W.y() - request.start.position_W.y(),
                                               request.goal_W.x() - request.start.position_W.x()));
  if (!cost_.evaluate(request.start.position_W.head<2>(), request.start.theta_rad, z0, *walk))
    return failedPrecondition("plan: the robot does not fit at the start with its walking gait");
  if (!cost_.evaluate(request.goal_W.head<2>(), goal_theta, z0, *walk))
    return failedPrecondition("plan: the robot does not fit at the goal with its walking gait");

  // A goal within tolerance is reached by turning in place: the curve for a shift of a few
  // centimetres is a shuffle back and forth.
  const GaitProfile* turn = robot_.find(Gait::kTurnInPlace);
  if (turn &&
      (request.goal_W - request.start.position_W).head<2>().norm() <= request.goal_tolerance_m) {
    Plan plan;
    plan.planner = "turn_in_place";
    plan.reached_goal = true;
    const double turn_rad = std::remainder(goal_theta - request.start.theta_rad, 2 * M_PI);
    const ColumnSurface* surface =
        surfaceUnder(request.start.position_W.x(), request.start.position_W.y(), z0);
    plan.segments = segmentsFrom({request.start, {request.start.position_W, goal_theta}},
                                 {walk->gait(), turn->gait()}, {surface->label, surface->label},
                                 {0, std::abs(turn_rad) * turn->turn_cost_per_rad},
                                 {CostFeatures{}, CostFeatures{}});
    for (const auto& segment : plan.segments) plan.cost += segment.cost;
    plan.planning_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started)
            .count();
    return plan;
  }

  std::shared_ptr<ob::SE2StateSpace> space;
  if (config_.flat_ground_curves == "dubins") {
    space = std::make_shared<ob::DubinsStateSpace>(robot_.turning_radius_m);
  } else {
    space = std::make_shared<ob::ReedsSheppStateSpace>(robot_.turning_radius_m);
  }
  // Bounds: the allowed regions' extent, else the whole grid.
  ob::RealVectorBounds bounds(2);
  const Eigen::Vector2d lo = grid.centre(0, 0), hi = grid.centre(grid.nx() - 1, grid.ny() - 1);
  bounds.setLow(0, lo.x());
  bounds.setLow(1, lo.y());
  bounds.setHigh(0, hi.x());
  bounds.setHigh(1, hi.y());
  space->setBounds(bounds);
  og::SimpleSetup setup(space);
  // Flat regions are level: the height of the start is the height everywhere (within a step).
  setup.setStateValidityChecker([&](const ob::State* state) {
    const auto* s = state->as<ob::SE2StateSpace::StateType>();
    const ColumnSurface* surface = surfaceUnder(s->getX(), s->getY(), z0);
    return surface && cost_.evaluate({s->getX(), s->getY()}, s->getYaw(), surface->z_m, *walk);
  });
  // Motions are checked every quarter of the footprint's smaller side: nothing the footprint
  // could hit fits between two checks.
  const double check_step_m =
      std::max(grid.resolution(), 0.25 * std::min(robot_.length_m, robot_.width_m));
  setup.getSpaceInformation()->setStateValidityCheckingResolution(check_step_m /
                                                                  space->getMaximumExtent());
  ob::ScopedState<ob::SE2StateSpace> start(space), goal(space);
  start->setXY(request.start.position_W.x(), request.start.position_W.y());
  start->setYaw(omplYaw(request.start.theta_rad));
  goal->setXY(request.goal_W.x(), request.goal_W.y());
  goal->setYaw(omplYaw(goal_theta));
  setup.setStartAndGoalStates(start, goal, request.goal_tolerance_m);
  if (algorithm_ == SamplingPlanner::kSbl) {
    auto sbl = std::make_shared<og::SBL>(setup.getSpaceInformation());
    sbl->setRange(config_.sbl_range_m);
    setup.setPlanner(sbl);
  } else {
    auto rrt = std::make_shared<og::RRTConnect>(setup.getSpaceInformation());
    rrt->setRange(config_.sbl_range_m);
    setup.setPlanner(rrt);
  }
  Plan plan;
  plan.planner = algorithm_ == SamplingPlanner::kSbl ? "ompl_sbl" : "ompl_rrtconnect";
  setup.setup();
  og::PathGeometric path(setup.getSpaceInformation());
  if (config_.flat_ground_direct_first &&
      setup.getSpaceInformation()->checkMotion(start.get(), goal.get())) {
    plan.planner = config_.flat_ground_curves + "_direct";
    path.append(start.get());
    path.append(goal.get());
  } else if (setup.solve(config_.max_planning_time_ms / 1000.0) ==
             ob::PlannerStatus::EXACT_SOLUTION) {
    setup.simplifySolution(config_.max_planning_time_ms / 4000.0);
    path = setup.getSolutionPath();
  }
  if (path.getStateCount() > 0) {
    path.interpolate(static_cast<unsigned>(std::ceil(path.length() / kWaypointSpacing_m)) + 2);
    std::vector<RobotState> states;
    std::vector<Gait> gaits;
    std::vector<Label> labels;
    std::vector<double> costs;
    std::vector<CostFeatures> features;
    for (size_t i = 0; i < path.getStateCount(); ++i) {
      const auto* s = path.getState(i)->as<ob::SE2StateSpace::StateType>();
      const ColumnSurface* surface = surfaceUnder(s->getX(), s->getY(), z0);
      const double z = surface ? surface->z_m : z0;
      const RobotState state{{s->getX(), s->getY(), z}, s->getYaw()};
      const auto footprint = cost_.evaluate({s->getX(), s->getY()}, s->getYaw(), z, *walk);
      const double length =
          states.empty() ? 0 : (state.position_W - states.back().position_W).norm();
      const double turn =
          states.empty()
              ? 0
              : std::abs(std::remainder(state.theta_rad - states.back().theta_rad, 2 * M_PI));
      CostFeatures f = footprint ? footprint->features : CostFeatures{};
      for (double& v : f) v *= length;
      costs.push_back(length * (footprint ? footprint->weighted : 0) +
                      turn * walk->turn_cost_per_rad);
      features.push_back(f);
      gaits.push_back(walk->gait());
      labels.push_back(surface ? surface->label : Label::kGround);
      states.push_back(state);
    }
    plan.segments = segmentsFrom(states, gaits, labels, costs, features);
    for (const auto& segment : plan.segments) plan.cost += segment.cost;
    plan.reached_goal = true;
  }
  ob::PlannerData data(setup.getSpaceInformation());
  setup.getPlannerData(data);
  plan.expansions = data.numVertices();
  plan.planning_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  return plan;
}

}  // namespace flatland::planning
