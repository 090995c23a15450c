#include "coseek/mapping/label_map.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/mapping/ray_traversal.hpp"

namespace coseek::mapping {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kCoverageNames[kCoverageLayers] = {
    "seen_by_robot", "searched_by_person", "predicted_for_person", "robot_path", "person_path"};

json grid_json(const geometry::Grid2& g) {
  return {{"origin", {g.origin_x, g.origin_y}},
          {"resolution", g.resolution},
          {"width", g.width},
          {"height", g.height}};
}

json load_json(const fs::path& path, const char* format) {
  std::ifstream in(path);
  if (!in) throw Error::in_file(path.string(), "cannot open the file");
  json j;
  try {
    in >> j;
  } catch (const json::parse_error& e) {
    throw Error::in_file(path.string(), std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("format", std::string()) != format) {
    throw Error::in_file(path.string(), std::string("not a ") + format + " file (\"format\")");
  }
  if (j.value("version", 0) != 1) {
    throw Error::in_file(path.string(), "unsupported version (expected 1)");
  }
  return j;
}

geometry::Grid2 grid_from_json(const json& j, const fs::path& path) {
  try {
    const json& g = j.at("grid");
    geometry::Grid2 grid;
    grid.origin_x = g.at("origin").at(0).get<double>();
    grid.origin_y = g.at("origin").at(1).get<double>();
    grid.resolution = g.at("resolution").get<double>();
    grid.width = g.at("width").get<int>();
    grid.height = g.at("height").get<int>();
    if (!(grid.resolution > 0.0) || grid.width < 1 || grid.height < 1) {
      throw Error::in_file(path.string(), "\"grid\": bad resolution or size");
    }
    return grid;
  } catch (const json::exception& e) {
    throw Error::in_file(path.string(), std::string("\"grid\": ") + e.what());
  }
}

cv::Scalar bgr(const Rgb8& c) { return cv::Scalar(c.b, c.g, c.r); }

Rgb8 blend(const Rgb8& base, const Rgb8& over, double alpha) {
  auto mix = [alpha](int a, int b) {
    return static_cast<std::uint8_t>(std::lround((1.0 - alpha) * a + alpha * b));
  };
  return {mix(base.r, over.r), mix(base.g, over.g), mix(base.b, over.b)};
}

constexpr int kLegendWidth = 250;

}  // namespace

const char* coverage_name(int bit) {
  return bit >= 0 && bit < kCoverageLayers ? kCoverageNames[bit] : "";
}

LabelMap::LabelMap(const geometry::Grid2& grid) { resize_to(grid); }

void LabelMap::resize_to(const geometry::Grid2& grid) {
  grid_ = grid;
  states_.assign(grid.size(), static_cast<std::uint8_t>(CellState::kUnknown));
  desk_ids_.assign(grid.size(), 0);
  frontier_ids_.assign(grid.size(), 0);
  coverage_.assign(grid.size(), 0);
}

void LabelMap::update_occupancy(const OccupancyGrid& grid) {
  set_occupancy(grid.grid(), grid.states());
}

void LabelMap::set_occupancy(const geometry::Grid2& grid, const std::vector<std::uint8_t>& states) {
  if (states.size() != grid.size()) throw Error("label map: state layer does not match the grid");
  if (!(grid == grid_)) {
    const geometry::Grid2 old = grid_;
    const double fx = (old.origin_x - grid.origin_x) / grid.resolution;
    const double fy = (old.origin_y - grid.origin_y) / grid.resolution;
    const int ox = static_cast<int>(std::lround(fx)), oy = static_cast<int>(std::lround(fy));
    const bool aligned = old.width > 0 && grid.resolution == old.resolution &&
                         std::abs(fx - ox) < 1e-6 && std::abs(fy - oy) < 1e-6 && ox >= 0 &&
                         oy >= 0 && ox + old.width <= grid.width && oy + old.height <= grid.height;
    const std::vector<std::uint16_t> desks = desk_ids_;
    const std::vector<std::int32_t> fronts = frontier_ids_;
    const std::vector<std::uint8_t> cover = coverage_;
    resize_to(grid);
    if (aligned) {
      for (int y = 0; y < old.height; ++y) {
        for (int x = 0; x < old.width; ++x) {
          const std::size_t i = old.index({x, y}), j = grid.index({x + ox, y + oy});
          desk_ids_[j] = desks[i];
          frontier_ids_[j] = fronts[i];
          coverage_[j] = cover[i];
        }
      }
    }
  }
  states_ = states;
}

void LabelMap::set_frontiers(const std::vector<Frontier>& frontiers) {
  std::fill(frontier_ids_.begin(), frontier_ids_.end(), 0);
  for (const Frontier& f : frontiers) {
    for (const geometry::Cell& c : f.cells) {
      if (grid_.contains(c)) frontier_ids_[grid_.index(c)] = f.id;
    }
  }
}

void LabelMap::clear_desk_ids() { std::fill(desk_ids_.begin(), desk_ids_.end(), 0); }

void LabelMap::clear_coverage(std::uint8_t flags) {
  for (std::uint8_t& c : coverage_) c = static_cast<std::uint8_t>(c & ~flags);
}

void LabelMap::mark_path(const std::vector<Eigen::Vector2d>& points_world, std::uint8_t flags) {
  auto mark = [&](const geometry::Cell& c) {
    if (grid_.contains(c)) coverage_[grid_.index(c)] |= flags;
    return true;
  };
  if (points_world.size() == 1) mark(grid_.cell_of(points_world[0]));
  for (std::size_t i = 1; i < points_world.size(); ++i) {
    traverse_ray(grid_, points_world[i - 1], points_world[i], mark);
  }
}

void LabelMap::mark_disc(const Eigen::Vector2d& center_world, double radius_m, std::uint8_t flags) {
  const geometry::Cell lo = grid_.cell_of(center_world - Eigen::Vector2d::Constant(radius_m));
  const geometry::Cell hi = grid_.cell_of(center_world + Eigen::Vector2d::Constant(radius_m));
  for (int y = std::max(0, lo.y); y <= std::min(grid_.height - 1, hi.y); ++y) {
    for (int x = std::max(0, lo.x); x <= std::min(grid_.width - 1, hi.x); ++x) {
      if ((grid_.center_of({x, y}) - center_world).squaredNorm() <= radius_m * radius_m) {
        coverage_[grid_.index({x, y})] |= flags;
      }
    }
  }
}

std::size_t LabelMap::count(std::uint8_t flags) const {
  return static_cast<std::size_t>(
      std::count_if(coverage_.begin(), coverage_.end(),
                    [flags](std::uint8_t c) { return (c & flags) == flags; }));
}

Rgb8 desk_color(int desk_id) {
  static const Rgb8 kPalette[10] = {{141, 90, 50},  {190, 120, 40}, {150, 150, 30}, {110, 70, 120},
                                    {170, 90, 90},  {90, 120, 60},  {130, 110, 90}, {200, 140, 100},
                                    {100, 90, 160}, {160, 60, 130}};
  return kPalette[((desk_id % 10) + 10) % 10];
}

int label_map_scale(const LabelMap& map, const LabelMapRenderOptions& options) {
  if (options.pixels_per_cell > 0) return options.pixels_per_cell;
  const int longer = std::max(1, std::max(map.grid().width, map.grid().height));
  return std::clamp(800 / longer, 1, 16);
}

RgbImage render_label_map(const LabelMap& map, const LabelMapRenderOptions& options) {
  const geometry::Grid2& g = map.grid();
  const LabelMapColors& col = options.colors;
  const int s = label_map_scale(map, options);
  const int map_w = g.width * s, map_h = g.height * s;
  const int legend_h = 40 + 26 * 11;
  const int img_w = map_w + (options.legend ? kLegendWidth : 0);
  const int img_h = options.legend ? std::max(map_h, legend_h) : map_h;
  cv::Mat img(img_h, img_w, CV_8UC3, cv::Scalar(255, 255, 255));
  const std::uint8_t area_flags[3] = {kSeenByRobot, kSearchedByPerson, kPredictedForPerson};
  const Rgb8 area_colors[3] = {col.seen_by_robot, col.searched_by_person, col.predicted_for_person};
  std::map<int, std::pair<Eigen::Vector2d, int>> desk_sums;  // desk id -> (sum of cells, count)
  for (int iy = 0; iy < g.height; ++iy) {
    const int row = g.height - 1 - iy;  // y up in the picture
    for (int ix = 0; ix < g.width; ++ix) {
      const geometry::Cell c{ix, iy};
      const CellState st = map.state(c);
      Rgb8 color = st == CellState::kFree       ? col.free
                   : st == CellState::kOccupied ? col.occupied
                                                : col.unknown;
      const int desk = map.desk_id(c);
      if (desk > 0) {
        color = desk_color(desk);
        auto it = desk_sums.find(desk);
        if (it == desk_sums.end()) {
          it = desk_sums.emplace(desk, std::make_pair(Eigen::Vector2d(0.0, 0.0), 0)).first;
        }
        auto& acc = it->second;
        acc.first += Eigen::Vector2d(ix + 0.5, row + 0.5);
        ++acc.second;
      }
      const std::uint8_t cover = map.coverage(c);
      for (int k = 0; k < 3; ++k) {
        if (cover & area_flags[k]) color = blend(color, area_colors[k], col.overlay_alpha);
      }
      if (map.frontier_id(c) > 0) color = col.frontier;
      if (cover & kRobotPath) color = col.robot_path;
      if (cover & kPersonPath) color = col.person_path;
      cv::rectangle(img, cv::Rect(ix * s, row * s, s, s), bgr(color), cv::FILLED);
    }
  }
  if (options.desk_labels) {
    for (const auto& [id, acc] : desk_sums) {
      const Eigen::Vector2d c = acc.first / acc.second * s;
      const std::string text = std::to_string(id);
      const double font = std::max(0.4, std::min(1.0, s * 0.12));
      int base = 0;
      const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, font, 1, &base);
      const cv::Point at(static_cast<int>(c.x()) - size.width / 2,
                         static_cast<int>(c.y()) + size.height / 2);
      cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(255, 255, 255), 3,
                  cv::LINE_AA);
      cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), 1,
                  cv::LINE_AA);
    }
  }
  if (options.legend) {
    const int x0 = map_w + 12;
    cv::rectangle(img, cv::Rect(map_w, 0, kLegendWidth, img_h), cv::Scalar(245, 245, 245),
                  cv::FILLED);
    cv::putText(img, "LabelMap", cv::Point(x0, 26), cv::FONT_HERSHEY_SIMPLEX, 0.65,
                cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
    const std::pair<const char*, Rgb8> entries[] = {
        {"unknown", col.unknown},
        {"free", col.free},
        {"occupied", col.occupied},
        {"desk (id)", desk_color(1)},
        {"frontier", col.frontier},
        {"seen by robot", blend(col.free, col.seen_by_robot, col.overlay_alpha)},
        {"searched by person (est.)", blend(col.free, col.searched_by_person, col.overlay_alpha)},
        {"predicted for person", blend(col.free, col.predicted_for_person, col.overlay_alpha)},
        {"robot path", col.robot_path},
        {"person path", col.person_path},
    };
    int y = 44;
    for (const auto& [name, color] : entries) {
      cv::rectangle(img, cv::Rect(x0, y, 20, 16), bgr(color), cv::FILLED);
      cv::rectangle(img, cv::Rect(x0, y, 20, 16), cv::Scalar(80, 80, 80), 1);
      cv::putText(img, name, cv::Point(x0 + 30, y + 13), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      y += 26;
    }
    // Scale bar: 1 m.
    const int bar = static_cast<int>(std::lround(s / g.resolution));
    if (bar > 4 && bar < kLegendWidth - 40) {
      cv::line(img, cv::Point(x0, y + 10), cv::Point(x0 + bar, y + 10), cv::Scalar(0, 0, 0), 2);
      cv::putText(img, "1 m", cv::Point(x0 + bar + 8, y + 15), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
  }
  RgbImage out;
  out.width = img_w;
  out.height = img_h;
  out.rgb.resize(static_cast<std::size_t>(img_w) * img_h * 3);
  for (int y = 0; y < img_h; ++y) {
    const cv::Vec3b* row = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < img_w; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * img_w + x) * 3;
      out.rgb[i] = row[x][2];
      out.rgb[i + 1] = row[x][1];
      out.rgb[i + 2] = row[x][0];
    }
  }
  return out;
}

void write_label_map_png(const fs::path& path, const LabelMap& map,
                         const LabelMapRenderOptions& options) {
  const RgbImage img = render_label_map(map, options);
  cv::Mat bgr_img(img.height, img.width, CV_8UC3);
  for (int y = 0; y < img.height; ++y) {
    cv::Vec3b* row = bgr_img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < img.width; ++x) {
      const Rgb8 c = img.at(x, y);
      row[x] = cv::Vec3b(c.b, c.g, c.r);
    }
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", bgr_img, png)) {
    throw Error::in_file(path.string(), "could not encode the PNG");
  }
  write_bytes_atomically(path, std::string(png.begin(), png.end()));
}

