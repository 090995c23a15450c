#pragma once
// ROS map_server map files: a YAML description plus a PGM image (P5 binary, P2 ASCII read too).
//
// YAML keys: image (path relative to the YAML file's folder, or absolute), resolution (m/cell),
// origin [x, y, yaw] (pose of the lower-left pixel's lower-left corner in the world), negate
// (0/1), occupied_thresh (default 0.65), free_thresh (default 0.196), mode (trinary | scale |
// raw; default trinary). PGM row 0 is the top of the map (max y); the grid here has iy growing
// with world y, so rows are flipped on reading and writing.
//
// Pixel p (scaled to 0..255) gives occ = (255 - p) / 255, or p / 255 when negate is 1; occ >
// occupied_thresh is occupied, occ < free_thresh is free, anything else unknown (as map_server).
// In raw mode the pixel is the value itself: 0..100 a percentage, anything above unknown.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "coseek/geometry/grid2.hpp"
#include "coseek/mapping/cell_state.hpp"

namespace coseek::mapping {

enum class MapMode { kTrinary, kScale, kRaw };

struct MapFileOptions {
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  MapMode mode = MapMode::kTrinary;
};

// A map as read from or written to a map_server file pair.
struct MapFile {
  geometry::Grid2 grid;         // origin_x/y = YAML origin x, y; resolution from the YAML
  double origin_yaw_rad = 0.0;  // YAML origin yaw (kept, not applied: the grid is axis-aligned)
  // Per cell, row-major with iy up (geometry::Grid2 order).
  std::vector<CellState> states;
  // Occupancy probability per cell in [0, 1] as the pixel encodes it; for unknown cells in
  // trinary mode it is the pixel's value too (0.196 for ROS's grey 205), so use `states` for the
  // class.
  std::vector<float> occupancy;
  MapFileOptions options;
  std::filesystem::path image;  // image path as written in the YAML

  [[nodiscard]] CellState state(const geometry::Cell& c) const { return states[grid.index(c)]; }
};

// Reads a map_server YAML and its image. Throws coseek::Error naming the file (and the line for
// YAML problems): missing or mistyped keys, unknown mode, unreadable or malformed PGM (wrong
// magic, bad header, truncated pixel data), thresholds out of order.
[[nodiscard]] MapFile read_map(const std::filesystem::path& yaml_path);

// Reads a PGM (P5 or P2) into 8-bit pixels, top row first; maxval other than 255 is rescaled.
struct PgmImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // row-major, row 0 = top
};
[[nodiscard]] PgmImage read_pgm(const std::filesystem::path& path);

// Writes `yaml_path` and the P5 image beside it (same stem, ".pgm"), both atomically. In
// trinary mode pixels are 254 free / 0 occupied / 205 unknown (inverted when negate is set); in
// scale mode free and occupied cells get round(255 * (1 - occ)) (or 255 * occ when negated) and
// unknown cells 205 (50 when negated). Raw mode writes round(100 * occ), unknown 255.
void write_map(const std::filesystem::path& yaml_path, const MapFile& map);

// Builds a MapFile from per-cell states and occupancy probabilities (grid order).
[[nodiscard]] MapFile make_map_file(const geometry::Grid2& grid, std::vector<CellState> states,
                                    std::vector<float> occupancy,
                                    const MapFileOptions& options = {});

}  // namespace coseek::mapping
