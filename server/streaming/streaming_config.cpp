#include "streaming/streaming_config.h"

#include "core/config.h"

namespace flatland::streaming {

using namespace config;  // NOLINT: the require* checks

Status StreamingConfig::validate() const {
  return firstError(
      {requireInRange("position_quantisation_m", position_quantisation_m, 1e-4, 1),
       requireOneOf("polygon_codec", polygon_codec, {"lattice", "draco"}),
       requireOneOf("point_codec", point_codec, {"lattice", "draco"}),
       requireInRange("draco_compression_level", draco_compression_level, 0, 10),
       requireInRange("chunk_block_cells", chunk_block_cells, 1, protocol::kMaxBlockCells),
       requireNonNegative("default_budget_bytes_per_s",
                          static_cast<double>(default_budget_bytes_per_s)),
       requireNonNegative("max_budget_bytes_per_s", static_cast<double>(max_budget_bytes_per_s)),
       requirePositive("pose_rate_hz", pose_rate_hz),
       requirePositive("stats_rate_hz", stats_rate_hz),
       requireInRange("camera_width_px", camera_width_px, 16, 4096),
       requireInRange("camera_jpeg_quality", camera_jpeg_quality, 1, 100),
       requireInRange("max_camera_rate_hz", max_camera_rate_hz, 0.0, 30.0)});
}

protocol::CodecOptions StreamingConfig::codecOptions(double cell_size_m) const {
  return {
      position_quantisation_m, draco_compression_level,
      polygon_codec == "draco" ? protocol::PolygonCodec::kDraco : protocol::PolygonCodec::kLattice,
      point_codec == "draco" ? protocol::PointCodec::kDraco : protocol::PointCodec::kLattice,
      cell_size_m};
}

}  // namespace flatland::streaming
