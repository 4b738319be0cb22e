#include "service/internal/foxglove_session.h"

#include <algorithm>
#include <cstring>

#include "core/log.h"
#include "service/internal/foxglove_scene.h"

namespace flatland::service::internal {
namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kTick = std::chrono::milliseconds(50);
constexpr size_t kMaxBlocksPerUpdate = 32;
constexpr auto kSurfelsPeriod = std::chrono::seconds(1);
constexpr uint8_t kMessageDataOpcode = 1;
constexpr int kStatusWarning = 1, kStatusError = 2;

bool isUint32(const nlohmann::json& value) {
  return value.is_number_unsigned() && value.get<uint64_t>() <= UINT32_MAX;
}

}  // namespace

FoxgloveSession::FoxgloveSession(PlainStream&& stream, ServerState& state)
    : FoxgloveSession(std::variant<PlainWs, TlsWs>(std::in_place_type<PlainWs>, std::move(stream)),
                      state) {}

FoxgloveSession::FoxgloveSession(TlsStream&& stream, ServerState& state)
    : FoxgloveSession(std::variant<PlainWs, TlsWs>(std::in_place_type<TlsWs>, std::move(stream)),
                      state) {}

FoxgloveSession::FoxgloveSession(std::variant<PlainWs, TlsWs> ws, ServerState& state)
    : ws_(std::move(ws)),
      state_(state),
      timer_(withWs([](auto& ws) { return ws.get_executor(); })) {}

FoxgloveSession::~FoxgloveSession() { shutdown(); }

void FoxgloveSession::shutdown() {
  if (!open_) return;
  open_ = false;
  timer_.cancel();
  state_.foxglove_clients.set(state_.foxglove_clients.value() - 1);
}

void FoxgloveSession::run(UpgradeRequest request) {
  withWs([&](auto& ws) {
    acceptWebSocket(ws, std::move(request), kSubprotocol,
                    static_cast<size_t>(state_.config.max_message_bytes),
                    [self = shared_from_this()](beast::error_code ec) { self->onAccept(ec); });
  });
}

void FoxgloveSession::onAccept(beast::error_code ec) {
  if (ec) {
    log::warn("Foxglove WebSocket handshake failed: {}", ec.message());
    return;
  }
  open_ = true;
  state_.foxglove_clients.set(state_.foxglove_clients.value() + 1);
  const auto started = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  sendText({{"op", "serverInfo"},
            {"name", "flatland-server " + state_.local().backend.server_version},
            {"capabilities", nlohmann::json::array()},
            {"supportedEncodings", nlohmann::json::array()},
            {"metadata", nlohmann::json::object()},
            {"sessionId", std::to_string(started.count())}});
  sendText(advertisement());
  read();
  tick();
}

nlohmann::json FoxgloveSession::advertisement() const {
  nlohmann::json channels = nlohmann::json::array();
  const auto channel = [&](Channel id, const char* topic,
                           const google::protobuf::Descriptor& type) {
    channels.push_back({{"id", id},
                        {"topic", topic},
                        {"encoding", "protobuf"},
                        {"schemaName", type.full_name()},
                        {"schema", foxgloveSchemaBase64(type)},
                        {"schemaEncoding", "protobuf"}});
  };
  channel(kMap, "/flatland/map", *foxglove::SceneUpdate::descriptor());
  channel(kSurfels, "/flatland/surfels", *foxglove::PointCloud::descriptor());
  channel(kTransforms, "/tf", *foxglove::FrameTransform::descriptor());
  channel(kPlan, "/flatland/plan", *foxglove::SceneUpdate::descriptor());
  if (state_.local().backend.camera)
    channel(kCamera, "/flatland/camera", *foxglove::CompressedImage::descriptor());
  return {{"op", "advertise"}, {"channels", std::move(channels)}};
}

void FoxgloveSession::read() {
  withWs([&](auto& ws) {
    ws.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, size_t bytes) {
      self->onRead(ec, bytes);
    });
  });
}

