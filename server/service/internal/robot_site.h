// One robot a server serves: what the process provides for it (its Backend) and the hub of its
// viewers. A robot's own server has one; a relay has one per robot it relays, which a viewer
// picks with ?robot=NAME.
#pragma once

#include "core/metrics.h"
#include "service/http_server.h"
#include "service/internal/hub.h"

namespace flatland::service::internal {

struct RobotSite {
  RobotSite(const ServiceConfig& config, Backend backend_in, metrics::Registry& registry)
      : backend(std::move(backend_in)), hub(config, backend, registry) {}
  RobotSite(const RobotSite&) = delete;
  RobotSite& operator=(const RobotSite&) = delete;

  Backend backend;
  Hub hub;  // refers to `backend`
};

}  // namespace flatland::service::internal
