#include "service/service_config.h"

#include "core/config.h"

namespace flatland::service {

using namespace config;  // NOLINT: the require* checks

Status ServiceConfig::validate() const {
  if (bind_address.empty()) return fieldError("bind_address", "must not be empty");
  if (tls_cert_file.empty() != tls_key_file.empty())
    return fieldError(tls_cert_file.empty() ? "tls_cert_file" : "tls_key_file",
                      "TLS needs both tls_cert_file and tls_key_file");
  if (foxglove_enabled && foxglove_port != 0 && foxglove_port == port)
    return fieldError("foxglove_port", "must differ from port " + std::to_string(port));
  return firstError(
      {requireInRange("port", port, 0, 65535),
       requireInRange("foxglove_port", foxglove_port, 0, 65535),
       requireInRange("max_message_bytes", max_message_bytes, 1024, 1 << 28),
       requireInRange("max_http_body_bytes", max_http_body_bytes, 1024, 1 << 28),
       requirePositive("max_send_queue_bytes", static_cast<double>(max_send_queue_bytes)),
       requirePositive("max_write_stall_ms", max_write_stall_ms),
       requirePositive("request_timeout_ms", request_timeout_ms),
       requireInRange("socket_send_buffer_bytes", socket_send_buffer_bytes, 0, 1 << 28),
       requirePositive("deadman_timeout_ms", deadman_timeout_ms),
       requirePositive("lease_timeout_ms", lease_timeout_ms),
       requirePositive("plan_rate_limit_per_s", plan_rate_limit_per_s),
       requireInRange("max_robot_message_bytes", max_robot_message_bytes, 1024, 1 << 30),
       requirePositive("robot_timeout_ms", robot_timeout_ms)});
}

}  // namespace flatland::service
