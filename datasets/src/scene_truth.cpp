#include "coseek/datasets/scene_truth.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "io_util.hpp"

namespace coseek::datasets {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

const DeskTruth* SceneTruth::find_desk(int id) const {
  auto it =
      std::find_if(desks.begin(), desks.end(), [id](const DeskTruth& d) { return d.id == id; });
  return it == desks.end() ? nullptr : &*it;
}

namespace {

Json polygon_json(const std::vector<Eigen::Vector2d>& polygon) {
  Json out = Json::array();
  for (const auto& p : polygon) out.push_back({p.x(), p.y()});
  return out;
}

// Reads values with a JSON path ("desks[1].polygon") in the error messages.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw Error::in_file(file_, where + ": " + what);
  }
  const Json& member(const Json& obj, const std::string& where, const char* key) const {
    if (!obj.is_object()) fail(where, "expected an object");
    auto it = obj.find(key);
    if (it == obj.end()) fail(where, std::string("missing key '") + key + "'");
    return *it;
  }
  double number(const Json& v, const std::string& where) const {
    if (!v.is_number()) fail(where, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(where, "expected a finite number");
    return d;
  }
  int integer(const Json& v, const std::string& where) const {
    if (!v.is_number_integer()) fail(where, "expected an integer");
    return v.get<int>();
  }
  std::string string(const Json& v, const std::string& where) const {
    if (!v.is_string()) fail(where, "expected a string");
    return v.get<std::string>();
  }
  const Json& array(const Json& v, const std::string& where) const {
    if (!v.is_array()) fail(where, "expected an array");
    return v;
  }
  std::vector<Eigen::Vector2d> polygon(const Json& v, const std::string& where) const {
    array(v, where);
    if (v.size() < 3) fail(where, "a polygon needs at least 3 points");
    std::vector<Eigen::Vector2d> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string w = where + "[" + std::to_string(i) + "]";
      if (!v[i].is_array() || v[i].size() != 2) fail(w, "expected [x, y]");
      out.emplace_back(number(v[i][0], w), number(v[i][1], w));
    }
    return out;
  }
  void only_keys(const Json& obj, const std::string& where,
                 std::initializer_list<const char*> keys) const {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; })) {
        fail(where, "unknown key '" + it.key() + "'");
      }
    }
  }

 private:
  std::string file_;
};

// Puts arrays of plain values ([x, y], [x, y, z]) on one line: dump(2) gives one per line.
std::string compact_leaf_arrays(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '[') {
      const std::size_t close = text.find(']', i);
      const std::size_t nested = text.find_first_of("[{\"", i + 1);
      if (close != std::string::npos && (nested == std::string::npos || nested > close)) {
        out += '[';
        bool space = false;
        for (std::size_t k = i + 1; k < close; ++k) {
          const char c = text[k];
          if (c == '\n' || c == ' ') {
            space = true;
            continue;
          }
          if (space && out.back() == ',') out += ' ';
          space = false;
          out += c;
        }
        out += ']';
        i = close;
        continue;
      }
    }
    out += text[i];
  }
  return out;
}

}  // namespace

std::string scene_truth_to_json(const SceneTruth& truth) {
  Json root;
  root["format"] = "coseek scene truth 1";
  root["scene"] = truth.scene;
  root["desks"] = Json::array();
  for (const DeskTruth& d : truth.desks) {
    root["desks"].push_back(
        {{"id", d.id}, {"top_height_m", d.top_height_m}, {"polygon", polygon_json(d.polygon)}});
  }
  root["obstacles"] = Json::array();
  for (const ObstacleTruth& o : truth.obstacles) {
    root["obstacles"].push_back({{"name", o.name},
                                 {"kind", o.kind},
                                 {"base_height_m", o.base_height_m},
                                 {"top_height_m", o.top_height_m},
                                 {"footprint", polygon_json(o.footprint)}});
  }
  root["objects"] = Json::array();
  for (const ObjectTruth& o : truth.objects) {
    root["objects"].push_back({{"kind", o.kind},
                               {"desk_id", o.desk_id},
                               {"position", {o.position.x(), o.position.y(), o.position.z()}},
                               {"radius_m", o.radius_m}});
  }
  return compact_leaf_arrays(root.dump(2)) + "\n";
}

