#include "coseek/reasoning/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "coseek/core/error.hpp"
#include "coseek/geometry/pointing.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/mapping/map_io.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/reasoning/from_mapping.hpp"
#include "coseek/reasoning/question_policy.hpp"

namespace coseek::reasoning {

namespace fs = std::filesystem;

namespace {

Eigen::Vector2d centroid_of(const std::vector<Eigen::Vector2d>& poly) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const auto& v : poly) sum += v;
  return sum / static_cast<double>(poly.size());
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw Error::in_file(path.string(), "cannot open");
  std::stringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

// desks.json of `coseek map` / `coseek detect`: {"desks": [{"id", "polygon": [[x, y], ...]}, ...]}.
std::vector<MapDesk> read_desks_json(const fs::path& path) {
  const std::string text = read_text(path);
  const std::string file = path.string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // The byte offset of the error as LINE:COLUMN.
    int line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw Error::at(file, line, col, "JSON syntax error");
  }
  if (!j.is_object() || !j.contains("desks") || !j["desks"].is_array())
    throw Error::in_file(file, "expected an object with a \"desks\" list");
  std::vector<MapDesk> out;
  std::set<int> ids;
  for (std::size_t k = 0; k < j["desks"].size(); ++k) {
    const auto& d = j["desks"][k];
    const std::string what = "desks[" + std::to_string(k) + "]";
    if (!d.is_object() || !d.contains("id") || !d["id"].is_number_integer())
      throw Error::in_file(file, what + " needs an integer \"id\"");
    MapDesk desk;
    desk.id = d["id"].get<int>();
    if (desk.id < 1 || desk.id > 65535)
      throw Error::in_file(file, what + ": id must be in 1..65535");
    if (!ids.insert(desk.id).second)
      throw Error::in_file(file, what + ": duplicate desk id " + std::to_string(desk.id));
    if (!d.contains("polygon") || !d["polygon"].is_array() || d["polygon"].size() < 3)
      throw Error::in_file(file, what + " needs a \"polygon\" of 3 or more [x, y] points");
    for (const auto& v : d["polygon"]) {
      if (!v.is_array() || v.size() < 2 || !v[0].is_number() || !v[1].is_number())
        throw Error::in_file(file, what + ": polygon points must be [x, y] numbers");
      const Eigen::Vector2d p(v[0].get<double>(), v[1].get<double>());
      if (!p.allFinite()) throw Error::in_file(file, what + ": polygon points must be finite");
      desk.polygon_m.push_back(p);
    }
    out.push_back(std::move(desk));
  }
  std::sort(out.begin(), out.end(), [](const MapDesk& a, const MapDesk& b) { return a.id < b.id; });
  return out;
}

}  // namespace

std::size_t write_desk_ids(ScenarioMap& m) {
  m.labels.clear_desk_ids();
  const geometry::Grid2& g = m.labels.grid();
  std::size_t n = 0;
  for (const MapDesk& d : m.desks) {
    if (d.polygon_m.size() < 3) continue;
    Eigen::Vector2d lo = d.polygon_m.front(), hi = lo;
    for (const auto& v : d.polygon_m) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    const geometry::Cell c0 = g.cell_of(lo), c1 = g.cell_of(hi);
    for (int y = std::max(c0.y, 0); y <= std::min(c1.y, g.height - 1); ++y) {
      for (int x = std::max(c0.x, 0); x <= std::min(c1.x, g.width - 1); ++x) {
        if (!geometry::point_in_polygon(d.polygon_m, g.center_of({x, y}))) continue;
        m.labels.set_desk_id({x, y}, static_cast<std::uint16_t>(d.id));
        ++n;
      }
    }
  }
  return n;
}

void restrict_to_known(ScenarioMap& m, const MapSpec& spec) {
  if (spec.known.empty()) return;
  const geometry::Grid2 g = m.labels.grid();
  std::vector<std::uint8_t> states = m.labels.states();
  for (std::size_t i = 0; i < states.size(); ++i) {
    const Eigen::Vector2d p = g.center_of(g.cell_at(i));
    bool known = false;
    for (const auto& [lo, hi] : spec.known)
      known = known || (p.x() >= lo.x() && p.y() >= lo.y() && p.x() <= hi.x() && p.y() <= hi.y());
    if (!known) states[i] = static_cast<std::uint8_t>(mapping::CellState::kUnknown);
  }
  m.labels.set_occupancy(g, states);
}

void recompute_frontiers(ScenarioMap& m, const mapping::FrontierOptions& options) {
  mapping::FrontierMap fm(options);
  fm.recompute(m.labels.grid(), m.labels.states());
  m.frontiers = fm.frontiers();
  m.labels.set_frontiers(m.frontiers);
}