void write_frontiers_json(const fs::path& path, const geometry::Grid2& grid,
                          const std::vector<Frontier>& frontiers) {
  json list = json::array();
  for (const Frontier& f : frontiers) {
    json cells = json::array();
    for (const geometry::Cell& c : f.cells) cells.push_back({c.x, c.y});
    list.push_back(
        {{"id", f.id},
         {"length_m", f.length_m},
         {"centroid", {f.centroid_world.x(), f.centroid_world.y()}},
         {"bbox", {{"min", {f.bbox.min_x, f.bbox.min_y}}, {"max", {f.bbox.max_x, f.bbox.max_y}}}},
         {"cells", std::move(cells)}});
  }
  const json j = {{"format", "coseek-frontiers"},
                  {"version", 1},
                  {"grid", grid_json(grid)},
                  {"frontiers", std::move(list)}};
  write_bytes_atomically(path, j.dump(1) + "\n");
}

FrontiersFile read_frontiers_json(const fs::path& path) {
  const json j = load_json(path, "coseek-frontiers");
  FrontiersFile out;
  out.grid = grid_from_json(j, path);
  try {
    const json& list = j.at("frontiers");
    for (std::size_t k = 0; k < list.size(); ++k) {
      const json& fj = list.at(k);
      Frontier f;
      f.id = fj.at("id").get<int>();
      for (const json& c : fj.at("cells")) {
        const geometry::Cell cell{c.at(0).get<int>(), c.at(1).get<int>()};
        if (!out.grid.contains(cell)) {
          throw Error::in_file(path.string(),
                               "frontier " + std::to_string(k) + ": a cell lies outside the grid");
        }
        f.cells.push_back(cell);
        f.bbox.add(cell);
      }
      if (f.cells.empty()) {
        throw Error::in_file(path.string(), "frontier " + std::to_string(k) + " has no cells");
      }
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (const geometry::Cell& c : f.cells) sum += out.grid.center_of(c);
      f.centroid_world = sum / static_cast<double>(f.cells.size());
      f.length_m = static_cast<double>(f.cells.size()) * out.grid.resolution;
      out.frontiers.push_back(std::move(f));
    }
  } catch (const json::exception& e) {
    throw Error::in_file(path.string(), std::string("\"frontiers\": ") + e.what());
  }
  return out;
}

