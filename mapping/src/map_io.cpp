#include "coseek/mapping/map_io.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"

namespace coseek::mapping {
namespace {

namespace fs = std::filesystem;

// Shortest decimal text that reads back as the same double.
std::string exact_number(double v) {
  char buf[64];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof(buf), "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

int yaml_line(const YAML::Node& node) { return node.Mark().line >= 0 ? node.Mark().line + 1 : 1; }

double occ_of_pixel(int p, const MapFileOptions& o) {
  if (o.mode == MapMode::kRaw) return p / 100.0;
  return o.negate ? p / 255.0 : (255 - p) / 255.0;
}

CellState state_of_pixel(int p, const MapFileOptions& o) {
  if (o.mode == MapMode::kRaw && p > 100) return CellState::kUnknown;
  const double occ = occ_of_pixel(p, o);
  if (occ > o.occupied_thresh) return CellState::kOccupied;
  if (occ < o.free_thresh) return CellState::kFree;
  return CellState::kUnknown;
}

// The pixel for a cell: the preferred encoding when it decodes to the same state, else the
// nearest pixel value that does.
std::uint8_t pixel_of(CellState state, float occ, const MapFileOptions& o) {
  int preferred = 0;
  const bool probabilistic = o.mode != MapMode::kTrinary && std::isfinite(occ);
  if (o.mode == MapMode::kRaw) {
    preferred = state == CellState::kUnknown ? 255 : static_cast<int>(std::lround(100.0 * occ));
  } else if (state == CellState::kUnknown) {
    preferred = o.negate ? 50 : 205;
  } else if (probabilistic) {
    const double v = o.negate ? 255.0 * occ : 255.0 * (1.0 - occ);
    preferred = static_cast<int>(std::lround(v));
  } else if (state == CellState::kFree) {
    preferred = o.negate ? 1 : 254;
  } else {
    preferred = o.negate ? 255 : 0;
  }
  preferred = std::clamp(preferred, 0, 255);
  if (state_of_pixel(preferred, o) == state) return static_cast<std::uint8_t>(preferred);
  for (int d = 1; d < 256; ++d) {
    for (int p : {preferred - d, preferred + d}) {
      if (p >= 0 && p <= 255 && state_of_pixel(p, o) == state) return static_cast<std::uint8_t>(p);
    }
  }
  throw Error(std::string("map thresholds leave no pixel value for ") + to_string(state) +
              " cells (occupied_thresh " + exact_number(o.occupied_thresh) + ", free_thresh " +
              exact_number(o.free_thresh) + ")");
}

const char* mode_name(MapMode m) {
  switch (m) {
    case MapMode::kScale:
      return "scale";
    case MapMode::kRaw:
      return "raw";
    default:
      return "trinary";
  }
}

// PGM header tokens: whitespace separated, '#' starts a comment to the end of the line.
class PgmHeader {
 public:
  PgmHeader(const std::string& data, std::string file) : data_(data), file_(std::move(file)) {}
  int next_int(const char* what) {
    skip();
    const std::size_t start = pos_;
    while (pos_ < data_.size() && std::isdigit(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (pos_ == start) {
      throw Error::in_file(file_, std::string("bad PGM header: expected ") + what +
                                      (pos_ < data_.size() ? "" : " (file ends in the header)"));
    }
    const std::string token = data_.substr(start, pos_ - start);
    if (token.size() > 9)
      throw Error::in_file(file_, std::string("bad PGM header: ") + what + " too large");
    return std::stoi(token);
  }
  std::size_t pos() const { return pos_; }
  void skip() {
    while (pos_ < data_.size()) {
      const char c = data_[pos_];
      if (c == '#') {
        while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++pos_;
      } else {
        break;
      }
    }
  }
  void advance(std::size_t n) { pos_ += n; }

 private:
  const std::string& data_;
  std::string file_;
  std::size_t pos_ = 2;
};

}  // namespace

PgmImage read_pgm(const fs::path& path) {
  const std::string file = path.string();
  if (fs::is_directory(path)) throw Error::in_file(file, "is a directory, not a map image");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::in_file(file, "cannot open the map image");
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (data.size() < 2 || data[0] != 'P' || (data[1] != '5' && data[1] != '2')) {
    const std::string magic = data.substr(0, std::min<std::size_t>(2, data.size()));
    throw Error::in_file(file, "not a PGM image: magic number '" + magic +
                                   "', expected 'P5' (binary) or 'P2' (ASCII)");
  }
  const bool binary = data[1] == '5';
  PgmHeader header(data, file);
  PgmImage img;
  img.width = header.next_int("width");
  img.height = header.next_int("height");
  const int maxval = header.next_int("maxval");
  if (img.width < 1 || img.height < 1) throw Error::in_file(file, "bad PGM header: empty image");
  if (maxval < 1 || maxval > 65535) {
    throw Error::in_file(file,
                         "bad PGM header: maxval " + std::to_string(maxval) + " outside 1..65535");
  }
  const std::size_t count =
      static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  // The pixels are allocated only once the file is known to hold what the header claims.
  auto scale = [maxval](long v) -> std::uint8_t {
    if (maxval == 255) return static_cast<std::uint8_t>(v);
    return static_cast<std::uint8_t>((v * 255 + maxval / 2) / maxval);
  };
  if (binary) {
    // Exactly one whitespace character separates the header from the pixels.
    std::size_t pos = header.pos();
    if (pos >= data.size() || !std::isspace(static_cast<unsigned char>(data[pos]))) {
      throw Error::in_file(file, "bad PGM header: no pixel data after the header");
    }
    ++pos;
    const std::size_t bytes_per = maxval > 255 ? 2 : 1;
    const std::size_t need = count * bytes_per;
    if (data.size() - pos < need) {
      throw Error::in_file(file, "truncated PGM: expected " + std::to_string(need) +
                                     " bytes of pixel data for " + std::to_string(img.width) + "x" +
                                     std::to_string(img.height) + ", found " +
                                     std::to_string(data.size() - pos));
    }
    img.pixels.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      long v = static_cast<unsigned char>(data[pos + i * bytes_per]);
      if (bytes_per == 2) v = v * 256 + static_cast<unsigned char>(data[pos + i * 2 + 1]);
      if (v > maxval) {
        throw Error::in_file(
            file, "PGM pixel " + std::to_string(i) + " exceeds maxval " + std::to_string(maxval));
      }
      img.pixels[i] = scale(v);
    }
  } else {
    // Each value takes at least a digit and a separator.
    const std::size_t body = data.size() - std::min(data.size(), header.pos());
    if (body < 2 * count - 1) {
      throw Error::in_file(file, "truncated PGM: expected " + std::to_string(count) +
                                     " pixel values for " + std::to_string(img.width) + "x" +
                                     std::to_string(img.height) + ", the file holds " +
                                     std::to_string(body) + " bytes after the header");
    }
    img.pixels.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      header.skip();
      if (header.pos() >= data.size()) {
        throw Error::in_file(file, "truncated PGM: expected " + std::to_string(count) +
                                       " pixel values, found " + std::to_string(i));
      }
      const long v = header.next_int("a pixel value");
      if (v > maxval) {
        throw Error::in_file(
            file, "PGM pixel " + std::to_string(i) + " exceeds maxval " + std::to_string(maxval));
      }
      img.pixels[i] = scale(v);
    }
  }
  return img;
}

MapFile read_map(const fs::path& yaml_path) {
  const std::string file = yaml_path.string();
  std::ifstream in(yaml_path);
  if (!in) throw Error::in_file(file, "cannot open the map file");
  std::stringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::ParserException& e) {
    throw Error::at(file, e.mark.line + 1, e.mark.column + 1, e.msg);
  }
  if (!root.IsMap()) throw Error::at_line(file, yaml_line(root), "expected a mapping of map keys");

