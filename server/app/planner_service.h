// The planner thread of flatland-server (docs/design.md, "Data flow and threads"): plans requests
// from the HTTP API and the WebSocket teleop on the newest map the mapper published, from
// the robot's pose. The terrain includes the footprints of the poses the robot has stood on,
// which its own cameras never see, and the ring around its first pose they could not see; it is
// decomposed again only when the map changed, or the robot stands off the decomposed terrain on
// ground it has stood on since. Requests queue (bounded); a full queue is refused. An identical
// request on the same terrain gets the same answer (the last few plans are kept), so every client
// asking the same question, over REST or WebSocket, sees the same plan.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "core/bounded_queue.h"
#include "core/metrics.h"
#include "core/pose.h"
#include "planning/multi_region_planner.h"

namespace flatland::app {

class PlannerService {
 public:
  using Terrain = std::shared_ptr<const std::vector<planning::TerrainPolygon>>;
  using Done = std::function<void(StatusOr<planning::Plan>)>;

  PlannerService(planning::RobotProfile robot, planning::PlanningConfig config,
                 metrics::Registry& registry);
  ~PlannerService();

  void start();
  void stop();  // idempotent; pending requests get Unavailable

  // A new map version (from the mapper thread).
  void setTerrain(Terrain terrain, uint64_t version);
  // The robot base's pose T_W_B, estimated from the frame of source time `stamp_s` (from the
  // frontend thread).
  void setRobotPose(const Pose& T_W_B, double stamp_s);
  // Its camera sees no ground nearer than `radius_m` to the base (any thread): the ground
  // around its first pose is taken to reach that far, so that its first plan can leave the
  // ring it could not see (it stands on ground, and sees the ground go on beyond).
  void setUnseenStartRadius(double radius_m);
  std::optional<planning::RobotEstimate> robot() const;

  // Queues `request`; `done` runs on the planner thread. Unavailable when the queue is full
  // or the service is stopped.
  Status submit(const planning::PlanRequest& request, Done done);

 private:
  struct Job {
    planning::PlanRequest request;
    Done done;
  };
  void loop();

  planning::MultiRegionPlanner planner_;  // planner thread only
  BoundedQueue<std::shared_ptr<Job>> jobs_{8};
  std::thread thread_;
  mutable std::mutex mutex_;
  Terrain terrain_;
  uint64_t terrain_version_ = 0, planned_version_ = 0;
  size_t planned_footprints_ = 0;
  bool decomposed_ = false;
  std::optional<planning::RobotEstimate> robot_;
  std::vector<planning::RobotState> stood_on_;  // decimated base poses, where it stood level
  double unseen_start_radius_m_ = 0;
  static constexpr size_t kRecentPlans = 8;
  std::vector<std::pair<planning::PlanRequest, StatusOr<planning::Plan>>>
      recent_;  // planner thread
  metrics::Counter& plans_counter_;
  metrics::Counter& failures_counter_;
  metrics::Counter& cache_hits_counter_;
  metrics::Histogram& plan_ms_;
  metrics::Histogram& decompose_ms_;
};

}  // namespace flatland::app
