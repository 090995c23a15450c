#pragma once
// Runs the coseek executable (COSEEK_BIN) with arguments, for end-to-end tests of the command line.

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace coseek::test {

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// `args` is appended to the executable's path and run by the shell.
inline CliRun run_coseek(const std::string& args) {
  CliRun r;
  const std::string command = std::string(COSEEK_BIN) + " " + args + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace coseek::test
