#pragma once
// A top-down picture of a scene: floor, walls, boxes in their colours, desks with their ids,
// chairs, targets, the robot's and the person's start poses with heading arrows, a scale bar and
// the scene's name. +x points right and +y up in the picture.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/sim/scene.hpp"

namespace coseek::sim {

struct TopDownOptions {
  double pixels_per_m = 50.0;
  int margin_px = 40;        // around the scene's bounds
  int title_height_px = 34;  // band above the scene for the name
  bool draw_desk_ids = true;
};

// An RGB picture, row-major, 3 bytes per pixel, row 0 at the top.
struct TopDownImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  // The mapping from the plane: world_min (m) lands margin_px from the left and bottom edges.
  Eigen::Vector2d world_min = Eigen::Vector2d::Zero();
  double pixels_per_m = 50.0;
  int margin_px = 40;

  // The pixel (column, row) showing world point p (m).
  [[nodiscard]] Eigen::Vector2i pixel_of(const Eigen::Vector2d& p) const;
  [[nodiscard]] Rgb at(int column, int row) const;
};

[[nodiscard]] TopDownImage render_top_down(const Scene& scene,
                                           const std::vector<Target>& targets = {},
                                           const TopDownOptions& options = {});
[[nodiscard]] std::string encode_png(const TopDownImage& image);

// The picture encoded as PNG.
[[nodiscard]] std::string render_top_down_png(const Scene& scene,
                                              const std::vector<Target>& targets = {},
                                              const TopDownOptions& options = {});

// Writes the PNG atomically (no half-written file on failure).
void write_top_down_png(const std::filesystem::path& path, const Scene& scene,
                        const std::vector<Target>& targets = {},
                        const TopDownOptions& options = {});

}  // namespace coseek::sim
