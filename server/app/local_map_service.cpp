#include "app/local_map_service.h"

#include <future>

#include "service/plan_proto.h"

namespace flatland::app {

LocalMapService::LocalMapService(streaming::MapStreamer& streamer, PlannerService& planner,
                                 std::function<nlohmann::json()> status)
    : streamer_(streamer), planner_(planner), status_(std::move(status)) {}

Status LocalMapService::syncMap(v1::ViewMode mode, std::chrono::milliseconds timeout) {
  const auto deadline = streaming::Clock::now() + timeout;
  if (!stream_ || stream_->mode() != mode) {
    map_ = protocol::MapReplica();
    stream_.emplace(streamer_, mode, 0, 0, size_t{1} << 20, streaming::Clock::now());
  }
  for (;;) {
    ASSIGN_OR_RETURN(std::optional<v1::MapDelta> delta, stream_->next(streaming::Clock::now(), {}));
    if (!delta) return okStatus();
    RETURN_IF_ERROR(map_.apply(*delta));
    if (streaming::Clock::now() > deadline)
      return unavailable("map not synchronised within " + std::to_string(timeout.count()) + " ms");
  }
}

StatusOr<v1::Plan> LocalMapService::requestPlan(const Eigen::Vector3d& goal_W,
                                                double aggressiveness,
                                                std::chrono::milliseconds timeout) {
  v1::PlanRequest request;
  request.mutable_goal()->set_x(goal_W.x());
  request.mutable_goal()->set_y(goal_W.y());
  request.mutable_goal()->set_z(goal_W.z());
  request.set_aggressiveness(aggressiveness);
  const std::optional<planning::RobotEstimate> robot = planner_.robot();
  ASSIGN_OR_RETURN(
      planning::PlanRequest converted,
      service::planRequestFromProto(request, robot ? std::optional(robot->state) : std::nullopt));
  auto promise = std::make_shared<std::promise<StatusOr<planning::Plan>>>();
  auto future = promise->get_future();
  RETURN_IF_ERROR(planner_.submit(converted, [promise](StatusOr<planning::Plan> plan) {
    promise->set_value(std::move(plan));
  }));
  if (future.wait_for(timeout) != std::future_status::ready)
    return unavailable("no plan within " + std::to_string(timeout.count()) + " ms");
  return service::planOutcomeToProto(future.get());
}

StatusOr<std::string> LocalMapService::status() {
  if (!status_) return unavailable("this service has no status");
  return status_().dump(2) + "\n";
}

}  // namespace flatland::app
