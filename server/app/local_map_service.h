// protocol::MapService in the server's own process: the map as a client stream from the
// streamer would deliver it, plans from the planner thread, the pipeline's status. The same
// contract as flatland::client::Client, without the network (and without the teleop lease:
// whoever runs inside the server process already controls the robot).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/planner_service.h"
#include "protocol/map_service.h"
#include "streaming/map_streamer.h"

namespace flatland::app {

class LocalMapService : public protocol::MapService {
 public:
  LocalMapService(streaming::MapStreamer& streamer, PlannerService& planner,
                  std::function<nlohmann::json()> status);

  Status syncMap(v1::ViewMode mode, std::chrono::milliseconds timeout) override;
  const protocol::MapReplica& map() const override { return map_; }
  StatusOr<v1::Plan> requestPlan(const Eigen::Vector3d& goal_W, double aggressiveness,
                                 std::chrono::milliseconds timeout) override;
  StatusOr<std::string> status() override;

 private:
  streaming::MapStreamer& streamer_;
  PlannerService& planner_;
  std::function<nlohmann::json()> status_;
  protocol::MapReplica map_;
  std::optional<streaming::ClientStream> stream_;
};

}  // namespace flatland::app
