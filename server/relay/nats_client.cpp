#include "relay/nats_client.h"

#include <nats/nats.h>

#include <atomic>
#include <list>
#include <mutex>
#include <thread>

#include "core/log.h"
#include "core/threads.h"
#include "relay/relay_config.h"

namespace flatland::relay {
namespace {

constexpr int64_t kRequestTimeoutMs = 2000;  // JetStream acks; the connect timeout
constexpr int64_t kReconnectWaitMs = 250;
constexpr int64_t kWatchPollMs = 200;  // how soon a watch notices it must stop or start over

// `what` failed with `s`: Unavailable while the connection is down or a request timed out,
// Internal otherwise; the message has the client library's own details.
Status natsError(const std::string& what, natsStatus s) {
  const char* detail = nats_GetLastError(nullptr);
  std::string message = what + ": " + natsStatus_GetText(s);
  if (detail && *detail && message.find(detail) == std::string::npos)
    message += std::string(" (") + detail + ")";
  switch (s) {
    case NATS_CONNECTION_CLOSED:
    case NATS_CONNECTION_DISCONNECTED:
    case NATS_NOT_YET_CONNECTED:
    case NATS_NO_SERVER:
    case NATS_TIMEOUT:
    case NATS_NO_RESPONDERS:
    case NATS_IO_ERROR:
      return unavailable(message);
    default:
      return internalError(message);
  }
}

}  // namespace

struct NatsClient::Impl {
  natsOptions* options = nullptr;
  natsConnection* connection = nullptr;
  jsCtx* jetstream = nullptr;
  std::mutex kv_mutex;
  kvStore* kv = nullptr;  // opened (or made) on first use; null again after a failed put
  std::mutex callbacks_mutex;
  std::function<void()> on_reconnected;
  std::list<std::function<void(std::string_view)>> handlers;  // stable addresses: closures
  std::list<std::function<void(std::string_view, Respond)>> servers;
  std::list<natsSubscription*> subscriptions;
  std::thread watch_thread;
  std::atomic<bool> stopping{false}, rewatch{false};

  ~Impl() {
    stopping = true;
    if (watch_thread.joinable()) watch_thread.join();
    for (natsSubscription* sub : subscriptions) {
      natsSubscription_Unsubscribe(sub);
      natsSubscription_Destroy(sub);
    }
    if (kv) kvStore_Destroy(kv);
    if (jetstream) jsCtx_Destroy(jetstream);
    if (connection) natsConnection_Destroy(connection);
    if (options) natsOptions_Destroy(options);
  }

  // The bucket, opened or made now if need be (with kv_mutex held).
  StatusOr<kvStore*> bucket() {
    if (kv) return kv;
    natsStatus s = js_KeyValue(&kv, jetstream, kMapBucket);
    if (s == NATS_NOT_FOUND) {
      kvConfig config;
      kvConfig_Init(&config);
      config.Bucket = kMapBucket;
      config.History = 1;
      config.StorageType = js_FileStorage;  // survives a NATS restart
      s = js_CreateKeyValue(&kv, jetstream, &config);
    }
    if (s != NATS_OK) {
      kv = nullptr;
      return natsError(std::string("NATS key-value bucket ") + kMapBucket, s);
    }
    return kv;
  }

  // After the first connection too, when it came late.
  static void reconnected(natsConnection*, void* closure) {
    auto* impl = static_cast<Impl*>(closure);
    impl->rewatch = true;
    std::function<void()> callback;
    {
      std::lock_guard lock(impl->callbacks_mutex);
      callback = impl->on_reconnected;
    }
    if (callback) callback();
  }

  static void request(natsConnection* nc, natsSubscription*, natsMsg* msg, void* closure) {
    const auto* handler =
        static_cast<const std::function<void(std::string_view, Respond)>*>(closure);
    const char* reply_to = natsMsg_GetReply(msg);
    Respond respond = [nc, reply = std::string(reply_to ? reply_to : "")](std::string_view data) {
      if (!reply.empty())
        natsConnection_Publish(nc, reply.c_str(), data.data(), static_cast<int>(data.size()));
    };
    (*handler)(
        std::string_view(natsMsg_GetData(msg), static_cast<size_t>(natsMsg_GetDataLength(msg))),
        std::move(respond));
    natsMsg_Destroy(msg);
  }

