// The operations of a Flatland map service, the same whether the service runs in this process
// (app::LocalMapService, on the server's own streamer and planner) or across the network
// (flatland::client::Client): a tool written against MapService runs against either.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <optional>
#include <string>

#include "core/status.h"
#include "flatland/v1/flatland.pb.h"
#include "protocol/map_replica.h"

namespace flatland::protocol {

class MapService {
 public:
  virtual ~MapService() = default;

  // Brings map() to the service's current map version in `mode` (schematic: every polygon;
  // hybrid; actual: every point). Unavailable when that takes longer than `timeout`.
  virtual Status syncMap(v1::ViewMode mode, std::chrono::milliseconds timeout) = 0;
  // The local copy of the map, as of the last syncMap().
  virtual const MapReplica& map() const = 0;

  // A plan from the robot's pose to `goal_W` (frame W, metres). The refusal as a Status
  // (InvalidArgument for a bad goal or aggressiveness, FailedPrecondition without a robot
  // pose or map); a plan that found no path as a Plan with that status.
  virtual StatusOr<v1::Plan> requestPlan(const Eigen::Vector3d& goal_W, double aggressiveness,
                                         std::chrono::milliseconds timeout) = 0;

  // The server status (the JSON of GET /api/v1/status).
  virtual StatusOr<std::string> status() = 0;
};

}  // namespace flatland::protocol
