#include "service/internal/ws_session.h"

#include <algorithm>
#include <cmath>

#include "core/log.h"
#include "protocol/header.h"
#include "service/internal/client_messages.h"
#include "service/internal/ws_accept.h"
#include "service/plan_proto.h"

namespace flatland::service::internal {
namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kTick = std::chrono::milliseconds(50);
constexpr size_t kMaxDeltaBytes = 256 << 10;

}  // namespace

WsSession::WsSession(PlainStream&& stream, ServerState& state, RobotSite& site)
    : WsSession(std::variant<PlainWs, TlsWs>(std::in_place_type<PlainWs>, std::move(stream)), state,
                site) {}

WsSession::WsSession(TlsStream&& stream, ServerState& state, RobotSite& site)
    : WsSession(std::variant<PlainWs, TlsWs>(std::in_place_type<TlsWs>, std::move(stream)), state,
                site) {}

WsSession::WsSession(std::variant<PlainWs, TlsWs> ws, ServerState& state, RobotSite& site)
    : ws_(std::move(ws)),
      state_(state),
      site_(site),
      id_(state.next_session_id++),
      timer_(withWs([](auto& ws) { return ws.get_executor(); })) {}

WsSession::~WsSession() { shutdown(); }

void WsSession::shutdown() {
  if (!open_) return;
  open_ = false;
  timer_.cancel();
  site_.hub.leave(id_);
  state_.ws_clients.set(state_.ws_clients.value() - 1);
}

void WsSession::run(UpgradeRequest request) {
  withWs([&](auto& ws) {
    acceptWebSocket(ws, std::move(request), "flatland.v1",
                    static_cast<size_t>(state_.config.max_message_bytes),
                    [self = shared_from_this()](beast::error_code ec) { self->onAccept(ec); });
  });
}

void WsSession::onAccept(beast::error_code ec) {
  if (ec) {
    log::warn("WebSocket handshake failed: {}", ec.message());
    return;
  }
  open_ = true;
  state_.ws_clients.set(state_.ws_clients.value() + 1);
  site_.hub.join(id_, shared_from_this());
  v1::ServerMessage hello;
  v1::Hello* h = hello.mutable_hello();
  h->set_server_version(site_.backend.server_version);
  h->set_protocol("flatland.v1");
  h->add_capabilities("map_stream");
  if (site_.backend.plan) h->add_capabilities("plan");
  if (!state_.config.control_token.empty() || site_.backend.teleop_forward.command)
    h->add_capabilities("teleop");
  if (site_.backend.camera) h->add_capabilities("camera");
  const streaming::BlockSource* streamer = site_.backend.streamer;
  h->set_map_version(streamer->version());
  h->set_cell_size_m(streamer->cellSizeM());
  h->set_block_cells(static_cast<uint32_t>(streamer->config().chunk_block_cells));
  v1::Limits* limits = h->mutable_limits();
  limits->set_max_message_bytes(static_cast<uint32_t>(state_.config.max_message_bytes));
  limits->set_max_budget_bytes_per_s(
      static_cast<uint64_t>(streamer->config().max_budget_bytes_per_s));
  limits->set_deadman_timeout_ms(static_cast<uint32_t>(state_.config.deadman_timeout_ms));
  limits->set_lease_heartbeat_ms(static_cast<uint32_t>(state_.config.deadman_timeout_ms / 2));
  send(hello);
  const auto now = Clock::now();
  next_pose_ = next_stats_ = now;
  read();
  tick();
}

void WsSession::read() {
  withWs([&](auto& ws) {
    ws.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, size_t bytes) {
      self->onRead(ec, bytes);
    });
  });
}