void FoxgloveSession::onRead(beast::error_code ec, size_t bytes) {
  if (ec) {
    if (ec == websocket::error::message_too_big) {
      state_.ws_bad_messages.increment();
      log::warn("Foxglove client: message over {} bytes, closing", state_.config.max_message_bytes);
    }
    return shutdown();
  }
  state_.ws_messages_in.increment();
  if (withWs([](auto& ws) { return ws.got_binary(); })) {
    state_.ws_bad_messages.increment();
    sendStatus(kStatusError,
               "binary client messages need the clientPublish capability, which this server "
               "does not offer");
  } else {
    handle(std::string(static_cast<const char*>(buffer_.data().data()), bytes));
  }
  buffer_.consume(buffer_.size());
  read();
}

void FoxgloveSession::handle(const std::string& text) {
  const nlohmann::json message = nlohmann::json::parse(text, nullptr, false);
  if (message.is_discarded() || !message.is_object() || !message.contains("op") ||
      !message["op"].is_string()) {
    state_.ws_bad_messages.increment();
    return sendStatus(kStatusError, "a client message must be a JSON object with a string \"op\"");
  }
  const std::string op = message["op"];
  if (op == "subscribe") return subscribe(message.value("subscriptions", nlohmann::json()));
  if (op == "unsubscribe") return unsubscribe(message.value("subscriptionIds", nlohmann::json()));
  state_.ws_bad_messages.increment();
  sendStatus(kStatusWarning, "op \"" + op +
                                 "\" is not supported: this server has no capabilities beyond "
                                 "subscribe and unsubscribe");
}

void FoxgloveSession::subscribe(const nlohmann::json& subscriptions) {
  if (!subscriptions.is_array()) {
    state_.ws_bad_messages.increment();
    return sendStatus(kStatusError, "subscribe: \"subscriptions\" must be an array");
  }
  for (const nlohmann::json& s : subscriptions) {
    if (!s.is_object() || !isUint32(s.value("id", nlohmann::json())) ||
        !isUint32(s.value("channelId", nlohmann::json()))) {
      state_.ws_bad_messages.increment();
      sendStatus(kStatusError,
                 "subscribe: each subscription needs integer \"id\" and \"channelId\"");
      continue;
    }
    const uint32_t id = s["id"], channel = s["channelId"];
    const bool known = channel >= kMap && channel <= kCamera &&
                       (channel != kCamera || static_cast<bool>(state_.local().backend.camera));
    if (!known) {
      state_.ws_bad_messages.increment();
      sendStatus(kStatusError, "subscribe: no channel " + std::to_string(channel));
      continue;
    }
    const bool taken = std::any_of(subscription_of_channel_.begin(), subscription_of_channel_.end(),
                                   [&](const auto& entry) { return entry.second == id; });
    if (taken) {
      state_.ws_bad_messages.increment();
      sendStatus(kStatusError, "subscribe: subscription id " + std::to_string(id) + " is in use");
      continue;
    }
    subscription_of_channel_[channel] = id;
    // A new subscription starts from the channel's whole current state.
    if (channel == kMap) {
      map_since_ = 0;
      pending_blocks_.clear();
    }
    if (channel == kSurfels) surfels_version_.reset(), surfels_sent_at_ = {};
    if (channel == kPlan) plan_sent_.reset(), sendPlan();  // its current plan, or none
    if (channel == kCamera) camera_stamp_s_ = -1;
  }
}

void FoxgloveSession::unsubscribe(const nlohmann::json& ids) {
  if (!ids.is_array()) {
    state_.ws_bad_messages.increment();
    return sendStatus(kStatusError, "unsubscribe: \"subscriptionIds\" must be an array");
  }
  for (const nlohmann::json& id : ids) {
    const auto it = std::find_if(subscription_of_channel_.begin(), subscription_of_channel_.end(),
                                 [&](const auto& entry) { return id == entry.second; });
    if (it == subscription_of_channel_.end()) {
      state_.ws_bad_messages.increment();
      sendStatus(kStatusWarning, "unsubscribe: no subscription " + id.dump());
      continue;
    }
    subscription_of_channel_.erase(it);
  }
}

