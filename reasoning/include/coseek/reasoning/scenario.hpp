#pragma once
// A reasoning scenario: desks, frontiers, travel times and timed observations of the person, and
// optionally a map to plan the robot's next action on, read from a YAML file (format in
// docs/reasoning.md), and the library's answers to it as JSON.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/reasoning/action_planning.hpp"
#include "coseek/reasoning/dialogue.hpp"
#include "coseek/reasoning/person_questions.hpp"
#include "coseek/reasoning/places.hpp"
#include "coseek/reasoning/route_estimation.hpp"
#include "coseek/reasoning/route_prediction.hpp"

namespace coseek::reasoning {

struct Observation {
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  double time_s = 0.0;
};

struct TimedPair {
  Place a, b;
  double seconds = 0.0;
};

// A desk of a scenario map: id and top outline (world metres).
struct MapDesk {
  int id = 0;
  std::vector<Eigen::Vector2d> polygon_m;
};

// The map a scenario plans the robot's action on (thesis 3.4): occupancy states and desk ids in a
// LabelMap (coverage flags are added from the scenario), frontiers, desks, and optionally a
// voxel map for the viewpoint occlusion.
struct ScenarioMap {
  std::string description;  // what it was built from (printed in the output)
  mapping::LabelMap labels;
  std::vector<mapping::Frontier> frontiers;
  std::vector<MapDesk> desks;  // ids ascending
  std::shared_ptr<const mapping::VoxelMap> voxels;
  std::optional<Eigen::Vector2d> robot_start_m;  // used when the scenario gives no robot position
};

// `map:` of a scenario file: a scene (shipped name or file) or a `coseek map` output directory.
struct MapSpec {
  enum class Kind { kScene, kDir };
  Kind kind = Kind::kScene;
  std::string value;     // as written in the file
  std::string base_dir;  // folder of the scenario file (relative paths start there)
  double resolution_m = 0.05;
  // Known areas (axis-aligned, world min and max corners); cells outside all are unknown. Empty:
  // everything known.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> known;
  bool use_voxels = true;  // dir: octomap.bt for the occlusion when present
};

// Builds a scene map (the scene library sits above this one, so the caller provides it). Throws
// coseek::Error naming the scene file for a bad scene.
using SceneMapBuilder = std::function<ScenarioMap(const MapSpec&)>;

// Reads a `coseek map` output directory: occupancy.yaml (+ its image), desks.json, frontiers.json
// (recomputed from the occupancy when absent), coverage.json when present, octomap.bt when present
// and `use_voxels`. Throws coseek::Error naming the file that is missing or malformed.
[[nodiscard]] ScenarioMap load_map_dir(const std::string& dir, bool use_voxels = true);

// Writes the desk ids of `map.desks` into `map.labels` (cells whose centre lies inside a polygon;
// a later desk wins a shared cell) and returns the cells written per desk.
std::size_t write_desk_ids(ScenarioMap& map);

// Marks every cell outside the known areas unknown (empty list: nothing changes).
void restrict_to_known(ScenarioMap& map, const MapSpec& spec);

// Frontiers of the map's occupancy (mapping::FrontierMap, ids from 1 in first-cell order) into
// `map.frontiers` and the LabelMap's frontier layer.
void recompute_frontiers(ScenarioMap& map, const mapping::FrontierOptions& options = {});

struct Scenario {
  std::string source;  // file it was read from
  std::vector<DeskInfo> desks;
  std::vector<FrontierInfo> frontiers;
  // Straight-line travel at this speed for every pair the tables do not list.
  double walking_speed_mps = 1.0;
  std::vector<TimedPair> travel_times;
  std::vector<TimedPair> min_stays;
  // Observations of the person, oldest first; observation i is Place::point(i, ...).
  std::vector<Observation> observations;
  // Time now; the person was last seen at the last observation (default: now is that time).
  std::optional<double> now_s;
  RouteEstimationOptions estimation;
  RoutePredictionOptions prediction;
  QuestionOptions question;
  std::string policy = "thesis";
  std::optional<Answer> answer;  // the person's answer to the question the robot asks
  // The robot's side (thesis 4.2-4.4): its position and search history, and a question the
  // person asks it (from the last observed position).
  Eigen::Vector2d robot_m = Eigen::Vector2d::Zero();
  RobotSearchHistory robot_history;
  std::optional<PersonQuestion> person_question;
  PersonQuestionOptions person_question_options;
  // The map (with the searched desks as coverage flags) and the planner's options, when the file
  // has `map:`; the planned action is printed then.
  std::shared_ptr<const ScenarioMap> map;
  ActionPlanningOptions planning;
  bool next_viewpoint_given = false;  // else the planned viewpoint answers "Where will you search?"
};

// Reads and validates a scenario; throws coseek::Error "FILE:LINE:COLUMN: message" on bad input.
// `scenes` builds `map: {scene: ...}`; without it such a file is an error.
[[nodiscard]] Scenario load_scenario(const std::string& path, const SceneMapBuilder& scenes = {});
// Parses scenario text (`source` names it in errors; relative map paths start at its folder).
[[nodiscard]] Scenario parse_scenario(const std::string& text, const std::string& source,
                                      const SceneMapBuilder& scenes = {});

// Runs estimation (between the last two observations), prediction (from the last one), the
// policy's question and the answer's selection, and with a map the planned action (3.4); returns
// pretty JSON (deterministic).
[[nodiscard]] std::string reason_about(const Scenario& scenario);

}  // namespace coseek::reasoning