void WsSession::onRead(beast::error_code ec, size_t bytes) {
  if (ec) {
    if (ec == websocket::error::message_too_big) {
      state_.ws_bad_messages.increment();
      log::warn("WebSocket client {}: message over {} bytes, closing", id_,
                state_.config.max_message_bytes);
    }
    return shutdown();
  }
  state_.ws_messages_in.increment();
  v1::ClientMessage message;
  if (!withWs([](auto& ws) { return ws.got_binary(); })) {
    state_.ws_bad_messages.increment();
    sendError(v1::Error::CODE_INVALID_ARGUMENT,
              "flatland.v1 frames are binary protobuf ClientMessages, not text", 0);
  } else if (!message.ParseFromArray(buffer_.data().data(), static_cast<int>(bytes))) {
    state_.ws_bad_messages.increment();
    sendError(v1::Error::CODE_INVALID_ARGUMENT, "malformed ClientMessage (not protobuf)", 0);
  } else {
    handle(message);
  }
  buffer_.consume(buffer_.size());
  read();
}

void WsSession::sendError(v1::Error::Code code, const std::string& text, uint64_t request_seq) {
  v1::ServerMessage message;
  v1::Error* error = message.mutable_error();
  error->set_code(code);
  error->set_message(text);
  error->set_request_seq(request_seq);
  send(message);
}

void WsSession::handle(const v1::ClientMessage& message) {
  const uint64_t seq = message.header().seq();
  Status status;
  switch (message.body_case()) {
    case v1::ClientMessage::kSubscribe:
      return subscribe(message.subscribe(), seq);
    case v1::ClientMessage::kPlanRequest:
      status = site_.hub.plan(id_, message.plan_request(), seq);
      break;
    case v1::ClientMessage::kTeleop:
      status = site_.hub.teleop(id_, message.teleop(), seq);
      break;
    case v1::ClientMessage::BODY_NOT_SET:
      status = invalidArgument("ClientMessage has no body this server knows");
      break;
  }
  if (!status.ok()) {
    state_.ws_bad_messages.increment();
    post(errorMessage(status, seq));
  }
}

void WsSession::subscribe(const v1::Subscribe& subscribe, uint64_t seq) {
  if (!v1::ViewMode_IsValid(subscribe.view_mode())) {
    state_.ws_bad_messages.increment();
    return sendError(v1::Error::CODE_INVALID_ARGUMENT,
                     "subscribe: unknown view mode " + std::to_string(subscribe.view_mode()), seq);
  }
  streaming::BlockSource& streamer = *site_.backend.streamer;
  const v1::ViewMode mode = subscribe.view_mode() == v1::VIEW_MODE_UNSPECIFIED
                                ? v1::VIEW_MODE_HYBRID
                                : subscribe.view_mode();
  uint64_t budget = subscribe.budget_bytes_per_s();
  if (budget == 0) budget = static_cast<uint64_t>(streamer.config().default_budget_bytes_per_s);
  const auto cap = static_cast<uint64_t>(streamer.config().max_budget_bytes_per_s);
  if (cap > 0 && (budget == 0 || budget > cap)) budget = cap;
  const size_t max_delta =
      std::min(kMaxDeltaBytes, static_cast<size_t>(state_.config.max_message_bytes));
  if (!std::isfinite(subscribe.camera_rate_hz()) || subscribe.camera_rate_hz() < 0) {
    state_.ws_bad_messages.increment();
    return sendError(v1::Error::CODE_INVALID_ARGUMENT,
                     "subscribe: camera_rate_hz must be a rate >= 0, not " +
                         std::to_string(subscribe.camera_rate_hz()),
                     seq);
  }
  camera_rate_hz_ = std::min(subscribe.camera_rate_hz(), streamer.config().max_camera_rate_hz);
  next_camera_ = Clock::now();
  stream_.emplace(streamer, mode, budget, subscribe.have_version(), max_delta, Clock::now());
  pumpMap();
}