SceneTruth parse_scene_truth(const std::string& text, const std::string& file) {
  Json root;
  try {
    root = Json::parse(text);
  } catch (const Json::parse_error& e) {
    // Byte offset -> line and column.
    const std::size_t byte = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    int line = 1, column = 1;
    for (std::size_t i = 0; i < byte; ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    std::string what = e.what();
    const auto pos = what.find("parse error");
    if (pos != std::string::npos) what = what.substr(pos);
    throw Error::at(file, line, column, what);
  }
  const Reader r(file);
  if (!root.is_object()) r.fail("(top level)", "expected an object");
  r.only_keys(root, "(top level)", {"format", "scene", "desks", "obstacles", "objects"});
  SceneTruth truth;
  truth.scene = r.string(r.member(root, "(top level)", "scene"), "scene");
  const Json& desks = r.array(r.member(root, "(top level)", "desks"), "desks");
  for (std::size_t i = 0; i < desks.size(); ++i) {
    const std::string w = "desks[" + std::to_string(i) + "]";
    r.only_keys(desks[i], w, {"id", "top_height_m", "polygon"});
    DeskTruth d;
    d.id = r.integer(r.member(desks[i], w, "id"), w + ".id");
    d.top_height_m = r.number(r.member(desks[i], w, "top_height_m"), w + ".top_height_m");
    d.polygon = r.polygon(r.member(desks[i], w, "polygon"), w + ".polygon");
    if (truth.find_desk(d.id)) r.fail(w + ".id", "duplicate desk id " + std::to_string(d.id));
    truth.desks.push_back(std::move(d));
  }
  if (root.contains("obstacles")) {
    const Json& obstacles = r.array(root["obstacles"], "obstacles");
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const std::string w = "obstacles[" + std::to_string(i) + "]";
      r.only_keys(obstacles[i], w, {"name", "kind", "base_height_m", "top_height_m", "footprint"});
      ObstacleTruth o;
      o.name = r.string(r.member(obstacles[i], w, "name"), w + ".name");
      o.kind = r.string(r.member(obstacles[i], w, "kind"), w + ".kind");
      o.base_height_m = r.number(r.member(obstacles[i], w, "base_height_m"), w + ".base_height_m");
      o.top_height_m = r.number(r.member(obstacles[i], w, "top_height_m"), w + ".top_height_m");
      o.footprint = r.polygon(r.member(obstacles[i], w, "footprint"), w + ".footprint");
      truth.obstacles.push_back(std::move(o));
    }
  }
  if (root.contains("objects")) {
    const Json& objects = r.array(root["objects"], "objects");
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const std::string w = "objects[" + std::to_string(i) + "]";
      r.only_keys(objects[i], w, {"kind", "desk_id", "position", "radius_m"});
      ObjectTruth o;
      o.kind = r.string(r.member(objects[i], w, "kind"), w + ".kind");
      o.desk_id = r.integer(r.member(objects[i], w, "desk_id"), w + ".desk_id");
      const Json& p = r.member(objects[i], w, "position");
      if (!p.is_array() || p.size() != 3) r.fail(w + ".position", "expected [x, y, z]");
      o.position = Eigen::Vector3d(r.number(p[0], w + ".position"), r.number(p[1], w + ".position"),
                                   r.number(p[2], w + ".position"));
      o.radius_m = r.number(r.member(objects[i], w, "radius_m"), w + ".radius_m");
      truth.objects.push_back(std::move(o));
    }
  }
  return truth;
}

void write_scene_truth(const fs::path& path, const SceneTruth& truth) {
  write_bytes_atomically(path, scene_truth_to_json(truth));
}

SceneTruth read_scene_truth(const fs::path& path) {
  const auto bytes = detail::read_bytes(path);
  if (!bytes)
    throw Error::in_file(path.string(), fs::exists(path) ? "cannot open" : "file not found");
  return parse_scene_truth(*bytes, path.string());
}

}  // namespace coseek::datasets