ScenarioMap load_map_dir(const std::string& dir_text, bool use_voxels) {
  const fs::path dir(dir_text);
  if (!fs::is_directory(dir)) throw Error::in_file(dir_text, "map directory not found");
  ScenarioMap m;
  m.description = "coseek map output " + dir.string();
  const fs::path occupancy = dir / "occupancy.yaml";
  if (!fs::is_regular_file(occupancy))
    throw Error::in_file(occupancy.string(), "missing (a coseek map output has occupancy.yaml)");
  const mapping::MapFile file = mapping::read_map(occupancy);
  std::vector<std::uint8_t> states(file.states.size());
  for (std::size_t i = 0; i < states.size(); ++i)
    states[i] = static_cast<std::uint8_t>(file.states[i]);
  m.labels = mapping::LabelMap(file.grid);
  m.labels.set_occupancy(file.grid, states);
  const fs::path desks = dir / "desks.json";
  if (!fs::is_regular_file(desks))
    throw Error::in_file(desks.string(), "missing (a coseek map output has desks.json)");
  m.desks = read_desks_json(desks);
  write_desk_ids(m);
  const fs::path frontiers = dir / "frontiers.json";
  if (fs::is_regular_file(frontiers)) {
    mapping::FrontiersFile f = mapping::read_frontiers_json(frontiers);
    if (!(f.grid == file.grid))
      throw Error::in_file(frontiers.string(), "its grid differs from occupancy.yaml's");
    m.frontiers = std::move(f.frontiers);
    m.labels.set_frontiers(m.frontiers);
  } else {
    recompute_frontiers(m);
  }
  const fs::path coverage = dir / "coverage.json";
  if (fs::is_regular_file(coverage)) mapping::read_coverage_json(coverage, m.labels);
  const fs::path octomap = dir / "octomap.bt";
  if (use_voxels && fs::is_regular_file(octomap)) {
    m.voxels = std::make_shared<const mapping::VoxelMap>(mapping::VoxelMap::load(octomap));
    m.description += " (voxel occlusion from octomap.bt)";
  }
  return m;
}

namespace {

using Json = nlohmann::ordered_json;

// Strict reading of YAML nodes: every error names FILE:LINE:COLUMN.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[nodiscard]] const std::string& source() const { return source_; }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& message) const {
    const YAML::Mark m = at.Mark();
    if (m.line < 0) throw Error::in_file(source_, message);
    throw Error::at(source_, m.line + 1, m.column + 1, message);
  }

  void expect_map(const YAML::Node& n, const std::string& what) const {
    if (!n.IsMap()) fail(n, what + " must be a mapping");
  }

  // Rejects keys outside `allowed` (catches typos).
  void only_keys(const YAML::Node& map, const std::set<std::string>& allowed,
                 const std::string& what) const {
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>();
      if (allowed.count(key) == 0) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(kv.first, "unknown key '" + key + "' in " + what + " (expected one of: " + list + ")");
      }
    }
  }

  YAML::Node require(const YAML::Node& map, const std::string& key, const std::string& what) const {
    const YAML::Node n = map[key];
    if (!n) fail(map, what + " needs '" + key + "'");
    return n;
  }

  double number(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, what + " must be a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(n, what + " must be finite");
    return v;
  }

  double non_negative(const YAML::Node& n, const std::string& what) const {
    const double v = number(n, what);
    if (v < 0.0) fail(n, what + " must be >= 0");
    return v;
  }

  double positive(const YAML::Node& n, const std::string& what) const {
    const double v = number(n, what);
    if (!(v > 0.0)) fail(n, what + " must be > 0");
    return v;
  }

  int integer(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be an integer");
    try {
      return n.as<int>();
    } catch (const YAML::Exception&) {
      fail(n, what + " must be an integer, got '" + n.Scalar() + "'");
    }
  }

  bool boolean(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be true or false");
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(n, what + " must be true or false, got '" + n.Scalar() + "'");
    }
  }

  std::string text(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be a string");
    return n.Scalar();
  }

  Eigen::Vector2d point(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() != 2) fail(n, what + " must be [x, y] in metres");
    return {number(n[0], what + " x"), number(n[1], what + " y")};
  }

 private:
  std::string source_;
};

Place place_ref(const Reader& r, const YAML::Node& n, const Scenario& s, const std::string& what) {
  const std::string t = r.text(n, what);
  std::istringstream in(t);
  std::string kind;
  int id = -1;
  if (!(in >> kind >> id) || !(in >> std::ws).eof()) {
    r.fail(n, what + " must be 'desk ID', 'frontier ID' or 'observation INDEX', got '" + t + "'");
  }
  if (kind == "desk") {
    for (const auto& d : s.desks)
      if (d.id == id) return Place::desk(d);
    r.fail(n, what + ": no desk with id " + std::to_string(id));
  }
  if (kind == "frontier") {
    for (const auto& f : s.frontiers)
      if (f.id == id) return Place::frontier(f);
    r.fail(n, what + ": no frontier with id " + std::to_string(id));
  }
  if (kind == "observation") {
    if (id < 0 || id >= static_cast<int>(s.observations.size()))
      r.fail(n, what + ": no observation " + std::to_string(id));
    return Place::point(id, s.observations[id].position_m);
  }
  r.fail(n, what + ": unknown place kind '" + kind + "' (desk, frontier, observation)");
}

void read_estimation(const Reader& r, const YAML::Node& n, RouteEstimationOptions& o) {
  r.expect_map(n, "estimation");
  r.only_keys(n,
              {"desk_search_time_s", "desk_match_fraction", "overrun_fraction", "max_nodes",
               "max_candidates", "direct_route_is_candidate"},
              "estimation");
  if (n["desk_search_time_s"])
    o.desk_search_time_s = r.non_negative(n["desk_search_time_s"], "desk_search_time_s");
  if (n["desk_match_fraction"])
    o.desk_match_fraction = r.non_negative(n["desk_match_fraction"], "desk_match_fraction");
  if (n["overrun_fraction"])
    o.overrun_fraction = r.non_negative(n["overrun_fraction"], "overrun_fraction");
  if (n["max_nodes"]) {
    const int v = r.integer(n["max_nodes"], "max_nodes");
    if (v < 1) r.fail(n["max_nodes"], "max_nodes must be >= 1");
    o.max_nodes = static_cast<std::size_t>(v);
  }
  if (n["max_candidates"]) {
    const int v = r.integer(n["max_candidates"], "max_candidates");
    if (v < 1) r.fail(n["max_candidates"], "max_candidates must be >= 1");
    o.max_candidates = static_cast<std::size_t>(v);
  }
  if (n["direct_route_is_candidate"])
    o.direct_route_is_candidate =
        r.boolean(n["direct_route_is_candidate"], "direct_route_is_candidate");
}

