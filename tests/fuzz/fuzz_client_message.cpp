// libFuzzer target: ClientMessage decoding and handling by the real server. The process runs
// flatland-server's pieces (a map from the real mapper, the map streamer, the planner and the
// HttpServer serving them on loopback) and holds one WebSocket
// connection with the control token; every input is sent as one binary frame, followed by a
// body-less ClientMessage whose error reply marks that the input has been handled. A crash,
// a sanitizer report or a hang in the server is a finding; a closed connection is reopened.
// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <google/protobuf/stubs/logging.h>
#include <yaml-cpp/yaml.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <filesystem>
#include <memory>

#include "app/app_config.h"
#include "app/planner_service.h"
#include "app/terrain_snapshot.h"
#include "fuzz_support.h"
#include "service/http_server.h"

namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using namespace flatland;

constexpr uint64_t kSyncSeq = 0xF1A7;
constexpr const char* kControlToken = "fuzz-control-token";  // the seeds' teleop token

std::string source(const std::string& relative) {
  return (std::filesystem::path(FLATLAND_SOURCE_DIR) / relative).string();
}

class Server {
 public:
  Server() {
    flatland::fuzz::scratchDir();              // quiet logs from here on
    google::protobuf::SetLogHandler(nullptr);  // and protobuf's per-message complaints
    auto config = app::loadAppConfig(source("config/default.yaml"), {});
    if (!config.ok()) abort();
    auto robot = planning::loadRobotProfile(source(config->planning.robot_profile));
    if (!robot.ok()) abort();
    planner_ = std::make_unique<app::PlannerService>(*robot, config->planning, registry_);
    streamer_ =
        std::make_unique<streaming::MapStreamer>(config->streaming, config->mapping.cell_size_m,
                                                 std::vector<Label>{Label::kGround, Label::kLevel});
    // The real mapper on one keyframe of ground with a raised level and a wall (no renderer:
    // under the fuzzer's instrumentation it would take a minute).
    mapping::PolygonMap map(config->mapping);
    std::vector<Eigen::Vector3f> points_W;
    for (float x = 0; x < 4; x += 0.02f) {
      for (float y = -2; y < 2; y += 0.02f) {
        points_W.emplace_back(x, y, x > 2.5f && y > 0 ? 0.15f : 0.0f);
        if (x < 0.3f) points_W.emplace_back(4.0f, y, x * 5);  // the wall, 1.5 m high
      }
    }
    map.integrate(mapping::Keyframe{1, Pose(), points_W, {}, 0});
    streamer_->publish(map.version(), streaming::changedCells(map, 0));
    planner_->setTerrain(
        std::make_shared<const std::vector<planning::TerrainPolygon>>(app::terrainOf(map)),
        map.version());
    planner_->setRobotPose(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.5, 0, 0)), 0);
    planner_->start();

    service::ServiceConfig service = config->service;
    service.port = 0;
    service.control_token = kControlToken;
    service.max_message_bytes = 1 << 16;
    service::Backend backend;
    backend.server_version = "fuzz";
    backend.plan = [this](const planning::PlanRequest& request, service::Backend::PlanDone done) {
      return planner_->submit(request, std::move(done));
    };
    backend.robot = [this] { return planner_->robot(); };
    backend.streamer = streamer_.get();
    server_ = std::make_unique<service::HttpServer>(service, registry_, std::move(backend));
    if (!server_->start().ok()) abort();
  }

  // Sends `bytes` as one binary frame and waits until the server has handled it.
  void send(const std::string& bytes) {
    if (!ws_ && !connect()) return;
    beast::error_code ec;
    ws_->binary(true);
    ws_->write(net::buffer(bytes), ec);
    v1::ClientMessage sync;
    sync.mutable_header()->set_seq(kSyncSeq);
    if (!ec) ws_->write(net::buffer(sync.SerializeAsString()), ec);
    while (!ec) {
      beast::flat_buffer buffer;
      ws_->read(buffer, ec);
      v1::ServerMessage reply;
      if (!ec && reply.ParseFromString(beast::buffers_to_string(buffer.data())) &&
          reply.has_error() && reply.error().request_seq() == kSyncSeq) {
        return;
      }
    }
    ws_.reset();  // the server closed the connection (a message it refuses to read): reopen
  }

 private:
  bool connect() {
    ws_ = std::make_unique<websocket::stream<beast::tcp_stream>>(io_);
    beast::error_code ec;
    beast::get_lowest_layer(*ws_).connect(
        {net::ip::make_address("127.0.0.1"), static_cast<uint16_t>(server_->port())}, ec);
    ws_->set_option(websocket::stream_base::decorator([](websocket::request_type& r) {
      r.set(beast::http::field::sec_websocket_protocol, "flatland.v1");
    }));
    if (!ec) {
      ws_->async_handshake("127.0.0.1", "/ws", [&ec](beast::error_code e) { ec = e; });
      io_.restart();
      io_.run();
    }
    if (ec) ws_.reset();
    return ws_ != nullptr;
  }

  metrics::Registry registry_;
  std::unique_ptr<app::PlannerService> planner_;
  std::unique_ptr<streaming::MapStreamer> streamer_;
  std::unique_ptr<service::HttpServer> server_;
  net::io_context io_;
  std::unique_ptr<websocket::stream<beast::tcp_stream>> ws_;
};

Server* server = nullptr;  // lives as long as the fuzzing process

}  // namespace

// The server starts before the first input, outside the per-input timeout.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  server = new Server;
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  server->send(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}