void FoxgloveSession::tick() {
  if (!open_) return;
  const Clock::time_point now = Clock::now();
  if (writing_ &&
      now - write_started_ > std::chrono::milliseconds(state_.config.max_write_stall_ms)) {
    state_.ws_slow_clients_dropped.increment();
    log::warn("Foxglove client: a write stalled for over {} ms, dropping it as too slow",
              state_.config.max_write_stall_ms);
    return close(websocket::close_code::policy_error, "write stalled");
  }
  const auto stamp = foxgloveTime(std::chrono::system_clock::now());
  const double pose_rate_hz = state_.local().backend.scene->config().pose_rate_hz;
  if (subscribed(kTransforms) && queue_.size() < 2 &&
      now - transform_sent_at_ >= std::chrono::duration<double>(1 / pose_rate_hz)) {
    const v1::RobotState robot = state_.local().hub.robotState();
    if (robot.has_t_w_b()) {
      sendMessage(kTransforms, foxgloveRobotTransform(robot.t_w_b(), stamp));
      transform_sent_at_ = now;
    }
  }
  if (subscribed(kPlan)) sendPlan();
  if (subscribed(kCamera) && queue_.size() < 2) {
    const auto image = state_.local().backend.camera();
    if (image && image->stamp_s() != camera_stamp_s_) {
      camera_stamp_s_ = image->stamp_s();
      sendMessage(kCamera, foxgloveCameraImage(*image, stamp));
    }
  }
  pumpMap();
  timer_.expires_after(kTick);
  timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (!ec) self->tick();
  });
}

void FoxgloveSession::pumpMap() {
  if (!open_ || !queue_.empty()) return;
  if (subscribed(kMap)) sendMapBlocks();
  if (subscribed(kSurfels)) sendSurfels(Clock::now());
}

// Blocks go out only when nothing else waits: a slow client's blocks stay pending, each sent
// at its version then, instead of queueing stale geometry.
void FoxgloveSession::sendMapBlocks() {
  const streaming::MapStreamer& streamer = *state_.local().backend.scene;
  const streaming::BlockChanges changes = streamer.changedBlocks(map_since_);
  pending_blocks_.insert(changes.blocks.begin(), changes.blocks.end());
  map_since_ = changes.version;
  if (!queue_.empty() || pending_blocks_.empty()) return;
  std::vector<CellKey> blocks(pending_blocks_.begin(), pending_blocks_.end());
  const v1::RobotState robot = state_.local().hub.robotState();
  const Eigen::Vector3d focus_W(robot.t_w_b().translation().x(), robot.t_w_b().translation().y(),
                                robot.t_w_b().translation().z());
  const auto distance = [&](const CellKey& b) {
    return (streamer.blockCenterW(b) - focus_W).squaredNorm();
  };
  const size_t count = std::min(blocks.size(), kMaxBlocksPerUpdate);
  std::partial_sort(blocks.begin(), blocks.begin() + static_cast<std::ptrdiff_t>(count),
                    blocks.end(),
                    [&](const CellKey& a, const CellKey& b) { return distance(a) < distance(b); });
  const auto stamp = foxgloveTime(std::chrono::system_clock::now());
  foxglove::SceneUpdate update;
  for (size_t i = 0; i < count; ++i) {
    pending_blocks_.erase(blocks[i]);
    const auto content = streamer.blockContent(blocks[i], v1::VIEW_MODE_SCHEMATIC);
    if (content.cells.empty()) {
      foxglove::SceneEntityDeletion* deletion = update.add_deletions();
      *deletion->mutable_timestamp() = stamp;
      deletion->set_type(foxglove::SceneEntityDeletion::MATCHING_ID);
      deletion->set_id(foxgloveBlockId(blocks[i]));
    } else {
      *update.add_entities() =
          foxgloveBlockEntity(blocks[i], content.cells, changes.version, stamp);
    }
  }
  sendMessage(kMap, update);
}