void read_prediction(const Reader& r, const YAML::Node& n, RoutePredictionOptions& o) {
  r.expect_map(n, "prediction");
  r.only_keys(n,
              {"horizon_s", "branch_window_s", "desk_search_time_s", "frontier_time_s_per_m",
               "max_candidates"},
              "prediction");
  if (n["horizon_s"]) o.horizon_s = r.positive(n["horizon_s"], "horizon_s");
  if (n["branch_window_s"])
    o.branch_window_s = r.non_negative(n["branch_window_s"], "branch_window_s");
  if (n["desk_search_time_s"])
    o.desk_search_time_s = r.non_negative(n["desk_search_time_s"], "desk_search_time_s");
  if (n["frontier_time_s_per_m"])
    o.frontier_time_s_per_m = r.non_negative(n["frontier_time_s_per_m"], "frontier_time_s_per_m");
  if (n["max_candidates"]) {
    const int v = r.integer(n["max_candidates"], "max_candidates");
    if (v < 1) r.fail(n["max_candidates"], "max_candidates must be >= 1");
    o.max_candidates = static_cast<std::size_t>(v);
  }
}

void read_question(const Reader& r, const YAML::Node& n, QuestionOptions& o) {
  r.expect_map(n, "question");
  r.only_keys(n, {"deviation_gap_threshold_s", "open_question_when"}, "question");
  if (n["deviation_gap_threshold_s"])
    o.deviation_gap_threshold_s =
        r.non_negative(n["deviation_gap_threshold_s"], "deviation_gap_threshold_s");
  if (n["open_question_when"]) {
    const std::string w = r.text(n["open_question_when"], "open_question_when");
    if (w == to_string(OpenQuestionWhen::kDifferenceAbove)) {
      o.open_question_when = OpenQuestionWhen::kDifferenceAbove;
    } else if (w == to_string(OpenQuestionWhen::kDifferenceAtOrBelow)) {
      o.open_question_when = OpenQuestionWhen::kDifferenceAtOrBelow;
    } else {
      r.fail(
          n["open_question_when"],
          "open_question_when must be difference-above or difference-at-or-below, got '" + w + "'");
    }
  }
}

Answer read_answer(const Reader& r, const YAML::Node& n) {
  if (n.IsScalar()) {
    const std::string a = n.Scalar();
    if (a == "yes") return Yes{};
    if (a == "no") return No{};
    r.fail(n, "answer must be yes, no or {pointed_deg: ANGLE}, got '" + a + "'");
  }
  r.expect_map(n, "answer");
  r.only_keys(n, {"pointed_deg"}, "answer");
  return PointedDirection{
      geometry::deg_to_rad(r.number(r.require(n, "pointed_deg", "answer"), "pointed_deg"))};
}

std::vector<TimedPair> read_pairs(const Reader& r, const YAML::Node& n, const Scenario& s,
                                  const std::string& what, bool frontiers_only) {
  if (!n.IsSequence()) r.fail(n, what + " must be a list of {from, to, s}");
  std::vector<TimedPair> out;
  for (const auto& e : n) {
    r.expect_map(e, what + " entry");
    r.only_keys(e, {"from", "to", "s"}, what + " entry");
    TimedPair p;
    p.a = place_ref(r, r.require(e, "from", what + " entry"), s, "from");
    p.b = place_ref(r, r.require(e, "to", what + " entry"), s, "to");
    if (frontiers_only &&
        (p.a.kind != Place::Kind::kFrontier || p.b.kind != Place::Kind::kFrontier))
      r.fail(e, what + " are between frontiers only");
    p.seconds = r.non_negative(r.require(e, "s", what + " entry"), "s");
    out.push_back(p);
  }
  return out;
}

void read_robot(const Reader& r, const YAML::Node& n, Scenario& s, const ScenarioMap* map) {
  r.expect_map(n, "robot");
  r.only_keys(n, {"position", "viewpoints", "next_viewpoint", "searched_desks"}, "robot");
  if (n["position"]) s.robot_m = r.point(n["position"], "robot position");
  if (const auto v = n["viewpoints"]) {
    if (!v.IsSequence()) r.fail(v, "robot viewpoints must be a list");
    for (const auto& e : v) {
      r.expect_map(e, "a viewpoint");
      r.only_keys(e, {"kind", "id", "position"}, "a viewpoint");
      geometry::Viewpoint vp;
      const std::string kind = r.text(r.require(e, "kind", "a viewpoint"), "kind");
      if (kind == "desk") {
        vp.kind = geometry::ViewpointKind::kDesk;
      } else if (kind == "frontier") {
        vp.kind = geometry::ViewpointKind::kFrontier;
      } else {
        r.fail(e["kind"], "viewpoint kind must be desk or frontier, got '" + kind + "'");
      }
      vp.id = e["id"] ? r.integer(e["id"], "id") : -1;
      vp.position = r.point(r.require(e, "position", "a viewpoint"), "position");
      s.robot_history.viewpoints.push_back(vp);
    }
  }
  if (n["next_viewpoint"])
    s.robot_history.next_viewpoint = r.point(n["next_viewpoint"], "next_viewpoint");
  if (const auto d = n["searched_desks"]) {
    if (!d.IsSequence()) r.fail(d, "searched_desks must be a list");
    for (const auto& e : d) {
      r.expect_map(e, "a searched desk");
      r.only_keys(e, {"id", "outline"}, "a searched desk");
      const int id = r.integer(r.require(e, "id", "a searched desk"), "id");
      geometry::Polygon2 poly;
      if (!e["outline"] && map != nullptr) {
        // The map desk's polygon.
        for (const MapDesk& d : map->desks)
          if (d.id == id) poly = d.polygon_m;
        if (poly.empty()) r.fail(e["id"], "no desk " + std::to_string(id) + " in the map");
      } else {
        const auto o = r.require(e, "outline", "a searched desk");
        if (!o.IsSequence() || o.size() < 3)
          r.fail(o, "outline must be a list of 3 or more [x, y]");
        for (const auto& pt : o) poly.push_back(r.point(pt, "outline vertex"));
      }
      s.robot_history.searched_desks.push_back(poly);
      s.robot_history.searched_desk_ids.push_back(id);
    }
  }
}

