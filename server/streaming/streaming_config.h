// Configuration of map streaming: geometry coding, chunking and per-client budgets.
#pragma once

#include <string>

#include "core/status.h"
#include "protocol/geometry_codec.h"

namespace flatland::streaming {

struct StreamingConfig {
  double position_quantisation_m = 0.01;  // vertex lattice of the geometry chunks
  std::string polygon_codec = "lattice";  // "lattice" or "draco"
  std::string point_codec = "lattice";    // "lattice" or "draco"
  int draco_compression_level = 7;        // 0 (fast) .. 10 (small)
  int chunk_block_cells = 8;  // a geometry chunk covers a cube of this many cells per side
  int64_t default_budget_bytes_per_s = 0;  // 0 = unlimited
  int64_t max_budget_bytes_per_s = 0;      // 0 = no cap
  double pose_rate_hz = 10;
  double stats_rate_hz = 1;
  // The robot camera's live view (CameraImage): downscaled to this width, JPEG quality
  // 1..100, at most this many images per second to any client.
  int camera_width_px = 320;
  int camera_jpeg_quality = 70;
  double max_camera_rate_hz = 5;

  template <typename F>
  void fields(F& f) {
    f("position_quantisation_m", position_quantisation_m);
    f("polygon_codec", polygon_codec);
    f("point_codec", point_codec);
    f("draco_compression_level", draco_compression_level);
    f("chunk_block_cells", chunk_block_cells);
    f("default_budget_bytes_per_s", default_budget_bytes_per_s);
    f("max_budget_bytes_per_s", max_budget_bytes_per_s);
    f("pose_rate_hz", pose_rate_hz);
    f("stats_rate_hz", stats_rate_hz);
    f("camera_width_px", camera_width_px);
    f("camera_jpeg_quality", camera_jpeg_quality);
    f("max_camera_rate_hz", max_camera_rate_hz);
  }
  Status validate() const;
  // The codec options of chunks for a map of `cell_size_m` cells.
  protocol::CodecOptions codecOptions(double cell_size_m) const;
};

}  // namespace flatland::streaming
