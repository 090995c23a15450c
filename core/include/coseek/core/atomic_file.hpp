#pragma once
// Output that is never half-written: write to a temporary file beside the target, then rename.
// A directory output (a recorded sequence) is built in a temporary directory and renamed into
// place when complete.

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace coseek {

// Throws coseek::Error naming `path` when a file cannot be written there: its directory does not
// exist, or it is a directory. Commands that write several files check them all first.
void check_output_file(const std::filesystem::path& path);

// Calls write(stream) on a temporary file next to `path`, flushes, then renames it to `path`.
// On any exception the temporary file is removed and the exception rethrown.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write, bool binary = false);

// Writes `bytes` to `path` atomically.
void write_bytes_atomically(const std::filesystem::path& path, const std::string& bytes);

// A directory that appears at `final_path` only when commit() is called. Until then its contents
// live in "<final_path>.partial-<pid>"; the destructor removes that directory when commit() was
// not reached (an exception, an interrupted run).
// The marker file a committed StagedDirectory holds; only directories with it are replaced.
inline constexpr const char* kOutputMarker = ".coseek-output";

class StagedDirectory {
 public:
  explicit StagedDirectory(std::filesystem::path final_path);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  [[nodiscard]] const std::filesystem::path& staging_path() const { return staging_; }
  [[nodiscard]] const std::filesystem::path& final_path() const { return final_; }
  // Moves the staged directory to final_path, replacing an earlier coseek output there.
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace coseek
