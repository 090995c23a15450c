#pragma once
// Scratch directories for the dataset tests: $COSEEK_TEST_TMP/<name>, emptied first.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace coseek::test {

inline std::filesystem::path scratch_dir(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  std::filesystem::path dir =
      std::filesystem::path(root && *root ? root : "/tmp/coseek_test_tmp") / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void put_file(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

}  // namespace coseek::test
