// Linked into every test executable. ctest runs each test case as its own process, several at
// once, and test cases make scratch directories under $COSEEK_TEST_TMP by fixed names: give each
// process its own root, $COSEEK_TEST_TMP/p<pid>, so that parallel cases never share one. The
// directory is removed when the process ends.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace {

struct PerProcessTmp {
  std::filesystem::path dir;
  PerProcessTmp() {
    const char* root = std::getenv("COSEEK_TEST_TMP");
    const std::filesystem::path base = root && *root ? root : "/tmp/coseek_test_tmp";
    dir = base / ("p" + std::to_string(::getpid()));
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    ::setenv("COSEEK_TEST_TMP", dir.c_str(), 1);
  }
  ~PerProcessTmp() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

const PerProcessTmp kPerProcessTmp;

}  // namespace