void read_person_question(const Reader& r, const YAML::Node& n, Scenario& s) {
  r.expect_map(n, "person_question");
  r.only_keys(n,
              {"ask", "pointing_deg", "attention_range_m", "margin_deg", "max_cluster_desks",
               "cluster_gap_m"},
              "person_question");
  const std::string ask = r.text(r.require(n, "ask", "person_question"), "ask");
  if (ask == "where-will-you-search") {
    s.person_question = WhereWillYouSearch{};
  } else if (ask == "where-have-you-searched") {
    s.person_question = WhereHaveYouSearched{};
  } else if (ask == "have-you-searched-there") {
    s.person_question = HaveYouSearchedThere{geometry::deg_to_rad(
        r.number(r.require(n, "pointing_deg", "person_question"), "pointing_deg"))};
  } else {
    r.fail(n["ask"],
           "ask must be where-will-you-search, where-have-you-searched or "
           "have-you-searched-there, got '" +
               ask + "'");
  }
  auto& o = s.person_question_options;
  if (n["attention_range_m"])
    o.attention_range_m = r.non_negative(n["attention_range_m"], "attention_range_m");
  if (n["margin_deg"])
    o.pointing.margin_rad = geometry::deg_to_rad(r.non_negative(n["margin_deg"], "margin_deg"));
  if (n["max_cluster_desks"]) {
    o.clusters.max_desks = r.integer(n["max_cluster_desks"], "max_cluster_desks");
    if (o.clusters.max_desks < 1) r.fail(n["max_cluster_desks"], "max_cluster_desks must be >= 1");
  }
  if (n["cluster_gap_m"])
    o.clusters.max_gap_m = r.non_negative(n["cluster_gap_m"], "cluster_gap_m");
}

MapSpec read_map_spec(const Reader& r, const YAML::Node& n, const std::string& source) {
  r.expect_map(n, "map");
  r.only_keys(n, {"scene", "dir", "resolution_m", "known", "voxels"}, "map");
  MapSpec spec;
  spec.base_dir = fs::path(source).parent_path().string();
  if (n["scene"] && n["dir"]) r.fail(n, "map takes either 'scene' or 'dir', not both");
  if (n["scene"]) {
    spec.kind = MapSpec::Kind::kScene;
    spec.value = r.text(n["scene"], "map scene");
  } else if (n["dir"]) {
    spec.kind = MapSpec::Kind::kDir;
    spec.value = r.text(n["dir"], "map dir");
  } else {
    r.fail(n, "map needs 'scene' (a shipped scene or a scene file) or 'dir' (a coseek map output)");
  }
  if (n["resolution_m"]) {
    if (spec.kind != MapSpec::Kind::kScene) r.fail(n["resolution_m"], "resolution_m is for scenes");
    spec.resolution_m = r.positive(n["resolution_m"], "resolution_m");
    if (spec.resolution_m < 0.01) r.fail(n["resolution_m"], "resolution_m must be >= 0.01");
  }
  if (const auto k = n["known"]) {
    if (spec.kind != MapSpec::Kind::kScene) r.fail(k, "known areas are for scenes");
    if (!k.IsSequence() || k.size() == 0)
      r.fail(k, "known must be a list of {min: [x, y], max: [x, y]}");
    for (const auto& e : k) {
      r.expect_map(e, "a known area");
      r.only_keys(e, {"min", "max"}, "a known area");
      const Eigen::Vector2d lo = r.point(r.require(e, "min", "a known area"), "min");
      const Eigen::Vector2d hi = r.point(r.require(e, "max", "a known area"), "max");
      if (!(lo.array() < hi.array()).all()) r.fail(e, "a known area needs min < max in x and y");
      spec.known.emplace_back(lo, hi);
    }
  }
  if (n["voxels"]) {
    if (spec.kind != MapSpec::Kind::kDir) r.fail(n["voxels"], "voxels is for map dirs");
    spec.use_voxels = r.boolean(n["voxels"], "voxels");
  }
  return spec;
}

ScenarioMap load_map(const Reader& r, const YAML::Node& n, MapSpec& spec,
                     const SceneMapBuilder& scenes) {
  const YAML::Node at = spec.kind == MapSpec::Kind::kDir ? n["dir"] : n["scene"];
  try {
    if (spec.kind == MapSpec::Kind::kDir) {
      fs::path dir(spec.value);
      if (dir.is_relative()) dir = fs::path(spec.base_dir) / dir;
      if (!fs::is_directory(dir))
        r.fail(at, "map dir '" + spec.value + "' not found (looked for " + dir.string() + ")");
      return load_map_dir(dir.string(), spec.use_voxels);
    }
    if (!scenes) r.fail(at, "map: {scene: ...} needs a scene builder (use the coseek command)");
    return scenes(spec);
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.rfind(r.source(), 0) == 0) throw;  // already names this file
    r.fail(at, "map: " + what);
  }
}

