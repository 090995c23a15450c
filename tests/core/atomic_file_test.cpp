// Atomic output files: the file appears whole or not at all, and a path the user got wrong is
// bad input (coseek::Error naming it), not an internal failure.
#include "coseek/core/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "coseek/core/error.hpp"
#include "datasets/test_dirs.hpp"

namespace coseek {
namespace {

namespace fs = std::filesystem;

std::size_t entries(const fs::path& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), {}));
}

TEST(AtomicFile, WritesTheWholeFileAndLeavesNoTemporary) {
  const fs::path dir = test::scratch_dir("atomic_file_whole");
  write_bytes_atomically(dir / "a.txt", "hello\n");
  EXPECT_EQ(test::file_bytes(dir / "a.txt"), "hello\n");
  EXPECT_EQ(entries(dir), 1u);
}

TEST(AtomicFile, AFailingWriterLeavesTheOldFileAndNoTemporary) {
  const fs::path dir = test::scratch_dir("atomic_file_fail");
  write_bytes_atomically(dir / "a.txt", "old");
  EXPECT_THROW(write_file_atomically(dir / "a.txt",
                                     [](std::ostream& out) {
                                       out << "half";
                                       throw std::runtime_error("interrupted");
                                     }),
               std::runtime_error);
  EXPECT_EQ(test::file_bytes(dir / "a.txt"), "old");
  EXPECT_EQ(entries(dir), 1u);
}

TEST(AtomicFile, ADirectoryOrAMissingParentIsBadInputNamingThePath) {
  const fs::path dir = test::scratch_dir("atomic_file_dir");
  fs::create_directory(dir / "out");
  try {
    write_bytes_atomically(dir / "out", "x");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "out").string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(dir / "out"));
  EXPECT_EQ(entries(dir), 1u);
  EXPECT_THROW(write_bytes_atomically(dir / "missing" / "a.txt", "x"), Error);
  EXPECT_EQ(entries(dir), 1u);
}

}  // namespace
}  // namespace coseek
