#include "relay/server_relay.h"

#include <algorithm>

#include "core/log.h"
#include "core/threads.h"
#include "flatland/nats/v1/relay.pb.h"
#include "relay/nats_client.h"
#include "relay/plan_job.h"

namespace flatland::relay {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kRetry = std::chrono::seconds(1);  // after a failed put
// A relay viewer that sent no teleop command for this long has gone with its relay (one that
// leaves says so); far beyond the lease and deadman timeouts, which stop the robot first.
constexpr auto kRemoteSessionIdle = std::chrono::seconds(60);
constexpr std::array<v1::ViewMode, 3> kModes = {v1::VIEW_MODE_SCHEMATIC, v1::VIEW_MODE_ACTUAL,
                                                v1::VIEW_MODE_HYBRID};

Clock::duration period(double rate_hz) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
}

v1::CellId cellId(const CellKey& key) {
  v1::CellId id;
  id.set_x(key.x);
  id.set_y(key.y);
  id.set_z(key.z);
  return id;
}

}  // namespace

ServerRelay::ServerRelay(RelayConfig config, streaming::MapStreamer& streamer, Sources sources,
                         metrics::Registry& registry)
    : config_(std::move(config)),
      streamer_(streamer),
      sources_(std::move(sources)),
      bytes_put_(registry.counter("relay_bytes_put",
                                  "bytes of map blocks and heads put into NATS for relays")),
      blocks_put_(registry.counter("relay_blocks_put", "block records put into NATS")),
      errors_(registry.counter("relay_errors", "failed NATS puts and publishes")) {}

ServerRelay::~ServerRelay() { stop(); }

Status ServerRelay::start() {
  ASSIGN_OR_RETURN(nats_,
                   NatsClient::connect(config_.nats_url, "flatland-server " + config_.robot_id));
  nats_->onReconnected([this] {
    std::lock_guard lock(mutex_);
    check_bucket_ = true;
    changed_ = true;
    wake_.notify_one();
  });
  if (sources_.plan) {
    RETURN_IF_ERROR(nats_->serve(planSubject(config_.robot_id),
                                 [this](std::string_view job, NatsClient::Respond respond) {
                                   answerPlan(job, std::move(respond));
                                 }));
  }
  if (sources_.teleop_server) {
    remote_sessions_ = std::make_unique<RemoteSessions>(config_.robot_id, *sources_.teleop_server);
    RETURN_IF_ERROR(remote_sessions_->start(*nats_));
  }
  thread_ = std::thread([this] { run(); });
  return okStatus();
}

void ServerRelay::answerPlan(std::string_view job_bytes,
                             std::function<void(std::string_view)> respond) {
  const auto reply = [respond](const StatusOr<planning::Plan>& outcome) {
    respond(planReplyOf(outcome).SerializeAsString());
  };
  nats::v1::PlanJob job;
  if (!job.ParseFromArray(job_bytes.data(), static_cast<int>(job_bytes.size())))
    return reply(invalidArgument("relayed plan request: not a PlanJob"));
  auto request = planRequestOf(job, sources_.robot ? sources_.robot() : std::nullopt);
  if (!request.ok()) return reply(request.status());
  if (Status queued = sources_.plan(*request, reply); !queued.ok()) reply(queued);
}

void ServerRelay::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    wake_.notify_one();
  }
  if (thread_.joinable()) thread_.join();
  if (remote_sessions_) remote_sessions_->stop();
}

void ServerRelay::mapChanged() {
  std::lock_guard lock(mutex_);
  changed_ = true;
  wake_.notify_one();
}

nlohmann::json ServerRelay::statusJson() const {
  std::lock_guard lock(mutex_);
  nlohmann::json status = {{"nats_url", config_.nats_url},
                           {"robot_id", config_.robot_id},
                           {"connected", nats_ && nats_->connected()},
                           {"published_version", published_version_},
                           {"remote_sessions", remote_sessions_ ? remote_sessions_->size() : 0},
                           {"bytes_put", bytes_put_.value()}};
  if (!last_error_.empty()) status["last_error"] = last_error_;
  return status;
}

