// CPU time of this machine's processes and their threads, from /proc, for benchmarks.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace flatland::testing {

// CPU seconds (user + system) of a thread or process from its /proc stat line.
inline double cpuSeconds(const std::string& stat_path) {
  std::ifstream in(stat_path);
  std::string line;
  std::getline(in, line);
  const size_t name_end = line.rfind(')');  // the name may hold spaces
  if (name_end == std::string::npos) return 0;
  std::istringstream fields(line.substr(name_end + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i)  // utime and stime are fields 14 and 15
    if (i >= 14) ticks += std::stod(field);
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// The server's CPU seconds by thread name, from polls of its threads: each thread counts
// with its last poll (the source thread ends with the replay, just before the last poll), and
// "ended" holds the rest of the process's total: what threads did after their last poll or
// between polls (the renderer's per-frame workers, which a poll sees under their creator's
// name, fl-source, as it sees OpenCV's pool under the thread that first used it).
class ThreadCpu {
 public:
  explicit ThreadCpu(pid_t pid) : proc_("/proc/" + std::to_string(pid)) {}
  void poll() {
    std::error_code ec;
    for (const auto& task : std::filesystem::directory_iterator(proc_ / "task", ec)) {
      std::ifstream comm(task.path() / "comm");
      std::string name;
      if (!std::getline(comm, name)) continue;  // it ended meanwhile
      threads_[task.path().filename().string()] = {name,
                                                   cpuSeconds((task.path() / "stat").string())};
    }
    total_s_ = cpuSeconds((proc_ / "stat").string());
  }
  std::map<std::string, double> byName() const {
    std::map<std::string, double> seconds;
    double seen = 0;
    for (const auto& [tid, thread] : threads_) {
      seconds[thread.first] += thread.second;
      seen += thread.second;
    }
    seconds["ended"] = std::max(0.0, total_s_ - seen);
    return seconds;
  }

 private:
  std::filesystem::path proc_;
  std::map<std::string, std::pair<std::string, double>> threads_;  // by thread id
  double total_s_ = 0;
};

}  // namespace flatland::testing