void read_planning(const Reader& r, const YAML::Node& n, ActionPlanningOptions& o) {
  r.expect_map(n, "planning");
  r.only_keys(n,
              {"robot_speed_mps", "robot_radius_m", "candidate_spacing_m", "min_desk_distance_m",
               "max_desk_distance_m", "camera_height_m", "desk_height_m", "max_view_range_m",
               "travel_decay_per_s", "voxel_clearance_m", "unknown_voxels_block",
               "person_area_radius_m", "person_area_fraction", "leave_predicted_desks"},
              "planning");
  auto pos = [&](const char* key, double& v) {
    if (n[key]) v = r.positive(n[key], key);
  };
  auto nonneg = [&](const char* key, double& v) {
    if (n[key]) v = r.non_negative(n[key], key);
  };
  pos("robot_speed_mps", o.robot_speed_mps);
  nonneg("robot_radius_m", o.robot_radius_m);
  pos("candidate_spacing_m", o.candidate_spacing_m);
  nonneg("min_desk_distance_m", o.min_desk_distance_m);
  pos("max_desk_distance_m", o.max_desk_distance_m);
  pos("camera_height_m", o.camera_height_m);
  nonneg("desk_height_m", o.desk_height_m);
  pos("max_view_range_m", o.max_view_range_m);
  nonneg("travel_decay_per_s", o.travel_decay_per_s);
  nonneg("voxel_clearance_m", o.voxel_clearance_m);
  if (n["unknown_voxels_block"])
    o.unknown_voxels_block = r.boolean(n["unknown_voxels_block"], "unknown_voxels_block");
  nonneg("person_area_radius_m", o.person_area_radius_m);
  nonneg("person_area_fraction", o.person_area_fraction);
  if (n["leave_predicted_desks"])
    o.leave_predicted_desks = r.boolean(n["leave_predicted_desks"], "leave_predicted_desks");
  if (o.min_desk_distance_m > o.max_desk_distance_m)
    r.fail(n, "min_desk_distance_m must not exceed max_desk_distance_m");
}

// Sets `flag` on every cell of desk `id`; false when the map has no such desk.
bool flag_desk(ScenarioMap& m, int id, std::uint8_t flag) {
  bool any = false;
  const auto& ids = m.labels.desk_ids();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] != id) continue;
    m.labels.add_coverage(m.labels.grid().cell_at(i), flag);
    any = true;
  }
  return any;
}
// The YAML text as a mapping of the scenario's keys.
YAML::Node scenario_root(const Reader& r, const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw Error::at(source, e.mark.line + 1, e.mark.column + 1, "YAML syntax: " + e.msg);
  }
  if (!root.IsMap()) throw Error::in_file(source, "a scenario must be a YAML mapping");
  r.only_keys(root,
              {"desks", "frontiers", "walking_speed_mps", "travel_times", "min_stays",
               "observations", "now_s", "estimation", "prediction", "question", "policy", "answer",
               "robot", "person_question", "map", "planning"},
              "the scenario");
  return root;
}

// `map:`: the map, whose desks (with a polygon) and frontiers become the scenario's.
std::shared_ptr<ScenarioMap> read_scenario_map(const Reader& r, const YAML::Node& n,
                                               const std::string& source,
                                               const SceneMapBuilder& scenes, Scenario& s) {
  MapSpec spec = read_map_spec(r, n, source);
  auto map = std::make_shared<ScenarioMap>(load_map(r, n, spec, scenes));
  for (const MapDesk& d : map->desks) {
    if (d.polygon_m.empty()) continue;
    s.desks.push_back(DeskInfo{d.id, centroid_of(d.polygon_m), false});
  }
  s.frontiers = frontier_infos(map->frontiers);
  return map;
}

// The map desk a `desks` entry annotates (s.desks holds the map's desks); fails at the entry's
// id when the map has no such desk.
DeskInfo& map_desk(const Reader& r, const YAML::Node& d, int id, Scenario& s) {
  DeskInfo* target = nullptr;
  for (auto& known : s.desks)
    if (known.id == id) target = &known;
  if (target == nullptr) {
    std::string list;
    for (const auto& known : s.desks) list += (list.empty() ? "" : ", ") + std::to_string(known.id);
    r.fail(d["id"], "no desk " + std::to_string(id) +
                        " in the map (desks: " + (list.empty() ? "none" : list) + ")");
  }
  return *target;
}

// `desks:`: without a map the scenario's desks; with one, annotations of the map's desks (a
// centre overriding the polygon's, searched).
void read_desks(const Reader& r, const YAML::Node& desks, bool with_map, Scenario& s) {
  if (!desks.IsSequence()) r.fail(desks, "desks must be a list");
  std::set<int> ids;
  for (const auto& d : desks) {
    r.expect_map(d, "a desk");
    r.only_keys(d, {"id", "centre", "searched"}, "a desk");
    DeskInfo info;
    info.id = r.integer(r.require(d, "id", "a desk"), "desk id");
    if (!ids.insert(info.id).second)
      r.fail(d["id"], "duplicate desk id " + std::to_string(info.id));
    DeskInfo* target = &info;
    if (with_map) {
      target = &map_desk(r, d, info.id, s);
      if (d["centre"]) target->centre_m = r.point(d["centre"], "desk centre");
    } else {
      info.centre_m = r.point(r.require(d, "centre", "a desk"), "desk centre");
    }
    if (d["searched"]) target->searched = r.boolean(d["searched"], "searched");
    if (!with_map) s.desks.push_back(info);
  }
}

