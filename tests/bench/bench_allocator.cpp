// Linked into every benchmark: they measure with the allocator set up as flatland-server runs.
#include "core/allocator.h"

namespace {
const bool kRetained = (flatland::retainFreedMemory(), true);
}  // namespace
