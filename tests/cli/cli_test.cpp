// End-to-end checks of the command line's contract: help, exit codes, one clear message.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <string>

namespace {

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

Result run(const std::string& args) {
  const std::string cmd = std::string(COSEEK_BIN) + " " + args + " 2>&1";
  Result r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(Cli, HelpExitsZeroAndListsCommands) {
  const Result r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("Subcommands:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("version"), std::string::npos) << r.output;
}

TEST(Cli, SubcommandHelpExitsZero) {
  const Result r = run("version --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("Usage:"), std::string::npos) << r.output;
}

TEST(Cli, NoCommandIsBadArguments) {
  const Result r = run("");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("coseek: error:"), std::string::npos) << r.output;
}

TEST(Cli, UnknownOptionIsBadArguments) {
  const Result r = run("version --no-such-option");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("coseek: error:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--no-such-option"), std::string::npos) << r.output;
}

}  // namespace
