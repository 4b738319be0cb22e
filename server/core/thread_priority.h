// Scheduling order of flatland-server's threads on a saturated machine (2 cores): perception
// (source, frontend, mapper) at the normal priority, the planner below it, loop closure last
// (loop_closure.thread_nice).
// With spare CPU the order changes nothing; under contention the map stays fresh and a plan
// or an optimisation waits instead.
#pragma once

#include <string_view>

namespace flatland {

inline constexpr int kPlannerNice = 5;  // CFS weight a third of the normal one

// Lowers the calling thread's priority by `nice` (Linux threads have their own nice value);
// a failure is logged, naming `thread_name`, and the thread keeps its priority.
void lowerThisThreadPriority(int nice, std::string_view thread_name);

}  // namespace flatland