void write_coverage_json(const fs::path& path, const LabelMap& map) {
  const geometry::Grid2& g = map.grid();
  json layers = json::object();
  for (int bit = 0; bit < kCoverageLayers; ++bit) {
    const std::uint8_t flag = static_cast<std::uint8_t>(1u << bit);
    json runs = json::array();
    for (int y = 0; y < g.height; ++y) {
      int x = 0;
      while (x < g.width) {
        if (!(map.coverage({x, y}) & flag)) {
          ++x;
          continue;
        }
        const int begin = x;
        while (x < g.width && (map.coverage({x, y}) & flag)) ++x;
        runs.push_back({y, begin, x});
      }
    }
    layers[kCoverageNames[bit]] = std::move(runs);
  }
  const json j = {{"format", "coseek-coverage"},
                  {"version", 1},
                  {"grid", grid_json(g)},
                  {"layers", std::move(layers)}};
  write_bytes_atomically(path, j.dump() + "\n");
}

void read_coverage_json(const fs::path& path, LabelMap& map) {
  const json j = load_json(path, "coseek-coverage");
  const geometry::Grid2 grid = grid_from_json(j, path);
  if (!(grid == map.grid())) {
    throw Error::in_file(path.string(), "the coverage grid differs from the map's grid");
  }
  std::vector<std::uint8_t> layer(grid.size(), 0);
  try {
    const json& layers = j.at("layers");
    for (auto it = layers.begin(); it != layers.end(); ++it) {
      int bit = -1;
      for (int b = 0; b < kCoverageLayers; ++b) {
        if (it.key() == kCoverageNames[b]) bit = b;
      }
      if (bit < 0) throw Error::in_file(path.string(), "unknown coverage layer '" + it.key() + "'");
      for (const json& run : it.value()) {
        const int y = run.at(0).get<int>(), x0 = run.at(1).get<int>(), x1 = run.at(2).get<int>();
        if (y < 0 || y >= grid.height || x0 < 0 || x1 > grid.width || x0 >= x1) {
          throw Error::in_file(path.string(), "layer '" + it.key() + "': run outside the grid");
        }
        for (int x = x0; x < x1; ++x)
          layer[grid.index({x, y})] |= static_cast<std::uint8_t>(1u << bit);
      }
    }
  } catch (const json::exception& e) {
    throw Error::in_file(path.string(), std::string("\"layers\": ") + e.what());
  }
  for (std::size_t i = 0; i < layer.size(); ++i) map.set_coverage(grid.cell_at(i), layer[i]);
}

}  // namespace coseek::mapping
