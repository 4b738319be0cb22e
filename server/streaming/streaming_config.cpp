#include "streaming/streaming_config.h"

#include "core/config.h"
#include "protocol/geometry_codec.h"

namespace flatland::streaming {

using namespace config;  // NOLINT: the require* checks

Status StreamingConfig::validate() const {
  return firstError(
      {requireInRange("position_quantisation_m", position_quantisation_m, 1e-4, 1),
       requireInRange("draco_compression_level", draco_compression_level, 0, 10),
       requireInRange("chunk_block_cells", chunk_block_cells, 1, protocol::kMaxBlockCells),
       requireNonNegative("default_budget_bytes_per_s",
                          static_cast<double>(default_budget_bytes_per_s)),
       requireNonNegative("max_budget_bytes_per_s", static_cast<double>(max_budget_bytes_per_s)),
       requirePositive("pose_rate_hz", pose_rate_hz),
       requirePositive("stats_rate_hz", stats_rate_hz)});
}

}  // namespace flatland::streaming