// The whole map's surfels in one cloud (a Foxglove panel shows a topic's latest message), at
// most once per kSurfelsPeriod while the map changes.
void FoxgloveSession::sendSurfels(Clock::time_point now) {
  const streaming::MapStreamer& streamer = *state_.local().backend.scene;
  if (!queue_.empty() || now - surfels_sent_at_ < kSurfelsPeriod) return;
  const streaming::BlockChanges all = streamer.changedBlocks(0);
  if (surfels_version_ == all.version) return;
  std::vector<protocol::CellContent> cells;
  for (const CellKey& block : all.blocks) {
    auto content = streamer.blockContent(block, v1::VIEW_MODE_ACTUAL);
    std::move(content.cells.begin(), content.cells.end(), std::back_inserter(cells));
  }
  surfels_version_ = all.version;
  surfels_sent_at_ = now;
  sendMessage(kSurfels, foxgloveSurfelCloud(cells, foxgloveTime(std::chrono::system_clock::now())));
}

void FoxgloveSession::sendPlan() {
  const auto plan = state_.local().hub.latestPlan();
  if (plan_sent_ && *plan_sent_ == plan) return;
  plan_sent_ = plan;
  sendMessage(kPlan, foxglovePlanUpdate(plan ? &plan->plan() : nullptr,
                                        foxgloveTime(std::chrono::system_clock::now())));
}

void FoxgloveSession::sendStatus(int level, const std::string& text) {
  log::info("Foxglove client: {}", text);
  sendText({{"op", "status"}, {"level", level}, {"message", text}});
}

void FoxgloveSession::sendText(const nlohmann::json& message) { enqueue(message.dump(), true); }

// MESSAGE_DATA: opcode, subscription id (uint32), receive time (uint64 ns), payload; integers
// little-endian.
void FoxgloveSession::sendMessage(Channel channel, const google::protobuf::Message& message) {
  const auto subscription = subscription_of_channel_.find(channel);
  if (subscription == subscription_of_channel_.end()) return;
  const uint32_t id = subscription->second;
  const uint64_t now_ns =
      static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::system_clock::now().time_since_epoch())
                                .count());
  std::string bytes(1 + 4 + 8, '\0');
  bytes[0] = static_cast<char>(kMessageDataOpcode);
  for (int i = 0; i < 4; ++i) bytes[1 + i] = static_cast<char>((id >> (8 * i)) & 0xff);
  for (int i = 0; i < 8; ++i) bytes[5 + i] = static_cast<char>((now_ns >> (8 * i)) & 0xff);
  message.AppendToString(&bytes);
  enqueue(std::move(bytes), false);
}

void FoxgloveSession::enqueue(std::string bytes, bool text) {
  if (!open_) return;
  queued_bytes_ += bytes.size();
  queue_.push_back({std::move(bytes), text});
  if (queued_bytes_ > static_cast<size_t>(state_.config.max_send_queue_bytes)) {
    state_.ws_slow_clients_dropped.increment();
    log::warn("Foxglove client: {} bytes queued, dropping it as too slow", queued_bytes_);
    return close(websocket::close_code::policy_error, "send queue over its limit");
  }
  write();
}

void FoxgloveSession::write() {
  if (writing_ || queue_.empty()) return;
  writing_ = true;
  write_started_ = Clock::now();
  withWs([&](auto& ws) {
    ws.text(queue_.front().text);
    ws.async_write(net::buffer(queue_.front().bytes),
                   [self = shared_from_this()](beast::error_code ec, size_t bytes) {
                     self->writing_ = false;
                     if (ec) return;  // the read side sees the failure and cleans up
                     self->state_.ws_bytes_out.increment(static_cast<int64_t>(bytes));
                     self->queued_bytes_ -= self->queue_.front().bytes.size();
                     self->queue_.pop_front();
                     self->write();
                     self->pumpMap();
                   });
  });
}

void FoxgloveSession::close(websocket::close_code code, const std::string& reason) {
  if (!open_) return;
  shutdown();
  withWs([&](auto& ws) {
    ws.async_close({code, reason}, [self = shared_from_this()](beast::error_code) {});
  });
}

}  // namespace flatland::service::internal
