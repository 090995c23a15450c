#pragma once
// Small helpers shared by the dataset readers (private to the datasets module).

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "coseek/core/error.hpp"

namespace coseek::datasets::detail {

// Whole file as bytes; std::nullopt when it cannot be opened.
inline std::optional<std::string> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return ss.str();
}

inline std::vector<std::string> split_ws(const std::string& line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// Parses a whole token as a double ("inf" and "nan" accepted by strtod).
inline std::optional<double> parse_double(const std::string& token) {
  if (token.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (end != token.c_str() + token.size()) return std::nullopt;
  if (errno == ERANGE && std::isfinite(v) && v != 0.0) return std::nullopt;
  return v;
}

inline std::optional<long long> parse_int(const std::string& token) {
  if (token.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(token.c_str(), &end, 10);
  if (end != token.c_str() + token.size() || errno == ERANGE) return std::nullopt;
  return v;
}

// A finite double or an Error "FILE:LINE: <what> is not a number: 'token'".
inline double finite_or_throw(const std::string& token, const std::string& file, int line,
                              const std::string& what) {
  const auto v = parse_double(token);
  if (!v || !std::isfinite(*v)) {
    throw Error::at_line(file, line, what + " is not a finite number: '" + token + "'");
  }
  return *v;
}

// Only the first 60 characters of a bad line go into a message.
inline std::string excerpt(const std::string& line) {
  std::string s = line;
  while (!s.empty() && (s.back() == '\r' || s.back() == '\n')) s.pop_back();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

}  // namespace coseek::datasets::detail
