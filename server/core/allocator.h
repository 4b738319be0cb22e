// Process-wide allocator setup for flatland-server (and the benchmarks, which measure it as
// the server runs). glibc hands blocks over 128 kB to mmap and gives freed memory back to the
// kernel; the pipeline allocates and frees blocks of megabytes every keyframe and every plan
// (clouds, terrain grids), so each one would fault its pages back in: a 20,000-polygon terrain
// decomposition spends half its time in page faults on a virtual machine.
#pragma once

namespace flatland {

// Keeps freed memory in the heap for reuse: blocks up to 32 MB come from the heap, and the
// heap is not trimmed. Peak RSS then stays at its high-water mark.
void retainFreedMemory();

}  // namespace flatland
