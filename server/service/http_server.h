// The HTTP front end of flatland-server (Boost.Beast): GET /api/v1/status (JSON),
// POST /api/v1/plan (JSON in and out, see plan_json.h), GET /metrics (Prometheus text) and the
// built web UI from `static_dir`. It runs its own io_context thread; handlers never block on
// the pipeline: plans are computed elsewhere and answered when they are done.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/metrics.h"
#include "core/status.h"
#include "service/service_config.h"

namespace flatland::service {

class HttpServer {
 public:
  // `status_provider` fills the body of GET /api/v1/status; it is called on the server thread.
  using StatusProvider = std::function<nlohmann::json()>;
  // Takes a parsed POST /api/v1/plan body and calls `reply` exactly once, from any thread,
  // with the plan JSON or the Status naming what was wrong (InvalidArgument: 400,
  // FailedPrecondition: 422, Unavailable / ResourceExhausted: 503).
  using PlanHandler =
      std::function<void(nlohmann::json body, std::function<void(StatusOr<nlohmann::json>)> reply)>;

  HttpServer(ServiceConfig config, metrics::Registry& registry, StatusProvider status_provider = {},
             PlanHandler plan_handler = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving. Fails with Unavailable when the address cannot be bound.
  Status start();
  // Stops accepting, closes connections and joins the thread. Idempotent.
  void stop();
  // The bound port (useful with port 0, which picks a free one).
  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Maps a request target to a file under `root`, or NotFound/InvalidArgument when the target
// escapes the root ("..", absolute paths, NUL) or names nothing. "/" maps to index.html.
StatusOr<std::string> resolveStaticPath(const std::string& root, std::string_view target);

}  // namespace flatland::service
