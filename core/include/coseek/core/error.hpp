#pragma once
// The one exception type for bad input (malformed files, bad arguments, impossible requests).
// The command line catches it, prints its message once and exits with code 2. Expected outcomes
// ("no path", "no desk") are values, never exceptions.

#include <stdexcept>
#include <string>

namespace coseek {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}

  // "FILE: message"
  static Error in_file(const std::string& file, const std::string& message) {
    return Error(file + ": " + message);
  }
  // "FILE:LINE: message" (line 1-based)
  static Error at_line(const std::string& file, int line, const std::string& message) {
    return Error(file + ":" + std::to_string(line) + ": " + message);
  }
  // "FILE:LINE:COLUMN: message" (both 1-based)
  static Error at(const std::string& file, int line, int column, const std::string& message) {
    return Error(file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message);
  }
};

}  // namespace coseek