  static void message(natsConnection*, natsSubscription*, natsMsg* msg, void* closure) {
    const auto* handler = static_cast<const std::function<void(std::string_view)>*>(closure);
    (*handler)(
        std::string_view(natsMsg_GetData(msg), static_cast<size_t>(natsMsg_GetDataLength(msg))));
    natsMsg_Destroy(msg);
  }
};

NatsClient::NatsClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
NatsClient::~NatsClient() = default;

StatusOr<std::unique_ptr<NatsClient>> NatsClient::connect(const std::string& url,
                                                          const std::string& name) {
  if (!url.starts_with("nats://") && !url.starts_with("tls://"))
    return invalidArgument("NATS URL must be nats://HOST:PORT or tls://HOST:PORT, not '" + url +
                           "'");
  auto impl = std::make_unique<Impl>();
  natsStatus s = natsOptions_Create(&impl->options);
  if (s == NATS_OK) s = natsOptions_SetURL(impl->options, url.c_str());
  if (s == NATS_OK) s = natsOptions_SetName(impl->options, name.c_str());
  if (s == NATS_OK) s = natsOptions_SetTimeout(impl->options, kRequestTimeoutMs);
  if (s == NATS_OK) s = natsOptions_SetMaxReconnect(impl->options, -1);  // forever
  if (s == NATS_OK) s = natsOptions_SetReconnectWait(impl->options, kReconnectWaitMs);
  // With a callback for the first connection, connect returns at once when the server is
  // down (without one it would block until the server is up).
  if (s == NATS_OK)
    s = natsOptions_SetRetryOnFailedConnect(impl->options, true, &Impl::reconnected, impl.get());
  if (s == NATS_OK) s = natsOptions_SetReconnectedCB(impl->options, &Impl::reconnected, impl.get());
  if (s != NATS_OK)
    return invalidArgument("NATS options for " + url + ": " + natsStatus_GetText(s));
  s = natsConnection_Connect(&impl->connection, impl->options);
  if (s != NATS_OK && s != NATS_NOT_YET_CONNECTED) return natsError("NATS " + url, s);
  jsOptions js_options;
  jsOptions_Init(&js_options);
  js_options.Wait = kRequestTimeoutMs;
  s = natsConnection_JetStream(&impl->jetstream, impl->connection, &js_options);
  if (s != NATS_OK) return natsError("NATS JetStream on " + url, s);
  return std::unique_ptr<NatsClient>(new NatsClient(std::move(impl)));
}

bool NatsClient::connected() const {
  return natsConnection_Status(impl_->connection) == NATS_CONN_STATUS_CONNECTED;
}

void NatsClient::onReconnected(std::function<void()> callback) {
  std::lock_guard lock(impl_->callbacks_mutex);
  impl_->on_reconnected = std::move(callback);
}

Status NatsClient::put(const std::string& key, std::string_view value) {
  std::lock_guard lock(impl_->kv_mutex);
  ASSIGN_OR_RETURN(kvStore * kv, impl_->bucket());
  uint64_t revision = 0;
  const natsStatus s =
      kvStore_Put(&revision, kv, key.c_str(), value.data(), static_cast<int>(value.size()));
  if (s == NATS_OK) return okStatus();
  kvStore_Destroy(kv);  // opened again next time: the bucket may be gone
  impl_->kv = nullptr;
  return natsError("NATS put " + key, s);
}

StatusOr<std::optional<std::string>> NatsClient::get(const std::string& key) {
  std::lock_guard lock(impl_->kv_mutex);
  ASSIGN_OR_RETURN(kvStore * kv, impl_->bucket());
  kvEntry* entry = nullptr;
  const natsStatus s = kvStore_Get(&entry, kv, key.c_str());
  if (s == NATS_NOT_FOUND) return std::optional<std::string>();
  if (s != NATS_OK) return natsError("NATS get " + key, s);
  std::string value(static_cast<const char*>(kvEntry_Value(entry)),
                    static_cast<size_t>(kvEntry_ValueLen(entry)));
  kvEntry_Destroy(entry);
  return std::optional<std::string>(std::move(value));
}

Status NatsClient::publish(const std::string& subject, std::string_view data) {
  const natsStatus s = natsConnection_Publish(impl_->connection, subject.c_str(), data.data(),
                                              static_cast<int>(data.size()));
  return s == NATS_OK ? okStatus() : natsError("NATS publish " + subject, s);
}

Status NatsClient::subscribe(const std::string& subject,
                             std::function<void(std::string_view)> handler) {
  std::lock_guard lock(impl_->callbacks_mutex);
  auto& stored = impl_->handlers.emplace_back(std::move(handler));
  natsSubscription* sub = nullptr;
  const natsStatus s =
      natsConnection_Subscribe(&sub, impl_->connection, subject.c_str(), &Impl::message, &stored);
  if (s != NATS_OK) {
    impl_->handlers.pop_back();
    return natsError("NATS subscribe " + subject, s);
  }
  impl_->subscriptions.push_back(sub);
  return okStatus();
}

Status NatsClient::serve(const std::string& subject,
                         std::function<void(std::string_view, Respond)> handler) {
  std::lock_guard lock(impl_->callbacks_mutex);
  auto& stored = impl_->servers.emplace_back(std::move(handler));
  natsSubscription* sub = nullptr;
  const natsStatus s =
      natsConnection_Subscribe(&sub, impl_->connection, subject.c_str(), &Impl::request, &stored);
  if (s != NATS_OK) {
    impl_->servers.pop_back();
    return natsError("NATS serve " + subject, s);
  }
  impl_->subscriptions.push_back(sub);
  return okStatus();
}

StatusOr<std::string> NatsClient::request(const std::string& subject, std::string_view data,
                                          int64_t timeout_ms) {
  natsMsg* reply = nullptr;
  const natsStatus s =
      natsConnection_Request(&reply, impl_->connection, subject.c_str(), data.data(),
                             static_cast<int>(data.size()), timeout_ms);
  if (s != NATS_OK) return natsError("NATS request " + subject, s);
  std::string answer(natsMsg_GetData(reply), static_cast<size_t>(natsMsg_GetDataLength(reply)));
  natsMsg_Destroy(reply);
  return answer;
}

Status NatsClient::watch(const std::string& keys,
                         std::function<void(std::string_view, std::string_view)> handler) {
  if (impl_->watch_thread.joinable()) return failedPrecondition("this NATS client watches already");
  impl_->watch_thread = std::thread([impl = impl_.get(), keys, handler = std::move(handler)] {
    nameThisThread("fl-nats-watch");
    std::string last_error;
    while (!impl->stopping) {
      kvWatcher* watcher = nullptr;
      {
        std::lock_guard lock(impl->kv_mutex);
        auto kv = impl->bucket();
        natsStatus s = NATS_OK;
        if (kv.ok()) {
          kvWatchOptions options;
          kvWatchOptions_Init(&options);
          s = kvStore_Watch(&watcher, *kv, keys.c_str(), &options);
        }
        const std::string error = !kv.ok()       ? kv.status().message()
                                  : s != NATS_OK ? natsError("NATS watch " + keys, s).message()
                                                 : "";
        if (!error.empty() && error != last_error) log::warn("{}; retrying", error);
        last_error = error;
      }
      impl->rewatch = false;
      while (watcher && !impl->stopping && !impl->rewatch) {
        kvEntry* entry = nullptr;
        const natsStatus s = kvWatcher_Next(&entry, watcher, kWatchPollMs);
        if (s == NATS_TIMEOUT) continue;
        if (s != NATS_OK) break;
        if (!entry) continue;  // the latest of every key has come
        if (kvEntry_Operation(entry) == kvOp_Put) {
          handler(kvEntry_Key(entry),
                  std::string_view(static_cast<const char*>(kvEntry_Value(entry)),
                                   static_cast<size_t>(kvEntry_ValueLen(entry))));
        }
        kvEntry_Destroy(entry);
      }
      if (watcher) {
        kvWatcher_Stop(watcher);
        kvWatcher_Destroy(watcher);
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(kWatchPollMs));
      }
    }
  });
  return okStatus();
}

}  // namespace flatland::relay