  auto require = [&](const char* key) {
    const YAML::Node n = root[key];
    if (!n) throw Error::at_line(file, 1, std::string("missing key '") + key + "'");
    return n;
  };
  auto as_double = [&](const YAML::Node& n, const std::string& what) {
    try {
      if (!n.IsScalar()) throw YAML::BadConversion(n.Mark());
      const double v = n.as<double>();
      if (!std::isfinite(v)) {
        throw Error::at_line(file, yaml_line(n),
                             "'" + what + "' must be finite, got " + n.Scalar());
      }
      return v;
    } catch (const YAML::Exception&) {
      throw Error::at_line(file, yaml_line(n), "'" + what + "' must be a number");
    }
  };
  const std::string known[] = {"image",           "resolution",  "origin", "negate",
                               "occupied_thresh", "free_thresh", "mode"};
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    if (std::find(std::begin(known), std::end(known), key) == std::end(known)) {
      throw Error::at_line(file, yaml_line(kv.first), "unknown key '" + key + "'");
    }
  }

  MapFile map;
  const YAML::Node image = require("image");
  if (!image.IsScalar() || image.Scalar().empty()) {
    throw Error::at_line(file, yaml_line(image), "'image' must be a file name");
  }
  map.image = image.Scalar();
  const YAML::Node res = require("resolution");
  map.grid.resolution = as_double(res, "resolution");
  if (!(map.grid.resolution > 0.0) || !std::isfinite(map.grid.resolution)) {
    throw Error::at_line(file, yaml_line(res), "'resolution' must be positive");
  }
  const YAML::Node origin = require("origin");
  if (!origin.IsSequence() || origin.size() != 3) {
    throw Error::at_line(file, yaml_line(origin), "'origin' must be a list [x, y, yaw]");
  }
  map.grid.origin_x = as_double(origin[0], "origin x");
  map.grid.origin_y = as_double(origin[1], "origin y");
  map.origin_yaw_rad = as_double(origin[2], "origin yaw");
  if (const YAML::Node n = root["negate"]) {
    bool negate = false;
    if (n.IsScalar() && (n.Scalar() == "0" || n.Scalar() == "1")) {
      negate = n.Scalar() == "1";
    } else {
      try {
        negate = n.as<bool>();
      } catch (const YAML::Exception&) {
        throw Error::at_line(file, yaml_line(n), "'negate' must be 0 or 1");
      }
    }
    map.options.negate = negate;
  }
  if (const YAML::Node n = root["occupied_thresh"]) {
    map.options.occupied_thresh = as_double(n, "occupied_thresh");
  }
  if (const YAML::Node n = root["free_thresh"])
    map.options.free_thresh = as_double(n, "free_thresh");
  if (!(map.options.free_thresh >= 0.0 && map.options.free_thresh <= map.options.occupied_thresh &&
        map.options.occupied_thresh <= 1.0)) {
    throw Error::at_line(file, yaml_line(root["occupied_thresh"] ? root["occupied_thresh"] : root),
                         "thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1");
  }
  if (const YAML::Node n = root["mode"]) {
    const std::string m = n.IsScalar() ? n.Scalar() : "";
    if (m == "trinary") {
      map.options.mode = MapMode::kTrinary;
    } else if (m == "scale") {
      map.options.mode = MapMode::kScale;
    } else if (m == "raw") {
      map.options.mode = MapMode::kRaw;
    } else {
      throw Error::at_line(file, yaml_line(n),
                           "'mode' must be trinary, scale or raw, not '" + m + "'");
    }
  }

