// flatland-server's threads: their names, and their scheduling order on a saturated machine
// (2 cores): perception (source, frontend, mapper) at the normal priority, the planner below
// it, loop closure last (loop_closure.thread_nice).
// With spare CPU the order changes nothing; under contention the map stays fresh and a plan
// or an optimisation waits instead.
#pragma once

#include <string_view>

namespace flatland {

inline constexpr int kPlannerNice = 5;  // CFS weight a third of the normal one

// Lowers the calling thread's priority by `nice` (Linux threads have their own nice value);
// a failure is logged, naming `thread_name`, and the thread keeps its priority.
void lowerThisThreadPriority(int nice, std::string_view thread_name);

// Names the calling thread (top -H, gdb, /proc/PID/task/*/comm; bench_load adds up CPU time
// per name). Linux keeps the first 15 characters.
void nameThisThread(std::string_view name);

}  // namespace flatland
