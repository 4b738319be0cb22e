// One synchronous WebSocket connection of the client library (ws:// or wss://, binary
// frames): connect with a subprotocol and a token, send, receive with a timeout, close. It
// keeps one read outstanding, so frames that arrive while the caller is busy wait in order.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "core/status.h"
#include "flatland/client/client.h"

namespace flatland::client::internal {

class WsConnection {
 public:
  // Connects to options.url with `subprotocol`, passing options.token as ?token=.
  // Unavailable when the server cannot be reached or times out, PermissionDenied /
  // InvalidArgument with the server's reason when it refuses the upgrade.
  static StatusOr<std::unique_ptr<WsConnection>> open(const ConnectOptions& options,
                                                      const std::string& subprotocol);
  ~WsConnection();
  WsConnection(const WsConnection&) = delete;
  WsConnection& operator=(const WsConnection&) = delete;

  Status send(const std::string& bytes);
  // The next frame, or none when none arrives within `timeout`; Unavailable once the
  // connection is gone.
  StatusOr<std::optional<std::string>> receive(std::chrono::milliseconds timeout);
  // Closes with a normal close frame (waiting up to 1 s for the server's answer).
  void close();

 private:
  struct Impl;
  explicit WsConnection(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace flatland::client::internal