// `frontiers:` (scenarios without a map).
void read_frontiers(const Reader& r, const YAML::Node& frontiers, Scenario& s) {
  if (!frontiers.IsSequence()) r.fail(frontiers, "frontiers must be a list");
  std::set<int> ids;
  for (const auto& f : frontiers) {
    r.expect_map(f, "a frontier");
    r.only_keys(f, {"id", "centre", "length_m", "exists"}, "a frontier");
    FrontierInfo info;
    info.id = r.integer(r.require(f, "id", "a frontier"), "frontier id");
    if (!ids.insert(info.id).second)
      r.fail(f["id"], "duplicate frontier id " + std::to_string(info.id));
    info.centre_m = r.point(r.require(f, "centre", "a frontier"), "frontier centre");
    if (f["length_m"]) info.length_m = r.non_negative(f["length_m"], "length_m");
    if (f["exists"]) info.exists = r.boolean(f["exists"], "exists");
    s.frontiers.push_back(info);
  }
}

// `observations:`: a non-empty list of {position, time_s}, times increasing.
void read_observations(const Reader& r, const YAML::Node& obs, Scenario& s) {
  if (!obs.IsSequence() || obs.size() == 0)
    r.fail(obs, "observations must be a non-empty list of {position, time_s}");
  for (const auto& o : obs) {
    r.expect_map(o, "an observation");
    r.only_keys(o, {"position", "time_s"}, "an observation");
    Observation ob;
    ob.position_m = r.point(r.require(o, "position", "an observation"), "position");
    ob.time_s = r.number(r.require(o, "time_s", "an observation"), "time_s");
    if (!s.observations.empty() && !(ob.time_s > s.observations.back().time_s))
      r.fail(o["time_s"], "observation times must increase");
    s.observations.push_back(ob);
  }
}

// `policy:`: the name of a known question policy.
std::string read_policy(const Reader& r, const YAML::Node& n) {
  std::string policy = r.text(n, "policy");
  if (!make_question_policy(policy)) {
    std::string names;
    for (const auto& name : question_policy_names()) names += (names.empty() ? "" : ", ") + name;
    r.fail(n, "unknown policy '" + policy + "' (" + names + ")");
  }
  return policy;
}

// With a map: the robot starts at the map's start unless `robot` gives a position, and the
// searched desks become coverage (thesis 3.1.1): the person's as searched, the robot's
// (`robot.searched_desks`) as seen.
void apply_map_coverage(const Reader& r, const YAML::Node& robot, ScenarioMap& map, Scenario& s) {
  if (!(robot && robot["position"]) && map.robot_start_m) s.robot_m = *map.robot_start_m;
  for (const auto& d : s.desks)
    if (d.searched) flag_desk(map, d.id, mapping::kSearchedByPerson);
  for (std::size_t k = 0; k < s.robot_history.searched_desk_ids.size(); ++k) {
    const int id = s.robot_history.searched_desk_ids[k];
    if (!flag_desk(map, id, mapping::kSeenByRobot))
      r.fail(robot["searched_desks"][k]["id"],
             "no desk " + std::to_string(id) + " in the map for searched_desks");
    // Searched by the robot: prediction skips it too (3.3.2).
    for (auto& d : s.desks)
      if (d.id == id) d.searched = true;
  }
}
}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& source,
                        const SceneMapBuilder& scenes) {
  Reader r(source);
  YAML::Node root = scenario_root(r, text, source);
  Scenario s;
  s.source = source;
  if (root["walking_speed_mps"])
    s.walking_speed_mps = r.positive(root["walking_speed_mps"], "walking_speed_mps");
  // With a map, its desks and frontiers are the scenario's; `desks` entries annotate map desks.
  std::shared_ptr<ScenarioMap> map;
  if (const auto m = root["map"]) {
    map = read_scenario_map(r, m, source, scenes, s);
    if (root["frontiers"])
      r.fail(root["frontiers"], "with a map the frontiers come from it; remove 'frontiers'");
  }
  if (const auto desks = root["desks"]) read_desks(r, desks, map != nullptr, s);
  if (const auto frontiers = root["frontiers"]) read_frontiers(r, frontiers, s);
  read_observations(r, r.require(root, "observations", "the scenario"), s);
  if (root["now_s"]) {
    s.now_s = r.number(root["now_s"], "now_s");
    if (*s.now_s < s.observations.back().time_s)
      r.fail(root["now_s"], "now_s is before the last observation");
  }
  if (root["travel_times"])
    s.travel_times = read_pairs(r, root["travel_times"], s, "travel_times", false);
  if (root["min_stays"]) s.min_stays = read_pairs(r, root["min_stays"], s, "min_stays", true);
  if (root["estimation"]) read_estimation(r, root["estimation"], s.estimation);
  if (root["prediction"]) read_prediction(r, root["prediction"], s.prediction);
  if (root["question"]) read_question(r, root["question"], s.question);
  if (root["policy"]) s.policy = read_policy(r, root["policy"]);
  if (root["answer"]) s.answer = read_answer(r, root["answer"]);
  if (root["robot"]) read_robot(r, root["robot"], s, map.get());
  if (root["person_question"]) read_person_question(r, root["person_question"], s);
  if (root["planning"]) {
    if (!map) r.fail(root["planning"], "planning options need a map");
    read_planning(r, root["planning"], s.planning);
  }
  s.next_viewpoint_given = s.robot_history.next_viewpoint.has_value();
  if (map) {
    apply_map_coverage(r, root["robot"], *map, s);
    s.map = std::move(map);
  }
  return s;
}

Scenario load_scenario(const std::string& path, const SceneMapBuilder& scenes) {
  std::ifstream in(path);
  if (!in) throw Error::in_file(path, "cannot open the scenario file");
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_scenario(buf.str(), path, scenes);
}

