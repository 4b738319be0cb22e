#include "app/planner_service.h"

#include <algorithm>
#include <cmath>

#include "core/log.h"
#include "core/threads.h"

namespace flatland::app {
namespace {

constexpr size_t kMaxQueuedPlans = 8;
constexpr double kFootprintSpacing_m = 0.1;  // poses stood on, decimated
// A footprint is level ground only where the body stood level: on a flight, pitched across
// two treads, it would lay a phantom floor between them.
constexpr double kLevelFootprintTilt_rad = 10 * M_PI / 180;
constexpr uint64_t kFootprintIdBase = uint64_t{1} << 62;  // apart from map polygon ids
constexpr uint64_t kUnseenStartId = kFootprintIdBase - 1;
// The unseen ring reaches this far into the ground seen beyond it, across the map's ragged edge.
constexpr double kUnseenStartOverlap_m = 0.1;

}  // namespace

PlannerService::PlannerService(planning::RobotProfile robot, planning::PlanningConfig config,
                               metrics::Registry& registry)
    : planner_(std::move(robot), std::move(config)),
      plans_counter_(registry.counter("plans", "plans computed")),
      failures_counter_(registry.counter("plan_failures", "plan requests that failed")),
      cache_hits_counter_(
          registry.counter("plan_cache_hits", "plan requests answered by an identical one")),
      plan_ms_(registry.histogram("plan_ms", "planning time per request (ms)")),
      decompose_ms_(registry.histogram(
          "terrain_decompose_ms",
          "terrain decomposition time per map change, or robot off the known terrain (ms)")) {}

PlannerService::~PlannerService() { stop(); }

void PlannerService::start() {
  thread_ = std::thread([this] { loop(); });
}

void PlannerService::stop() {
  jobs_.close();
  if (thread_.joinable()) thread_.join();
  while (auto job = jobs_.pop()) (*job)->done(unavailable("the planner stopped"));
}

void PlannerService::setTerrain(Terrain terrain, uint64_t version) {
  std::lock_guard lock(mutex_);
  terrain_ = std::move(terrain);
  terrain_version_ = version;
}

void PlannerService::setRobotPose(const Pose& T_W_B, double stamp_s) {
  const Eigen::Vector3d x_W = T_W_B.rotation() * Eigen::Vector3d::UnitX();
  const planning::RobotState state{T_W_B.translation(), std::atan2(x_W.y(), x_W.x())};
  std::lock_guard lock(mutex_);
  robot_ = planning::RobotEstimate{state, stamp_s};
  const bool level =
      (T_W_B.rotation() * Eigen::Vector3d::UnitZ()).z() >= std::cos(kLevelFootprintTilt_rad);
  if (level && (stood_on_.empty() ||
                (stood_on_.back().position_W - state.position_W).norm() >= kFootprintSpacing_m))
    stood_on_.push_back(state);
}

void PlannerService::setUnseenStartRadius(double radius_m) {
  std::lock_guard lock(mutex_);
  unseen_start_radius_m_ = radius_m;
}

std::optional<planning::RobotEstimate> PlannerService::robot() const {
  std::lock_guard lock(mutex_);
  return robot_;
}

Status PlannerService::submit(const planning::PlanRequest& request, Done done) {
  std::lock_guard lock(mutex_);
  if (jobs_.size() >= kMaxQueuedPlans)
    return unavailable("the planner is busy (" + std::to_string(kMaxQueuedPlans) +
                       " plans queued); try again");
  if (!jobs_.push(std::make_shared<Job>(Job{request, std::move(done)})))
    return unavailable("the planner is stopped");
  return okStatus();
}

namespace {

bool sameRequest(const planning::PlanRequest& a, const planning::PlanRequest& b) {
  return a.start.position_W == b.start.position_W && a.start.theta_rad == b.start.theta_rad &&
         a.goal_W == b.goal_W && a.direction == b.direction &&
         a.goal_tolerance_m == b.goal_tolerance_m && a.aggressiveness == b.aggressiveness;
}

}  // namespace

void PlannerService::loop() {
  nameThisThread("fl-planner");
  lowerThisThreadPriority(kPlannerNice, "the planner");  // the map first on a busy machine
  while (auto job = jobs_.pop()) {
    const planning::PlanRequest& request = (*job)->request;
    Terrain terrain;
    uint64_t version = 0;
    std::vector<planning::RobotState> stood_on;
    double unseen_start_radius_m = 0;
    {
      std::lock_guard lock(mutex_);
      terrain = terrain_;
      version = terrain_version_;
      stood_on = stood_on_;
      unseen_start_radius_m = unseen_start_radius_m_;
    }
    if (!terrain) {
      failures_counter_.increment();
      (*job)->done(failedPrecondition("plan: there is no map yet"));
      continue;
    }
    // Re-decompose when the map changed, or when the robot stands off the terrain decomposed
    // and the ground it has stood on since would help (the footprints of a robot on known
    // terrain join at the next map change: a walk would otherwise re-decompose every 10 cm).
    const bool map_changed = version != planned_version_ || !decomposed_;
    const bool needs_footprints =
        stood_on.size() != planned_footprints_ &&
        planner_.terrain().regionAt(request.start.position_W, planner_.robot().max_stair_rise_m) <
            0;
    if (map_changed || needs_footprints) {
      std::vector<planning::TerrainPolygon> polygons = *terrain;
      if (unseen_start_radius_m > 0 && !stood_on.empty()) {
        polygons.push_back(planning::unseenStartPolygon(
            stood_on.front().position_W, unseen_start_radius_m + kUnseenStartOverlap_m,
            kUnseenStartId));
      }
      for (size_t k = 0; k < stood_on.size(); ++k) {
        polygons.push_back(planning::footprintPolygon(stood_on[k].position_W, stood_on[k].theta_rad,
                                                      planner_.robot(), kFootprintIdBase + k));
      }
      {
        metrics::ScopedTimer timer(decompose_ms_);
        planner_.setTerrain(polygons);
      }
      planned_version_ = version;
      planned_footprints_ = stood_on.size();
      decomposed_ = true;
      recent_.clear();
    }
    const auto cached = std::find_if(recent_.begin(), recent_.end(), [&](const auto& entry) {
      return sameRequest(entry.first, request);
    });
    if (cached != recent_.end()) {
      cache_hits_counter_.increment();
      (*job)->done(cached->second);
      continue;
    }
    StatusOr<planning::Plan> plan = planner_.plan(request);
    recent_.emplace_back(request, plan);
    if (recent_.size() > kRecentPlans) recent_.erase(recent_.begin());
    if (plan.ok()) {
      plans_counter_.increment();
      plan_ms_.record(plan->planning_ms);
    } else {
      failures_counter_.increment();
      log::info("plan request refused: {}", plan.status().message());
    }
    (*job)->done(std::move(plan));
  }
}

}  // namespace flatland::app
