#include "core/cell_key.h"

namespace flatland {

std::array<CellKey, 6> faceNeighbours(const CellKey& key) {
  return {key.offset(-1, 0, 0), key.offset(1, 0, 0),  key.offset(0, -1, 0),
          key.offset(0, 1, 0),  key.offset(0, 0, -1), key.offset(0, 0, 1)};
}

std::array<CellKey, 26> allNeighbours(const CellKey& key) {
  std::array<CellKey, 26> out;
  size_t i = 0;
  for (int32_t dz = -1; dz <= 1; ++dz) {
    for (int32_t dy = -1; dy <= 1; ++dy) {
      for (int32_t dx = -1; dx <= 1; ++dx) {
        if (dx != 0 || dy != 0 || dz != 0) out[i++] = key.offset(dx, dy, dz);
      }
    }
  }
  return out;
}

}  // namespace flatland