void WsSession::post(std::shared_ptr<const v1::ServerMessage> message) {
  net::post(timer_.get_executor(), [self = shared_from_this(), message = std::move(message)] {
    if (!self->open_) return;
    if (message->has_plan()) {
      // The path's waypoints half a block apart: every block near the path stays near one,
      // and ordering the map by distance costs a few points, not hundreds.
      const double spacing_m = 0.5 * self->site_.backend.streamer->cellSizeM() *
                               self->site_.backend.streamer->config().chunk_block_cells;
      self->focus_W_.clear();
      Eigen::Vector3d last_W = Eigen::Vector3d::Zero();
      for (const auto& segment : message->plan().segments()) {
        for (const auto& w : segment.waypoints()) {
          last_W = {w.x(), w.y(), w.z()};
          if (self->focus_W_.empty() || (last_W - self->focus_W_.back()).norm() >= spacing_m)
            self->focus_W_.push_back(last_W);
        }
      }
      if (!self->focus_W_.empty() && self->focus_W_.back() != last_W)
        self->focus_W_.push_back(last_W);  // the goal
    }
    self->send(*message);
  });
}

void WsSession::tick() {
  if (!open_) return;
  const auto now = Clock::now();
  if (writing_ &&
      now - write_started_ > std::chrono::milliseconds(state_.config.max_write_stall_ms)) {
    // It reads nothing (or too little): its queue stays coalesced, but a socket that stalls
    // a write this long would keep its buffers forever. Closing the socket ends the write.
    state_.ws_slow_clients_dropped.increment();
    log::warn("WebSocket client {}: a write stalled for over {} ms, dropping it as too slow", id_,
              state_.config.max_write_stall_ms);
    shutdown();
    beast::error_code ignored;
    withWs([&](auto& ws) { beast::get_lowest_layer(ws).socket().close(ignored); });
    return;
  }
  site_.hub.expire(now);
  const streaming::StreamingConfig& streaming = site_.backend.streamer->config();
  if (now >= next_pose_) {
    v1::ServerMessage message;
    *message.mutable_robot_state() = site_.hub.robotState();
    send(message);
    next_pose_ = now + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(1.0 / streaming.pose_rate_hz));
  }
  if (now >= next_stats_) {
    v1::ServerMessage message;
    v1::Stats* stats = message.mutable_stats();
    stats->set_map_version(site_.backend.streamer->version());
    if (site_.backend.status) {
      const nlohmann::json status = site_.backend.status();
      if (status.contains("map")) {
        stats->set_cells(status["map"].value("cells", 0u));
        stats->set_polygons(status["map"].value("polygons", 0u));
        stats->set_points(status["map"].value("points", uint64_t{0}));
      }
      // Frames per second since the previous Stats message.
      const int64_t frames = status.value("frames_processed", int64_t{0});
      const double elapsed_s = std::chrono::duration<double>(now - stats_at_).count();
      if (elapsed_s > 0 && frames >= frames_at_stats_)
        stats->set_frame_rate_hz(static_cast<double>(frames - frames_at_stats_) / elapsed_s);
      frames_at_stats_ = frames;
      stats_at_ = now;
    }
    for (const auto& [stage, summary] : state_.registry.histogramSummaries(metrics::kStageMetric)) {
      v1::StageTiming* timing = stats->add_stages();
      timing->set_stage(stage);
      timing->set_median_ms(summary.median);
      timing->set_p95_ms(summary.p95);
      timing->set_max_ms(summary.max);
    }
    stats->set_bytes_sent(bytes_sent_);
    send(message);
    next_stats_ = now + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(1.0 / streaming.stats_rate_hz));
  }
  sendCamera(now);
  sendHeld();
  pumpMap();
  timer_.expires_after(kTick);
  timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (!ec) self->tick();
  });
}

void WsSession::sendCamera(Clock::time_point now) {
  if (camera_rate_hz_ <= 0 || now < next_camera_ || !site_.backend.camera) return;
  next_camera_ = now + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(1.0 / camera_rate_hz_));
  const std::shared_ptr<const v1::CameraImage> image = site_.backend.camera();
  if (!image || image->frame_index() == camera_frame_sent_) return;
  camera_frame_sent_ = image->frame_index();
  v1::ServerMessage message;
  *message.mutable_camera_image() = *image;
  send(message);
}

