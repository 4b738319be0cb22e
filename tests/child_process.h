// A program run by a test as a child process (nats-server, flatland-relay), its stderr and
// stdout into a log file the test reads, stopped with SIGTERM; it dies with the test.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace flatland::testing {

// Runs `argv` (argv[0] a path, or a name looked up on PATH) with stderr and stdout into
// `log`; the child's pid.
inline pid_t spawnLogged(std::vector<std::string> argv, const std::string& log) {
  ::unlink(log.c_str());  // so that nobody reads an earlier run's log before the child opens it
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // The child dies with the test: a test that aborts leaves nothing behind holding ctest's
  // output pipe open.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  dup2(fd, 1);
  dup2(fd, 2);
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  execvp(args[0], args.data());
  _exit(127);
}

class ChildProcess {
 public:
  ChildProcess(std::vector<std::string> argv, std::string log)
      : log_(std::move(log)), pid_(spawnLogged(std::move(argv), log_)) {}
  ~ChildProcess() { stop(); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The first group of `pattern` once the log has a match, within `timeout`; nullopt when the
  // child exited or the time ran out first.
  std::optional<std::string> waitForLog(const std::regex& pattern,
                                        std::chrono::milliseconds timeout) const {
    for (const auto deadline = std::chrono::steady_clock::now() + timeout;
         std::chrono::steady_clock::now() < deadline;) {
      std::smatch m;
      const std::string text = logText();
      if (std::regex_search(text, m, pattern)) return m.size() > 1 ? m[1].str() : m[0].str();
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return std::nullopt;
  }
  std::string logText() const {
    std::ifstream in(log_);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  }
  const std::string& logPath() const { return log_; }
  pid_t pid() const { return pid_; }

  // SIGTERM (or `signal`) and wait; the exit status, -1 when killed by a signal. Idempotent.
  int stop(int signal = SIGTERM) {
    if (pid_ <= 0) return exit_code_;
    kill(pid_, signal);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return exit_code_;
  }

 private:
  std::string log_;
  pid_t pid_;
  int exit_code_ = -1;
};

}  // namespace flatland::testing
