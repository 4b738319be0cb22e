// A connection to a NATS server with JetStream (the C client, libnats), and the key-value
// bucket of the maps (kMapBucket): the only code that speaks NATS. It reconnects by itself for
// as long as it lives; while the server is away calls fail with Unavailable, and a bucket
// that vanished (a NATS server that restarted empty) is made again on the next put.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "core/status.h"

namespace flatland::relay {

class NatsClient {
 public:
  // Connects to `url` (nats://HOST:PORT) as `name`. A server that is not up yet is not an
  // error: the client keeps trying in the background. InvalidArgument for a bad URL.
  static StatusOr<std::unique_ptr<NatsClient>> connect(const std::string& url,
                                                       const std::string& name);
  ~NatsClient();
  NatsClient(const NatsClient&) = delete;
  NatsClient& operator=(const NatsClient&) = delete;

  bool connected() const;
  // Called (on the client's thread) after every reconnection to the server.
  void onReconnected(std::function<void()> callback);

  // The bucket's key `key`: put `value`; get it (nullopt: no such key).
  Status put(const std::string& key, std::string_view value);
  StatusOr<std::optional<std::string>> get(const std::string& key);
  Status publish(const std::string& subject, std::string_view data);
  // Calls `handler` on the client's thread for every message on `subject`, for the client's
  // life.
  Status subscribe(const std::string& subject, std::function<void(std::string_view)> handler);
  // Answers requests on `subject`: `handler` gets each request's data and a function that
  // sends the reply, which may be called later, from any thread, at most once, while the
  // client lives.
  using Respond = std::function<void(std::string_view reply)>;
  Status serve(const std::string& subject,
               std::function<void(std::string_view request, Respond respond)> handler);
  // Sends a request on `subject` and waits up to `timeout_ms` for its reply (blocking);
  // Unavailable when nobody answers in time.
  StatusOr<std::string> request(const std::string& subject, std::string_view data,
                                int64_t timeout_ms);
  // Follows the bucket's keys matching `keys` (NAME.>) on a thread of its own: `handler`
  // gets the latest value of each, in the order they were put, then every later put. When
  // the connection comes back it starts over (the latest of each again), so a handler must
  // take a value twice. Until the client is destroyed; one watch per client.
  Status watch(const std::string& keys,
               std::function<void(std::string_view key, std::string_view value)> handler);

 private:
  struct Impl;
  explicit NatsClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace flatland::relay
