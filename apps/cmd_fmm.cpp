// `coseek fmm`: travel times from points on a ROS map_server map (docs/fmm.md).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/npy.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/mapping/cell_occupancy.hpp"
#include "coseek/mapping/map_io.hpp"
#include "coseek/sim/scene_render.hpp"

namespace {
namespace g = coseek::geometry;

struct FmmArgs {
  std::string map;
  std::vector<std::string> sources;
  double speed_mps = 1.0;
  int order = 1;
  std::string out;
  std::string png;
  bool stats = false;
};

Eigen::Vector2d parse_point(const std::string& s) {
  const auto comma = s.find(',');
  if (comma == std::string::npos) throw coseek::Error("--source '" + s + "': expected X,Y");
  try {
    std::size_t used_x = 0, used_y = 0;
    const std::string xs = s.substr(0, comma), ys = s.substr(comma + 1);
    const double x = std::stod(xs, &used_x), y = std::stod(ys, &used_y);
    if (used_x != xs.size() || used_y != ys.size() || !std::isfinite(x) || !std::isfinite(y)) {
      throw std::invalid_argument("trailing");
    }
    return {x, y};
  } catch (const std::logic_error&) {
    throw coseek::Error("--source '" + s + "': expected two numbers X,Y (metres)");
  }
}

// Rows flipped so that row 0 is the top of the map, as in the PGM.
std::vector<double> image_order(const std::vector<double>& t, const g::Grid2& grid) {
  std::vector<double> out(t.size());
  for (int y = 0; y < grid.height; ++y) {
    std::copy_n(t.begin() + static_cast<std::ptrdiff_t>(y) * grid.width, grid.width,
                out.begin() + static_cast<std::ptrdiff_t>(grid.height - 1 - y) * grid.width);
  }
  return out;
}

// Viridis-like ramp through five anchors, t in [0, 1].
void ramp(double t, std::uint8_t* rgb) {
  static const double kAnchors[5][3] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  const double x = std::clamp(t, 0.0, 1.0) * 4.0;
  const int k = std::min(3, static_cast<int>(x));
  const double f = x - k;
  for (int c = 0; c < 3; ++c) {
    rgb[c] = static_cast<std::uint8_t>(kAnchors[k][c] + f * (kAnchors[k + 1][c] - kAnchors[k][c]));
  }
}

// Reached cells coloured by time (dark = near), walls black, unknown grey, unreached free white.
void write_png(const std::string& path, const std::vector<double>& img_t, const g::Grid2& grid,
               const std::vector<g::Occupancy>& occ) {
  double t_max = 0.0;
  for (double t : img_t) {
    if (std::isfinite(t)) t_max = std::max(t_max, t);
  }
  coseek::sim::TopDownImage img;
  img.width = grid.width;
  img.height = grid.height;
  img.rgb.assign(grid.size() * 3, 0);
  for (int r = 0; r < grid.height; ++r) {
    for (int c = 0; c < grid.width; ++c) {
      const std::size_t k = static_cast<std::size_t>(r) * grid.width + c;
      std::uint8_t* px = &img.rgb[3 * k];
      if (std::isfinite(img_t[k])) {
        ramp(t_max > 0.0 ? img_t[k] / t_max : 0.0, px);
        continue;
      }
      const g::Occupancy o = occ[grid.index({c, grid.height - 1 - r})];
      const std::uint8_t v =
          o == g::Occupancy::kOccupied ? 0 : (o == g::Occupancy::kUnknown ? 128 : 255);
      px[0] = px[1] = px[2] = v;
    }
  }
  coseek::write_bytes_atomically(path, coseek::sim::encode_png(img));
}

int run(const FmmArgs& a) {
  if (!(a.speed_mps > 0.0) || !std::isfinite(a.speed_mps)) {
    throw coseek::Error("--speed must be a positive number (m/s)");
  }
  if (a.order != 1 && a.order != 2) throw coseek::Error("--order must be 1 or 2");
  // Both outputs are checked before either is written: no T.npy without its picture.
  coseek::check_output_file(a.out);
  if (!a.png.empty()) coseek::check_output_file(a.png);
  std::vector<Eigen::Vector2d> points;
  for (const std::string& s : a.sources) points.push_back(parse_point(s));
  const coseek::mapping::MapFile map = coseek::mapping::read_map(a.map);
  const g::Grid2& grid = map.grid;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!grid.cell_in_grid(points[k])) {
      std::ostringstream msg;
      msg << a.map << ": source " << a.sources[k] << " lies outside the map (x in ["
          << grid.min_corner().x() << ", " << grid.max_corner().x() << "], y in ["
          << grid.min_corner().y() << ", " << grid.max_corner().y() << "])";
      throw coseek::Error(msg.str());
    }
  }
  std::vector<g::Occupancy> occ(grid.size());
  for (std::size_t i = 0; i < occ.size(); ++i)
    occ[i] = coseek::mapping::occupancy_of(map.states[i]);
  g::SpeedOptions so;
  so.nominal_speed_mps = a.speed_mps;
  const g::SpeedMap speeds(grid, occ, so);
  g::TravelTimeOptions to;
  to.order = a.order;
  const auto t0 = std::chrono::steady_clock::now();
  const g::TravelTimeField field(speeds, g::FieldSources{points, {}}, to);
  const double solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const std::vector<double> img_t = image_order(field.times(), grid);
  coseek::write_file_atomically(
      a.out, [&](std::ostream& o) { coseek::write_npy(o, img_t, grid.height, grid.width); }, true);
  if (!a.png.empty()) {
    try {
      write_png(a.png, img_t, grid, occ);
    } catch (...) {
      std::error_code ec;
      std::filesystem::remove(a.out, ec);  // the picture failed: no half of the output stays
      throw;
    }
  }
  if (a.stats) {
    nlohmann::json j = {{"solve_ms", solve_ms},  {"reachable_cells", field.reachable_cells()},
                        {"cells", grid.size()},  {"width", grid.width},
                        {"height", grid.height}, {"resolution_m", grid.resolution}};
    std::cout << j.dump() << '\n';
  }
  coseek::app::info("wrote " + a.out + " (" + std::to_string(field.reachable_cells()) +
                    " reachable cells)");
  return 0;
}

const coseek::app::CommandRegistration kFmm{
    "fmm", "Travel times (Fast Marching) from points on a ROS map_server map, as .npy",
    [](CLI::App& sub) -> coseek::app::RunFn {
      auto a = std::make_shared<FmmArgs>();
      sub.add_option("--map", a->map, "map_server YAML file")->required();
      sub.add_option("--source", a->sources, "source point X,Y in map coordinates (m); repeatable")
          ->required();
      sub.add_option("--speed", a->speed_mps, "speed in free cells (m/s)")->capture_default_str();
      sub.add_option("--order", a->order, "1 (first-order upwind) or 2")->capture_default_str();
      sub.add_option("--out", a->out, "output .npy (float64 seconds, inf = unreachable)")
          ->required();
      sub.add_option("--png", a->png, "also write a colour picture");
      sub.add_flag("--stats", a->stats, "print JSON with solve_ms and reachable_cells");
      return [a] { return run(*a); };
    }};

}  // namespace