void WsSession::sendHeld() {
  while (!held_.empty() && stream_ && stream_->extrasWithinBudget(Clock::now())) {
    const v1::ServerMessage message = std::move(held_.begin()->second);
    held_.erase(held_.begin());
    send(message);
  }
}

// Map deltas go out only when nothing else waits: a slow link keeps its blocks pending
// (coalesced by version) instead of queueing stale geometry.
void WsSession::pumpMap() {
  if (!stream_ || !queue_.empty()) return;
  std::vector<Eigen::Vector3d> focus = focus_W_;
  const v1::RobotState robot = site_.hub.robotState();
  if (robot.has_t_w_b()) {
    const auto& t = robot.t_w_b().translation();
    focus.emplace_back(t.x(), t.y(), t.z());
  }
  auto delta = stream_->next(Clock::now(), focus);
  if (!delta.ok()) {
    log::error("map stream to client {}: {}", id_, delta.status().message());
    return sendError(v1::Error::CODE_INTERNAL, delta.status().message(), 0);
  }
  if (!delta->has_value()) return;
  v1::ServerMessage message;
  *message.mutable_map_delta() = std::move(**delta);
  send(message);
}

void WsSession::send(const v1::ServerMessage& message) {
  if (!open_) return;
  // Robot states, stats, camera images and other clients' plans wait while a budgeted client's
  // budget is spent, the newest of each kind (answers to its own requests always go).
  const bool deferrable = message.has_robot_state() || message.has_stats() ||
                          message.has_camera_image() ||
                          (message.has_plan() && message.plan().request_seq() == 0);
  if (deferrable && stream_ && !stream_->extrasWithinBudget(Clock::now())) {
    held_[message.body_case()] = message;
    return;
  }
  v1::ServerMessage stamped = message;
  protocol::stampHeader(*stamped.mutable_header(), ++seq_);
  auto bytes = std::make_shared<std::string>();
  stamped.SerializeToString(bytes.get());
  if (deferrable && stream_) stream_->onExtraSent(bytes->size(), Clock::now());
  const auto body = stamped.body_case();
  // Coalesce: a newer robot state, stats or camera image replaces one still waiting (not in
  // flight).
  if (body == v1::ServerMessage::kRobotState || body == v1::ServerMessage::kStats ||
      body == v1::ServerMessage::kCameraImage) {
    for (size_t i = writing_ ? 1 : 0; i < queue_.size(); ++i) {
      if (queue_[i].body != body) continue;
      queued_bytes_ -= queue_[i].bytes->size();
      queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
  }
  queued_bytes_ += bytes->size();
  queue_.push_back({std::move(bytes), body});
  if (queued_bytes_ > static_cast<size_t>(state_.config.max_send_queue_bytes)) {
    state_.ws_slow_clients_dropped.increment();
    log::warn("WebSocket client {}: {} bytes queued, dropping it as too slow", id_, queued_bytes_);
    return close(websocket::close_code::policy_error, "send queue over its limit");
  }
  write();
}

void WsSession::write() {
  if (writing_ || queue_.empty()) return;
  writing_ = true;
  write_started_ = Clock::now();
  withWs([&](auto& ws) {
    ws.async_write(net::buffer(*queue_.front().bytes),
                   [self = shared_from_this()](beast::error_code ec, size_t bytes) {
                     self->writing_ = false;
                     if (ec) return;  // the read side sees the failure and cleans up
                     self->state_.ws_bytes_out.increment(static_cast<int64_t>(bytes));
                     self->bytes_sent_ += bytes;
                     if (self->stream_) self->stream_->onSent(bytes, Clock::now());
                     self->queued_bytes_ -= self->queue_.front().bytes->size();
                     self->queue_.pop_front();
                     self->write();
                     self->pumpMap();
                   });
  });
}

void WsSession::close(websocket::close_code code, const std::string& reason) {
  if (!open_) return;
  shutdown();
  withWs([&](auto& ws) {
    ws.async_close({code, reason}, [self = shared_from_this()](beast::error_code) {});
  });
}

}  // namespace flatland::service::internal
