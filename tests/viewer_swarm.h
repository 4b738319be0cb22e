// Many WebSocket viewers of a real flatland-server on one thread, for load tests and the load
// benchmark: each connects to /ws (flatland.v1), subscribes with its byte budget and view
// mode and reads every message, counting bytes and map deltas. They parse the envelope only
// and decode no geometry, so on a 2-core machine the load process leaves the CPU to the
// server as remote viewers would. A viewer that `reads` nothing after subscribing (with a
// tiny receive buffer) is the slow client the server must drop.
#pragma once

// clang-format off
#include <utility>  // before Boost.Asio: its awaitable.hpp uses std::exchange without it
// clang-format on
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "flatland/v1/flatland.pb.h"

namespace flatland::testing {

class ViewerSwarm {
 public:
  struct Spec {
    uint64_t budget_bytes_per_s = 0;  // 0: unlimited
    v1::ViewMode mode = v1::VIEW_MODE_HYBRID;
    bool reads = true;
  };
  struct Counters {
    std::atomic<uint64_t> bytes{0}, messages{0}, map_deltas{0}, largest_message{0};
    std::atomic<bool> connected{false}, closed{false};  // closed: by the server or an error
  };

  ViewerSwarm(int port, const std::vector<Spec>& specs) : port_(port) {
    for (const Spec& spec : specs) viewers_.push_back(std::make_unique<Viewer>(io_, spec));
  }
  ~ViewerSwarm() { stop(); }

  // Connects every viewer and runs them on one thread until stop().
  void start() {
    for (auto& viewer : viewers_) connect(*viewer);
    thread_ = std::thread([this] { io_.run(); });
  }
  void stop() {
    io_.stop();
    if (thread_.joinable()) thread_.join();
  }

  size_t size() const { return viewers_.size(); }
  const Spec& spec(size_t i) const { return viewers_[i]->spec; }
  const Counters& counters(size_t i) const { return viewers_[i]->counters; }
  std::vector<uint64_t> bytesPerViewer() const {
    std::vector<uint64_t> bytes;
    for (const auto& viewer : viewers_) bytes.push_back(viewer->counters.bytes.load());
    return bytes;
  }

 private:
  using Tcp = boost::asio::ip::tcp;
  struct Viewer {
    Viewer(boost::asio::io_context& io, Spec s) : spec(s), ws(io) {}
    Spec spec;
    boost::beast::websocket::stream<boost::beast::tcp_stream> ws;
    boost::beast::flat_buffer buffer;
    std::string subscribe_bytes;
    Counters counters;
  };

  void connect(Viewer& viewer) {
    auto& socket = boost::beast::get_lowest_layer(viewer.ws).socket();
    socket.open(Tcp::v4());
    // A slow client's tiny receive window fills after a few kilobytes, so the server's
    // writes stall soon instead of after the kernel's megabytes of buffer.
    if (!viewer.spec.reads) socket.set_option(boost::asio::socket_base::receive_buffer_size(4096));
    const Tcp::endpoint server(boost::asio::ip::make_address("127.0.0.1"),
                               static_cast<uint16_t>(port_));
    boost::beast::get_lowest_layer(viewer.ws).async_connect(
        server, [this, &viewer](boost::beast::error_code ec) {
          if (ec) return fail(viewer);
          handshake(viewer);
        });
  }

  void handshake(Viewer& viewer) {
    viewer.ws.set_option(boost::beast::websocket::stream_base::decorator(
        [](boost::beast::websocket::request_type& request) {
          request.set(boost::beast::http::field::sec_websocket_protocol, "flatland.v1");
        }));
    viewer.ws.binary(true);
    viewer.ws.read_message_max(64 << 20);
    viewer.ws.async_handshake(
        "127.0.0.1:" + std::to_string(port_), "/ws", [this, &viewer](boost::beast::error_code ec) {
          if (ec) return fail(viewer);
          viewer.counters.connected = true;
          v1::ClientMessage message;
          message.mutable_header()->set_seq(1);
          message.mutable_subscribe()->set_budget_bytes_per_s(viewer.spec.budget_bytes_per_s);
          message.mutable_subscribe()->set_view_mode(viewer.spec.mode);
          viewer.subscribe_bytes = message.SerializeAsString();
          viewer.ws.async_write(boost::asio::buffer(viewer.subscribe_bytes),
                                [this, &viewer](boost::beast::error_code write_ec, size_t) {
                                  if (write_ec) return fail(viewer);
                                  if (viewer.spec.reads) read(viewer);
                                });
        });
  }

  void read(Viewer& viewer) {
    viewer.ws.async_read(viewer.buffer, [this, &viewer](boost::beast::error_code ec, size_t bytes) {
      if (ec) return fail(viewer);
      v1::ServerMessage message;
      const auto data = viewer.buffer.data();
      if (message.ParseFromArray(data.data(), static_cast<int>(data.size())) &&
          message.has_map_delta()) {
        viewer.counters.map_deltas.fetch_add(1);
      }
      viewer.buffer.consume(viewer.buffer.size());
      viewer.counters.bytes.fetch_add(bytes);
      viewer.counters.messages.fetch_add(1);
      uint64_t largest = viewer.counters.largest_message.load();
      while (bytes > largest &&
             !viewer.counters.largest_message.compare_exchange_weak(largest, bytes)) {
      }
      read(viewer);
    });
  }

  static void fail(Viewer& viewer) { viewer.counters.closed = true; }

  int port_;
  boost::asio::io_context io_;
  std::vector<std::unique_ptr<Viewer>> viewers_;
  std::thread thread_;
};

}  // namespace flatland::testing
