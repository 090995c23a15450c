#include "coseek/core/npy.hpp"

#include <cstring>
#include <string>

#include "coseek/core/error.hpp"

namespace coseek {
namespace {

void write_header(std::ostream& out, const char* descr, int rows, int cols) {
  std::string dict = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (" +
                     std::to_string(rows) + ", " + std::to_string(cols) + "), }";
  // Magic (6) + version (2) + header length (2) + dict + padding + '\n' is a multiple of 64.
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  const std::uint16_t len = static_cast<std::uint16_t>(dict.size());
  out.write("\x93NUMPY\x01\x00", 8);
  const char len_le[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  out.write(len_le, 2);
  out.write(dict.data(), static_cast<std::streamsize>(dict.size()));
}

void check_size(std::size_t n, int rows, int cols) {
  if (rows < 0 || cols < 0 || n != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols))
    throw Error("npy: data size does not match the shape");
}

}  // namespace

void write_npy(std::ostream& out, const std::vector<double>& data, int rows, int cols) {
  check_size(data.size(), rows, cols);
  static_assert(sizeof(double) == 8, "float64");
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  if (first != 1) throw Error("npy: big-endian hosts are not supported");
  write_header(out, "<f8", rows, cols);
  out.write(reinterpret_cast<const char*>(data.data()),
            static_cast<std::streamsize>(data.size() * sizeof(double)));
}

void write_npy(std::ostream& out, const std::vector<std::uint8_t>& data, int rows, int cols) {
  check_size(data.size(), rows, cols);
  write_header(out, "|u1", rows, cols);
  out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
}

}  // namespace coseek
