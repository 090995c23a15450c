#pragma once
// LabelMap (thesis 3.1.1, Figure 3.1): per-cell layers over the occupancy grid, the map the
// robot plans on and shows: occupancy state, desk id (written by the desk detector), frontier
// id, and coverage flags (desk surface seen by the robot, searched by the person as estimated,
// predicted for the person, robot path, person path). Rendered to PNG with a legend; written and
// read as JSON (schemas in docs/mapping_grid.md).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/mapping/cell_state.hpp"
#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/occupancy_grid.hpp"

namespace coseek::mapping {

// Coverage flags, one bit each.
enum Coverage : std::uint8_t {
  kSeenByRobot = 1u << 0,         // desk surface seen by the robot's camera
  kSearchedByPerson = 1u << 1,    // searched by the person, as estimated (thesis 3.3.1)
  kPredictedForPerson = 1u << 2,  // predicted to be searched by the person (thesis 3.3.2)
  kRobotPath = 1u << 3,
  kPersonPath = 1u << 4,
};
inline constexpr int kCoverageLayers = 5;
// JSON / legend names of the coverage layers, by bit position.
[[nodiscard]] const char* coverage_name(int bit);

class LabelMap {
 public:
  LabelMap() = default;
  explicit LabelMap(const geometry::Grid2& grid);

  // Copies the occupancy states; when the grid has grown (same resolution, aligned, containing
  // the old one) the other layers are moved along, otherwise they are cleared.
  void update_occupancy(const OccupancyGrid& grid);
  void set_occupancy(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states);
  // Replaces the frontier layer.
  void set_frontiers(const std::vector<Frontier>& frontiers);

  [[nodiscard]] const geometry::Grid2& grid() const { return grid_; }
  [[nodiscard]] CellState state(const geometry::Cell& c) const {
    return static_cast<CellState>(states_[grid_.index(c)]);
  }
  [[nodiscard]] std::uint16_t desk_id(const geometry::Cell& c) const {
    return desk_ids_[grid_.index(c)];
  }
  void set_desk_id(const geometry::Cell& c, std::uint16_t id) { desk_ids_[grid_.index(c)] = id; }
  void clear_desk_ids();
  [[nodiscard]] int frontier_id(const geometry::Cell& c) const {
    return frontier_ids_[grid_.index(c)];
  }
  [[nodiscard]] std::uint8_t coverage(const geometry::Cell& c) const {
    return coverage_[grid_.index(c)];
  }
  void add_coverage(const geometry::Cell& c, std::uint8_t flags) {
    coverage_[grid_.index(c)] |= flags;
  }
  void set_coverage(const geometry::Cell& c, std::uint8_t flags) {
    coverage_[grid_.index(c)] = flags;
  }
  // Clears the given flags everywhere.
  void clear_coverage(std::uint8_t flags);
  // Marks every cell a polyline (world metres) passes through (exact traversal).
  void mark_path(const std::vector<Eigen::Vector2d>& points_world, std::uint8_t flags);
  // Marks the cells whose centre lies within radius_m of a point.
  void mark_disc(const Eigen::Vector2d& center_world, double radius_m, std::uint8_t flags);
  // Number of cells with all of `flags` set.
  [[nodiscard]] std::size_t count(std::uint8_t flags) const;

  [[nodiscard]] const std::vector<std::uint8_t>& states() const { return states_; }
  [[nodiscard]] const std::vector<std::uint16_t>& desk_ids() const { return desk_ids_; }
  [[nodiscard]] const std::vector<std::int32_t>& frontier_ids() const { return frontier_ids_; }
  [[nodiscard]] const std::vector<std::uint8_t>& coverage_layer() const { return coverage_; }

 private:
  void resize_to(const geometry::Grid2& grid);

  geometry::Grid2 grid_;
  std::vector<std::uint8_t> states_;
  std::vector<std::uint16_t> desk_ids_;
  std::vector<std::int32_t> frontier_ids_;
  std::vector<std::uint8_t> coverage_;
};

// ---- Rendering ----
struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8& a, const Rgb8& b) {
    return a.r == b.r && a.g == b.g && a.b == b.b;
  }
};
// The colours of the picture (documented in docs/mapping_grid.md).
struct LabelMapColors {
  Rgb8 unknown{150, 150, 150};
  Rgb8 free{255, 255, 255};
  Rgb8 occupied{0, 0, 0};
  Rgb8 frontier{0, 170, 0};
  Rgb8 seen_by_robot{120, 190, 255};
  Rgb8 searched_by_person{255, 170, 80};
  Rgb8 predicted_for_person{200, 140, 255};
  Rgb8 robot_path{0, 60, 220};
  Rgb8 person_path{220, 0, 0};
  double overlay_alpha = 0.55;  // coverage tints over the base colour
};
// Desk colour by id (a fixed palette of 10, cycled).
[[nodiscard]] Rgb8 desk_color(int desk_id);

struct LabelMapRenderOptions {
  int pixels_per_cell = 0;  // 0: chosen so that the map is about 800 px on its longer side
  bool legend = true;
  bool desk_labels = true;  // draw each desk's id at its centroid
  LabelMapColors colors;
};

// An RGB picture, row 0 at the top (max y of the map).
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
  [[nodiscard]] Rgb8 at(int x, int y) const {
    const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// The map part of the picture: cell (ix, iy) covers pixels [ix*s, (ix+1)*s) x
// [(H-1-iy)*s, (H-iy)*s), s = pixels per cell; the legend panel, if any, is to the right.
[[nodiscard]] RgbImage render_label_map(const LabelMap& map,
                                        const LabelMapRenderOptions& options = {});
// The pixels per cell render_label_map() uses for this map and these options.
[[nodiscard]] int label_map_scale(const LabelMap& map, const LabelMapRenderOptions& options);
// Writes the rendered picture as PNG (atomically).
void write_label_map_png(const std::filesystem::path& path, const LabelMap& map,
                         const LabelMapRenderOptions& options = {});

// ---- JSON files ----
// Frontiers: {"format": "coseek-frontiers", "version": 1, "grid": {...}, "frontiers": [...]}.
void write_frontiers_json(const std::filesystem::path& path, const geometry::Grid2& grid,
                          const std::vector<Frontier>& frontiers);
struct FrontiersFile {
  geometry::Grid2 grid;
  std::vector<Frontier> frontiers;
};
[[nodiscard]] FrontiersFile read_frontiers_json(const std::filesystem::path& path);

// Coverage: {"format": "coseek-coverage", "version": 1, "grid": {...}, "layers": {name: runs}}
// with runs [iy, ix_begin, ix_end) of consecutive flagged cells per row.
void write_coverage_json(const std::filesystem::path& path, const LabelMap& map);
// Reads coverage flags into `map` (whose grid must equal the file's).
void read_coverage_json(const std::filesystem::path& path, LabelMap& map);

}  // namespace coseek::mapping
