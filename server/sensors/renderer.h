// Ray-casting renderer of a SyntheticWorld: exact depth, surface id, ground-truth label and a
// procedurally textured image (so visual odometry has features) for a camera pose T_W_C.
#pragma once

#include <cstdint>
#include <vector>

#include "core/image.h"
#include "core/pose.h"
#include "sensors/camera.h"
#include "sensors/synthetic_world.h"

namespace flatland::sensors {

struct RenderedView {
  DepthImage depth;  // exact z-depth in metres, NaN where nothing is hit
  Image<uint16_t> surface_id;
  Image<Label> label;
  GrayImage gray;
  ColorImage color;
};

class Renderer {
 public:
  // `threads` rows bands rendered in parallel (1 = the calling thread only).
  explicit Renderer(const SyntheticWorld& world, int threads = 2);

  // Renders the view of `camera` at pose `T_W_C`. Surfaces nearer than 1 cm are clipped.
  void render(const PinholeCamera& camera, const Pose& T_W_C, RenderedView& out) const;

  // The texture intensity in [0, 1] of face `face` of box `box` at world point `p_W`, averaged
  // over a footprint `across_m` wide and `along_W` long (centred on p_W, in the face), as a
  // pixel that sees that much of the surface integrates it; by default at the point.
  double textureAt(int box, int face, const Eigen::Vector3d& p_W, double across_m = 0,
                   const Eigen::Vector3d& along_W = Eigen::Vector3d::Zero()) const;

 private:
  static constexpr int kTileTexels = 2048;  // a power of two
  static constexpr int kTileUnits = 16;     // noise periods per tile side
  // The texture tile and its mipmaps: level k is 2^k times coarser (box-filtered).
  static const std::vector<std::vector<uint8_t>>& textureLevels();

  void renderRows(const PinholeCamera& camera, const Pose& T_W_C, int row_begin, int row_end,
                  RenderedView& out) const;

  const SyntheticWorld& world_;
  int threads_;
};

}  // namespace flatland::sensors