  const fs::path image_path =
      map.image.is_absolute() ? map.image : yaml_path.parent_path() / map.image;
  const PgmImage img = read_pgm(image_path);
  map.grid.width = img.width;
  map.grid.height = img.height;
  map.states.resize(map.grid.size());
  map.occupancy.resize(map.grid.size());
  for (int row = 0; row < img.height; ++row) {
    const int iy = img.height - 1 - row;  // PGM row 0 is the top of the map
    for (int ix = 0; ix < img.width; ++ix) {
      const int p = img.pixels[static_cast<std::size_t>(row) * img.width + ix];
      const std::size_t i = map.grid.index({ix, iy});
      map.states[i] = state_of_pixel(p, map.options);
      map.occupancy[i] = static_cast<float>(
          map.options.mode == MapMode::kRaw && p > 100 ? 0.5 : occ_of_pixel(p, map.options));
    }
  }
  return map;
}

MapFile make_map_file(const geometry::Grid2& grid, std::vector<CellState> states,
                      std::vector<float> occupancy, const MapFileOptions& options) {
  if (states.size() != grid.size() || occupancy.size() != grid.size()) {
    throw Error("make_map_file: layer sizes do not match the grid");
  }
  MapFile m;
  m.grid = grid;
  m.states = std::move(states);
  m.occupancy = std::move(occupancy);
  m.options = options;
  return m;
}

void write_map(const fs::path& yaml_path, const MapFile& map) {
  if (map.states.size() != map.grid.size()) {
    throw Error::in_file(yaml_path.string(), "map layers do not match the grid size");
  }
  fs::path image_path = yaml_path;
  image_path.replace_extension(".pgm");
  std::string pgm = "P5\n# coseek occupancy map\n" + std::to_string(map.grid.width) + " " +
                    std::to_string(map.grid.height) + "\n255\n";
  const std::size_t header = pgm.size();
  pgm.resize(header + map.grid.size());
  for (int iy = 0; iy < map.grid.height; ++iy) {
    const int row = map.grid.height - 1 - iy;
    for (int ix = 0; ix < map.grid.width; ++ix) {
      const std::size_t i = map.grid.index({ix, iy});
      const float occ = i < map.occupancy.size() ? map.occupancy[i] : 0.5f;
      pgm[header + static_cast<std::size_t>(row) * map.grid.width + ix] =
          static_cast<char>(pixel_of(map.states[i], occ, map.options));
    }
  }
  std::ostringstream yaml;
  yaml << "image: " << image_path.filename().string() << "\n"
       << "mode: " << mode_name(map.options.mode) << "\n"
       << "resolution: " << exact_number(map.grid.resolution) << "\n"
       << "origin: [" << exact_number(map.grid.origin_x) << ", " << exact_number(map.grid.origin_y)
       << ", " << exact_number(map.origin_yaw_rad) << "]\n"
       << "negate: " << (map.options.negate ? 1 : 0) << "\n"
       << "occupied_thresh: " << exact_number(map.options.occupied_thresh) << "\n"
       << "free_thresh: " << exact_number(map.options.free_thresh) << "\n";
  // The image first, so that a YAML never points at a missing image.
  write_bytes_atomically(image_path, pgm);
  write_bytes_atomically(yaml_path, yaml.str());
}

}  // namespace coseek::mapping
