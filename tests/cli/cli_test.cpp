// End-to-end checks of the command line's contract: help, exit codes, one clear message.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <string>

#include "datasets/test_dirs.hpp"
#include "support/run_coseek.hpp"

namespace {

using Result = coseek::test::CliRun;
Result run(const std::string& args) { return coseek::test::run_coseek(args); }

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

TEST(Cli, UnknownCommandIsNamed) {
  Result r = run("frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("coseek: error: unknown command 'frobnicate'"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("version"), std::string::npos) << r.output;  // the commands listed
  r = run("-q bench frob");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown command 'bench frob'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sensors"), std::string::npos) << r.output;
}

TEST(Cli, NegativeValuesOfUnsignedOptionsAreRefused) {
  for (const std::string args : {"run --seed -1 --out /nonexistent/x",
                                 "record --scene office "
                                 "--frames -1 --out /nonexistent/x"}) {
    const Result r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_NE(r.output.find("must not be negative, got -1"), std::string::npos) << r.output;
  }
}

TEST(Cli, ADirectoryGivenAsAnOutputFileIsBadInput) {
  const std::string dir = coseek::test::scratch_dir("cli_out_dir").string();
  for (const std::string args : {"scene render office --out " + dir,
                                 "scene generate --seed 1 --desks 4 --rooms 1 --out " + dir}) {
    const Result r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(dir + ": cannot write: it is a directory"), std::string::npos)
        << r.output;
  }
}

}  // namespace