namespace {

Json place_json(const Place& p) {
  return Json{{"kind", kind_name(p.kind)},
              {"id", p.id},
              {"position", {p.position_m.x(), p.position_m.y()}}};
}

Json stops_json(const std::vector<Place>& stops) {
  Json a = Json::array();
  for (const auto& p : stops) a.push_back(place_json(p));
  return a;
}

Json reason_json(const Reason& r) {
  Json j{{"rule", r.rule}, {"thesis_section", r.thesis_section}, {"detail", r.detail}};
  j["candidates"] = r.candidates;
  j["value"] = r.value ? Json(*r.value) : Json(nullptr);
  j["threshold"] = r.threshold ? Json(*r.threshold) : Json(nullptr);
  return j;
}

Json question_json(const Question& q) {
  Json j{{"text", text_of(q)}};
  if (const auto* here = std::get_if<DidYouSearchHere>(&q)) {
    j["candidate"] = here->candidate;
    j["point"] = {here->point_m.x(), here->point_m.y()};
  }
  return j;
}

// One estimation candidate: its steps (desks and passages), stops and times.
Json estimation_candidate_json(const RouteCandidate& c) {
  Json steps = Json::array();
  for (const auto& st : c.steps) {
    if (st.is_passage()) {
      steps.push_back(Json{{"passage", {st.at.id, st.exit->id}}});
    } else {
      steps.push_back(Json{{"desk", st.at.id}});
    }
  }
  return Json{{"steps", steps},
              {"stops", stops_json(c.stops())},
              {"through_unknown", c.through_unknown()},
              {"travel_time_s", c.travel_time_s},
              {"stay_time_s", c.stay_time_s},
              {"min_stay_s", c.min_stay_s},
              {"deviation_s", c.deviation_s}};
}

// thesis 3.3.1: the routes between the last two observations (null with fewer than two);
// `estimated` gets the candidates.
Json estimation_json(const Scenario& s, const TravelTimeOracle& travel,
                     std::vector<RouteCandidate>& estimated) {
  const std::size_t n = s.observations.size();
  if (n < 2) return nullptr;
  EstimationProblem p;
  p.origin = Place::point(static_cast<int>(n - 2), s.observations[n - 2].position_m);
  p.destination = Place::point(static_cast<int>(n - 1), s.observations[n - 1].position_m);
  p.elapsed_s = s.observations[n - 1].time_s - s.observations[n - 2].time_s;
  p.desks = s.desks;
  p.frontiers = s.frontiers;
  const auto r = estimate_routes(p, travel, s.estimation);
  Json e{{"from_observation", n - 2},
         {"to_observation", n - 1},
         {"elapsed_s", r.elapsed_s},
         {"nodes_visited", r.nodes_visited},
         {"cut", to_string(r.cut)}};
  e["candidates"] = Json::array();
  for (const auto& c : r.candidates) e["candidates"].push_back(estimation_candidate_json(c));
  e["reason"] = reason_json(r.reason);
  estimated = r.candidates;
  return e;
}

// thesis 3.3.2: the prediction from the last observation, `since` seconds after it.
Json prediction_json(const PredictionResult& pr, std::size_t last_index, double since) {
  Json pj{
      {"from_observation", last_index}, {"time_since_seen_s", since}, {"horizon_s", pr.horizon_s}};
  pj["candidates"] = Json::array();
  for (const auto& c : pr.candidates) {
    pj["candidates"].push_back(Json{{"stops", stops_json(c.stops)},
                                    {"arrival_s", c.arrival_s},
                                    {"total_time_s", c.total_time_s},
                                    {"first_gap_s", c.first_gap_s}});
  }
  pj["reason"] = reason_json(pr.reason);
  return pj;
}

// thesis 4.1.1: the policy's decisions on the estimation and on the prediction; the question
// asked is about the estimation first, the prediction when the estimation is settled.
struct AskedQuestion {
  QuestionDecision on_estimation;
  QuestionDecision on_prediction;
  [[nodiscard]] bool about_estimation() const { return on_estimation.question.has_value(); }
  [[nodiscard]] const QuestionDecision& asked() const {
    return about_estimation() ? on_estimation : on_prediction;
  }
};

Json asked_question_json(const QuestionPolicy& policy, const AskedQuestion& q) {
  const QuestionDecision& asked = q.asked();
  Json j{{"policy", policy.name()}};
  j["about"] =
      asked.question ? Json(q.about_estimation() ? "estimation" : "prediction") : Json(nullptr);
  j["question"] = asked.question ? question_json(*asked.question) : Json(nullptr);
  j["estimation_reason"] = reason_json(q.on_estimation.reason);
  j["prediction_reason"] = reason_json(q.on_prediction.reason);
  return j;
}

// The person's answer and the candidates it selects among those the question was about.
Json answer_json(const Answer& answer, const AskedQuestion& q,
                 const std::vector<RouteCandidate>& estimated,
                 const std::vector<PredictionCandidate>& predicted,
                 const Eigen::Vector2d& person_m) {
  Json a{{"text", text_of(answer)}};
  if (const auto* pd = std::get_if<PointedDirection>(&answer))
    a["pointed_deg"] = geometry::rad_to_deg(pd->yaw_rad);
  const QuestionDecision& asked = q.asked();
  if (!asked.question) {
    a["selection"] = nullptr;
    a["note"] = "no question was asked, so the answer selects nothing";
    return a;
  }
  const auto stops = q.about_estimation() ? stops_of(estimated) : stops_of(predicted);
  const auto sel = apply_answer(*asked.question, answer, stops, person_m);
  Json sj;
  sj["selected"] = sel.selected ? Json(*sel.selected) : Json(nullptr);
  sj["remaining"] = sel.remaining;
  sj["reason"] = reason_json(sel.reason);
  a["selection"] = sj;
  return a;
}

// thesis 3.4: the planned action, its statistics and reason.
Json action_json(const PlannedAction& a) {
  const PlanningStats& st = a.stats;
  Json action{{"kind", to_string(a.kind)}};
  action["target"] =
      a.kind == ActionKind::kNone
          ? Json(nullptr)
          : Json{{"kind", a.kind == ActionKind::kObjectExploration ? "desk" : "frontier"},
                 {"id", a.target_id}};
  action["position"] = a.kind == ActionKind::kNone
                           ? Json(nullptr)
                           : Json::array({a.position_m.x(), a.position_m.y()});
  action["yaw_deg"] = geometry::rad_to_deg(a.yaw_rad);
  action["tilt_deg"] = geometry::rad_to_deg(a.tilt_rad);
  action["travel_time_s"] = a.travel_time_s;
  action["visible_cells"] = a.visible_cells;
  action["gain"] = a.gain;
  action["stats"] = Json{{"desks_with_unseen_surface", st.desks_with_unseen_surface},
                         {"candidate_positions", st.candidate_positions},
                         {"rejected_footprint", st.rejected_footprint},
                         {"unreachable", st.unreachable},
                         {"pruned", st.pruned},
                         {"evaluated", st.evaluated},
                         {"rays_cast", st.rays_cast},
                         {"frontiers_excluded", st.frontiers_excluded},
                         {"frontiers_unreachable", st.frontiers_unreachable}};
  action["reason"] = reason_json(a.reason);
  return action;
}

// The scenario's map: its source, grid, counts and coverage.
Json map_json(const ScenarioMap& m, const Eigen::Vector2d& robot_m) {
  const geometry::Grid2& g = m.labels.grid();
  Json mj{{"source", m.description},
          {"grid", {{"width", g.width}, {"height", g.height}, {"resolution_m", g.resolution}}},
          {"desks", m.desks.size()},
          {"frontiers", m.frontiers.size()},
          {"voxel_occlusion", m.voxels != nullptr},
          {"robot", {robot_m.x(), robot_m.y()}}};
  mj["cells_searched_by_person"] = m.labels.count(mapping::kSearchedByPerson);
  mj["cells_seen_by_robot"] = m.labels.count(mapping::kSeenByRobot);
  return mj;
}

// thesis 3.4: the robot's next action on the scenario's map; thesis 4.3.3: "Where will you
// search?" points at the planned viewpoint unless the scenario gives one (in `history`).
PlannedAction plan_on_map(const Scenario& s, const ScenarioMap& m, RobotSearchHistory& history) {
  PlanningInput in;
  in.map = &m.labels;
  in.frontiers = m.frontiers;
  in.robot_m = s.robot_m;
  in.voxels = m.voxels.get();
  PlannedAction a = plan_action(in, s.planning);
  if (a.kind != ActionKind::kNone) {
    if (!s.next_viewpoint_given) history.next_viewpoint = a.position_m;
  }
  return a;
}

// thesis 4.2-4.4: the robot's answer to the person's question, asked from `person_m`.
Json person_question_json(const Scenario& s, const PersonQuestion& question,
                          const Eigen::Vector2d& person_m, const RobotSearchHistory& history) {
  const auto ra = answer_person(s.robot_m, person_m, question, history, s.person_question_options);
  Json pj{{"answer", to_string(ra.kind)},
          {"face_deg", geometry::rad_to_deg(ra.face_yaw_rad)},
          {"reason", reason_json(ra.reason)}};
  pj["target"] = ra.target ? Json::array({ra.target->x(), ra.target->y()}) : Json(nullptr);
  pj["viewpoint"] = ra.viewpoint ? Json(*ra.viewpoint) : Json(nullptr);
  pj["cluster_desks"] = ra.cluster_desk_ids;
  return pj;
}

}  // namespace

