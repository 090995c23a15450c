#pragma once
// NumPy .npy (format version 1.0) for 2D arrays, so users load outputs with numpy.load.

#include <cstdint>
#include <ostream>
#include <vector>

namespace coseek {

// Writes a C-order array of shape (rows, cols) of little-endian float64 ('<f8').
void write_npy(std::ostream& out, const std::vector<double>& data, int rows, int cols);
// Same for uint8 ('|u1').
void write_npy(std::ostream& out, const std::vector<std::uint8_t>& data, int rows, int cols);

}  // namespace coseek
