// Runs one of this build's binaries (bin/NAME) to the end, for tests of command lines.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace flatland::testing {

struct ProcessResult {
  int exit_code;
  std::string output;
};

// Runs bin/`binary` with `args` (in folder `cwd` when given), stdout and stderr together.
inline ProcessResult runBinary(const std::string& binary, const std::string& args,
                               const std::string& cwd = {}) {
  const std::string command = (cwd.empty() ? "" : "cd " + cwd + " && ") +
                              std::string(FLATLAND_BINARY_DIR) + "/bin/" + binary + " " + args +
                              " 2>&1";
  ProcessResult run{-1, {}};
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return run;
  std::array<char, 4096> buffer{};
  while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe))
    run.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

}  // namespace flatland::testing
