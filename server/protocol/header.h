// Stamping a message's Header: its sequence number and send time, so the peer can measure
// latency end to end (docs/protocol.md).
#pragma once

#include <chrono>
#include <cstdint>

#include "flatland/v1/flatland.pb.h"

namespace flatland::protocol {

inline int64_t unixMicrosNow() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline void stampHeader(v1::Header& header, uint64_t seq) {
  header.set_seq(seq);
  header.set_sent_unix_us(unixMicrosNow());
}

}  // namespace flatland::protocol