void ServerRelay::run() {
  nameThisThread("fl-relay-pub");
  // retry_at: the next round of the map, after a failure or the publish interval.
  Clock::time_point next_state = Clock::now(), next_status = next_state, retry_at = next_state;
  Clock::time_point next_camera = next_state;
  const bool camera = sources_.camera && config_.camera_rate_hz > 0;
  int64_t camera_frame_sent = -1;
  bool map_pending = true;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      Clock::time_point until = std::min(next_state, next_status);
      if (camera) until = std::min(until, next_camera);
      if (map_pending) until = std::min(until, retry_at);
      wake_.wait_until(lock, until, [this] { return stopping_ || changed_; });
      if (stopping_) return;
      map_pending = map_pending || changed_;
      changed_ = false;
    }
    const Clock::time_point now = Clock::now();
    if (remote_sessions_) remote_sessions_->expire(now, kRemoteSessionIdle);
    if (map_pending && now >= retry_at) {
      map_pending = !publishMap();
      retry_at =
          now + (map_pending ? kRetry : std::chrono::milliseconds(config_.publish_interval_ms));
    }
    if (now >= next_state && nats_->connected()) {
      const std::string state = sources_.robot_state().SerializeAsString();
      if (!nats_->publish(stateSubject(config_.robot_id), state).ok()) errors_.increment();
      next_state = now + period(config_.state_rate_hz);
    }
    if (camera && now >= next_camera && nats_->connected()) {
      const std::shared_ptr<const v1::CameraImage> image = sources_.camera();
      if (image && image->frame_index() != camera_frame_sent) {
        camera_frame_sent = image->frame_index();
        if (!nats_->publish(cameraSubject(config_.robot_id), image->SerializeAsString()).ok())
          errors_.increment();
      }
      next_camera = now + period(config_.camera_rate_hz);
    }
    if (now >= next_status && nats_->connected()) {
      nlohmann::json status = sources_.status();
      if (!nats_->publish(statusSubject(config_.robot_id), status.dump()).ok()) errors_.increment();
      next_status = now + period(config_.status_rate_hz);
    }
  }
}

bool ServerRelay::publishMap() {
  uint64_t since = 0;
  bool check_bucket = false;
  {
    std::lock_guard lock(mutex_);
    since = published_version_;
    check_bucket = check_bucket_;
    check_bucket_ = false;
  }
  const auto fail = [this, check_bucket](const Status& status) {
    errors_.increment();
    std::lock_guard lock(mutex_);
    check_bucket_ = check_bucket_ || check_bucket;
    if (status.message() != last_error_)
      log::warn("relay: {}; the map waits for NATS (still serving here)", status.message());
    last_error_ = status.message();
    return false;
  };
  if (check_bucket) {
    // A NATS server that came back empty (or another one) gets the whole map again.
    auto head = nats_->get(headKey(config_.robot_id));
    if (!head.ok()) return fail(head.status());
    nats::v1::MapHead stored;
    if (!*head || !stored.ParseFromString(**head) || stored.map_version() < since) since = 0;
  }
  const streaming::BlockChanges changes = streamer_.changedBlocks(since);
  if (changes.version == since && since > 0 && !check_bucket) return true;
  for (const CellKey& block : changes.blocks) {
    for (const v1::ViewMode mode : kModes) {
      auto encoded = streamer_.block(block, mode);
      if (!encoded.ok()) return fail(encoded.status());
      nats::v1::BlockRecord record;
      record.set_map_version(changes.version);
      record.set_mode(mode);
      *record.mutable_block() = cellId(block);
      for (const auto& chunk : (*encoded)->chunks) *record.add_chunks() = *chunk;
      for (const auto& [key, hidden_since] : (*encoded)->empty_cells) {
        nats::v1::EmptyCell* empty = record.add_empty_cells();
        *empty->mutable_cell() = cellId(key);
        empty->set_hidden_since(hidden_since);
      }
      const std::string bytes = record.SerializeAsString();
      if (Status put =
              nats_->put(blockKey(config_.robot_id, mode, block.x, block.y, block.z), bytes);
          !put.ok())
        return fail(put);
      bytes_put_.increment(static_cast<int64_t>(bytes.size()));
      blocks_put_.increment();
    }
  }
  nats::v1::MapHead head;
  head.set_map_version(changes.version);
  head.set_cell_size_m(streamer_.cellSizeM());
  head.set_block_cells(static_cast<uint32_t>(streamer_.config().chunk_block_cells));
  head.set_server_version(sources_.server_version);
  const std::string bytes = head.SerializeAsString();
  if (Status put = nats_->put(headKey(config_.robot_id), bytes); !put.ok()) return fail(put);
  bytes_put_.increment(static_cast<int64_t>(bytes.size()));
  std::lock_guard lock(mutex_);
  if (!last_error_.empty())
    log::info("relay: NATS is back; the bucket holds map version {}", changes.version);
  last_error_.clear();
  published_version_ = changes.version;
  return true;
}

}  // namespace flatland::relay
