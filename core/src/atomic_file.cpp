#include "coseek/core/atomic_file.hpp"

#include <unistd.h>

#include <fstream>
#include <system_error>

#include "coseek/core/error.hpp"

namespace coseek {
namespace fs = std::filesystem;

namespace {
fs::path temporary_beside(const fs::path& path) {
  fs::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid());
  return tmp;
}
}  // namespace

void check_output_file(const fs::path& path) {
  if (path.has_parent_path() && !fs::exists(path.parent_path())) {
    throw Error::in_file(path.string(), "cannot write: directory " + path.parent_path().string() +
                                            " does not exist");
  }
  if (fs::is_directory(path)) {
    throw Error::in_file(path.string(), "cannot write: it is a directory; give a file name");
  }
}

void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write,
                           bool binary) {
  check_output_file(path);
  const fs::path tmp = temporary_beside(path);
  try {
    {
      std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
      if (!out) throw Error::in_file(path.string(), "cannot open for writing");
      write(out);
      out.flush();
      if (!out) throw Error::in_file(path.string(), "write failed");
    }
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void write_bytes_atomically(const fs::path& path, const std::string& bytes) {
  write_file_atomically(
      path,
      [&](std::ostream& out) {
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      },
      true);
}

StagedDirectory::StagedDirectory(fs::path final_path) : final_(std::move(final_path)) {
  if (final_.has_filename() == false) final_ = final_.parent_path();
  if (fs::exists(final_) && (!fs::is_directory(final_) ||
                             (!fs::is_empty(final_) && !fs::exists(final_ / kOutputMarker)))) {
    throw Error::in_file(final_.string(),
                         "exists and is not a coseek output; remove it or choose another path");
  }
  staging_ = final_;
  staging_ += ".partial-" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw Error::in_file(final_.string(), "cannot create directory: " + ec.message());
}

StagedDirectory::~StagedDirectory() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagedDirectory::commit() {
  std::error_code ec;
  { std::ofstream marker(staging_ / kOutputMarker); }
  if (fs::exists(final_)) {
    // Only replace what coseek wrote itself (an earlier output with the marker) or an empty dir.
    if (!fs::is_directory(final_) ||
        (!fs::is_empty(final_) && !fs::exists(final_ / kOutputMarker))) {
      throw Error::in_file(final_.string(),
                           "exists and is not a coseek output; remove it or choose another path");
    }
    fs::remove_all(final_, ec);
    if (ec)
      throw Error::in_file(final_.string(), "cannot replace existing output: " + ec.message());
  }
  fs::rename(staging_, final_, ec);
  if (ec)
    throw Error::in_file(final_.string(),
                         "cannot move finished output into place: " + ec.message());
  committed_ = true;
}

}  // namespace coseek
