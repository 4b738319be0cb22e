#include "sensors/camera.h"

#include <cmath>
#include <string>

namespace flatland::sensors {

Status PinholeCamera::validate() const {
  if (width <= 0 || height <= 0) {
    return invalidArgument("camera size must be positive, got " + std::to_string(width) + "x" +
                           std::to_string(height));
  }
  for (double v : {fx, fy, cx, cy}) {
    if (!std::isfinite(v)) return invalidArgument("camera intrinsics must be finite");
  }
  if (fx <= 0 || fy <= 0) {
    return invalidArgument("focal lengths must be positive, got fx=" + std::to_string(fx) +
                           " fy=" + std::to_string(fy));
  }
  if (cx < 0 || cy < 0 || cx > width || cy > height) {
    return invalidArgument("principal point (" + std::to_string(cx) + ", " + std::to_string(cy) +
                           ") is outside the image");
  }
  for (double d : distortion) {
    if (!std::isfinite(d)) return invalidArgument("distortion coefficients must be finite");
  }
  return okStatus();
}

}  // namespace flatland::sensors