std::string reason_about(const Scenario& s) {
  StraightLineTravelTimes line(s.walking_speed_mps);
  TableTravelTimes travel(&line);
  for (const auto& p : s.travel_times) travel.set_time(p.a, p.b, p.seconds);
  for (const auto& p : s.min_stays) travel.set_min_stay(p.a, p.b, p.seconds);
  const auto policy = make_question_policy(s.policy, s.question);
  if (!policy) throw Error::in_file(s.source, "unknown policy '" + s.policy + "'");

  Json out;
  out["scenario"] = s.source;
  std::vector<RouteCandidate> estimated;
  out["estimation"] = estimation_json(s, travel, estimated);

  const std::size_t n = s.observations.size();
  const Observation& last = s.observations.back();
  const double since = s.now_s ? *s.now_s - last.time_s : 0.0;
  const auto pr = predict_routes(Place::point(static_cast<int>(n - 1), last.position_m), since,
                                 s.desks, s.frontiers, travel, s.prediction);
  out["prediction"] = prediction_json(pr, n - 1, since);

  AskedQuestion q{policy->on_estimation(estimated), policy->on_prediction(pr.candidates)};
  out["question"] = asked_question_json(*policy, q);
  out["answer"] = s.answer ? answer_json(*s.answer, q, estimated, pr.candidates, last.position_m)
                           : Json(nullptr);

  RobotSearchHistory history = s.robot_history;
  Json action = nullptr;
  if (s.map) {
    action = action_json(plan_on_map(s, *s.map, history));
    out["map"] = map_json(*s.map, s.robot_m);
  } else {
    out["map"] = nullptr;
  }
  out["person_question"] =
      s.person_question ? person_question_json(s, *s.person_question, last.position_m, history)
                        : Json(nullptr);
  out["action"] = action;
  if (!s.map)
    out["action_note"] =
        "no map in the scenario, so no action is planned (add map: {scene: NAME} or map: {dir: "
        "PATH})";
  return out.dump(2) + "\n";
}

}  // namespace coseek::reasoning
