// Scenario maps (thesis 3.4 in `coseek reason`): a `coseek map` output directory read back, the
// searched desks as coverage flags, the planned action equal to plan_action on the same map,
// Object then Frontier Exploration, bad map input, and the shipped scene scenarios end to end.

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "coseek/core/error.hpp"
#include "coseek/mapping/map_io.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/reasoning/action_planning.hpp"
#include "coseek/reasoning/scenario.hpp"
#include "support/run_coseek.hpp"

namespace coseek::reasoning {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path scratch(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  const fs::path dir = fs::path(root ? root : "/tmp") / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& path, const std::string& text) {
  std::ofstream o(path);
  o << text;
}

// A 10 m x 8 m room at 0.1 m, walls round it; x > 8 m unknown (one frontier at x = 8); desk 1 at
// x 2..4, y 4..5 and desk 2 at x 5..7, y 4..5 (their legs occupied at the corners).
void write_map_dir(const fs::path& dir) {
  fs::create_directories(dir);
  const geometry::Grid2 grid = geometry::Grid2::covering({0.0, 0.0}, {10.0, 8.0}, 0.1);
  std::vector<mapping::CellState> states(grid.size(), mapping::CellState::kFree);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      const Eigen::Vector2d c = grid.center_of({x, y});
      const bool wall = x == 0 || y == 0 || y == grid.height - 1;
      if (c.x() > 8.0) states[grid.index({x, y})] = mapping::CellState::kUnknown;
      if (wall) states[grid.index({x, y})] = mapping::CellState::kOccupied;
    }
  }
  std::vector<float> occ(grid.size(), 0.0f);
  for (std::size_t i = 0; i < occ.size(); ++i)
    occ[i] = states[i] == mapping::CellState::kOccupied ? 1.0f : 0.0f;
  mapping::write_map(dir / "occupancy.yaml", mapping::make_map_file(grid, states, occ));
  write(dir / "desks.json", R"({"desks": [
  {"id": 1, "polygon": [[2, 4], [4, 4], [4, 5], [2, 5]], "top_height_m": 0.72},
  {"id": 2, "polygon": [[5, 4], [7, 4], [7, 5], [5, 5]], "top_height_m": 0.72}]}
)");
}

const char* kScenario = R"(map: {dir: office_map}
desks:
  - {id: 1, searched: true}
observations:
  - {position: [1.0, 1.0], time_s: 0.0}
robot:
  position: [1.0, 2.0]
)";

TEST(ScenarioMap, MapDirGivesDesksFrontiersCoverageAndTheAction) {
  const fs::path dir = scratch("scenario_map_dir");
  write_map_dir(dir / "office_map");
  const Scenario s = parse_scenario(kScenario, (dir / "s.yaml").string());
  ASSERT_TRUE(s.map);
  ASSERT_EQ(s.map->desks.size(), 2u);
  ASSERT_EQ(s.desks.size(), 2u);
  EXPECT_EQ(s.desks[0].id, 1);
  EXPECT_TRUE(s.desks[0].searched);
  EXPECT_FALSE(s.desks[1].searched);
  EXPECT_NEAR(s.desks[1].centre_m.x(), 6.0, 1e-12);  // polygon centroid
  // 20 x 10 desk cells each; desk 1's flagged as searched by the person.
  EXPECT_EQ(s.map->labels.count(mapping::kSearchedByPerson), 200u);
  EXPECT_EQ(s.map->labels.count(mapping::kSeenByRobot), 0u);
  ASSERT_EQ(s.map->frontiers.size(), 1u);  // recomputed: the x = 8 boundary
  ASSERT_EQ(s.frontiers.size(), 1u);

  const json j = json::parse(reason_about(s));
  const json& a = j["action"];
  ASSERT_EQ(a["kind"], "object-exploration") << a.dump(2);
  EXPECT_EQ(a["target"]["kind"], "desk");
  EXPECT_EQ(a["target"]["id"], 2);
  // The same as the library on the same map.
  const PlannedAction p = plan_action({&s.map->labels, s.map->frontiers, s.robot_m, nullptr});
  EXPECT_EQ(a["position"][0].get<double>(), p.position_m.x());
  EXPECT_EQ(a["position"][1].get<double>(), p.position_m.y());
  EXPECT_EQ(a["visible_cells"].get<std::size_t>(), p.visible_cells);
  EXPECT_GT(p.visible_cells, 0u);
  EXPECT_EQ(a["reason"]["thesis_section"], "3.4");
  EXPECT_EQ(j["map"]["desks"], 2);
  EXPECT_EQ(j["map"]["voxel_occlusion"], false);

  // Desk 2 seen by the robot too: Frontier Exploration to the x = 8 frontier.
  std::string both = kScenario;
  both += "  searched_desks: [{id: 2}]\n";
  const Scenario s2 = parse_scenario(both, (dir / "s.yaml").string());
  EXPECT_EQ(s2.map->labels.count(mapping::kSeenByRobot), 200u);
  const json j2 = json::parse(reason_about(s2));
  ASSERT_EQ(j2["action"]["kind"], "frontier-exploration") << j2["action"].dump(2);
  EXPECT_EQ(j2["action"]["target"]["id"], s2.map->frontiers[0].id);
  EXPECT_NEAR(j2["action"]["position"][0].get<double>(), 7.95, 1e-9);  // last known column
  EXPECT_GT(j2["action"]["travel_time_s"].get<double>(), 6.9 / 0.5);
}

TEST(ScenarioMap, OctomapInTheDirectoryGivesVoxelOcclusion) {
  const fs::path dir = scratch("scenario_map_voxels");
  write_map_dir(dir / "office_map");
  // A 1.5 m high box wall south of desk 2 (x 4.5..7.5, y 3.0..3.3), 0.05 m voxels.
  octomap::OcTree tree(0.05);
  for (double x = 4.525; x < 7.5; x += 0.05)
    for (double y = 3.025; y < 3.3; y += 0.05)
      for (double z = 0.025; z < 1.5; z += 0.05) tree.updateNode(octomap::point3d(x, y, z), true);
  tree.writeBinary((dir / "office_map" / "octomap.bt").string());
  const Scenario s = parse_scenario(kScenario, (dir / "s.yaml").string());
  ASSERT_TRUE(s.map->voxels);
  const json j = json::parse(reason_about(s));
  EXPECT_EQ(j["map"]["voxel_occlusion"], true);
  const json& a = j["action"];
  ASSERT_EQ(a["kind"], "object-exploration") << a.dump(2);
  PlanningInput in{&s.map->labels, s.map->frontiers, s.robot_m, nullptr, s.map->voxels.get()};
  const PlannedAction p = plan_action(in);
  EXPECT_EQ(a["visible_cells"].get<std::size_t>(), p.visible_cells);
  EXPECT_EQ(a["position"][0].get<double>(), p.position_m.x());
  EXPECT_NE(a["reason"]["detail"].get<std::string>().find("voxel map"), std::string::npos);
  EXPECT_GT(a["stats"]["rays_cast"].get<int>(), 0);
  // voxels: false ignores the file.
  const std::string rest = std::string(kScenario).substr(std::string(kScenario).find('\n') + 1);
  const Scenario off =
      parse_scenario("map: {dir: office_map, voxels: false}\n" + rest, (dir / "s.yaml").string());
  EXPECT_FALSE(off.map->voxels);
}

TEST(ScenarioMap, WithoutAMapTheActionIsNullWithANote) {
  const json j = json::parse(reason_about(parse_scenario(
      "desks: [{id: 1, centre: [1, 1]}]\nobservations: [{position: [0, 0], time_s: 0}]\n",
      "s.yaml")));
  EXPECT_TRUE(j["action"].is_null());
  EXPECT_NE(j["action_note"].get<std::string>().find("no map"), std::string::npos);
  EXPECT_TRUE(j["map"].is_null());
}

std::string error_of(const std::string& text, const fs::path& source) {
  try {
    (void)parse_scenario(text, source.string());
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioMap, BadMapInputNamesTheFile) {
  const fs::path dir = scratch("scenario_map_errors");
  const fs::path src = dir / "s.yaml";
  const std::string obs = "observations: [{position: [1, 1], time_s: 0}]\n";
  EXPECT_EQ(error_of("map: {dir: nope}\n" + obs, src),
            src.string() + ":1:12: map dir 'nope' not found (looked for " +
                (dir / "nope").string() + ")");
  EXPECT_NE(error_of("map: {}\n" + obs, src).find(":1:6: map needs 'scene'"), std::string::npos);
  EXPECT_NE(error_of("map: {scene: office}\n" + obs, src).find("needs a scene builder"),
            std::string::npos);
  // A map directory without desks.json, then with a broken one.
  write_map_dir(dir / "m");
  fs::remove(dir / "m" / "desks.json");
  EXPECT_EQ(error_of("map: {dir: m}\n" + obs, src),
            src.string() + ":1:12: map: " + (dir / "m" / "desks.json").string() +
                ": missing (a coseek map output has desks.json)");
  write(dir / "m" / "desks.json", "{\"desks\": [\n  {\"id\": 1, \"polygon\": [[0, 0], [1, 0]\n");
  EXPECT_NE(error_of("map: {dir: m}\n" + obs, src)
                .find((dir / "m" / "desks.json").string() + ":3:1: JSON syntax error"),
            std::string::npos);
  write(dir / "m" / "desks.json", R"({"desks": [{"id": 1, "polygon": [[0, 0], [1, 0]]}]})");
  EXPECT_NE(error_of("map: {dir: m}\n" + obs, src)
                .find("desks.json: desks[0] needs a \"polygon\" of 3 or more"),
            std::string::npos);
  write_map_dir(dir / "m");
  EXPECT_EQ(error_of("map: {dir: m}\ndesks: [{id: 7}]\n" + obs, src),
            src.string() + ":2:14: no desk 7 in the map (desks: 1, 2)");
  EXPECT_NE(error_of("map: {dir: m}\nfrontiers: []\n" + obs, src)
                .find(":2:12: with a map the frontiers come from it"),
            std::string::npos);
  EXPECT_NE(error_of("map: {dir: m}\nplanning: {robot_speed_mps: 0}\n" + obs, src)
                .find(":2:29: robot_speed_mps must be > 0"),
            std::string::npos);
  EXPECT_NE(error_of("planning: {}\n" + obs, src).find(":1:11: planning options need a map"),
            std::string::npos);
}

std::string shipped(const std::string& name) {
  return std::string(COSEEK_SOURCE_DIR) + "/datasets/scenarios/" + name;
}

TEST(ScenarioMapCommand, OfficeObjectExploration) {
  const auto r = test::run_coseek("reason --scenario " + shipped("office_object_exploration.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  const json& a = j["action"];
  ASSERT_EQ(a["kind"], "object-exploration") << a.dump(2);
  const int desk = a["target"]["id"].get<int>();
  EXPECT_GE(desk, 1);
  EXPECT_LE(desk, 10);  // 11-14 searched by the person, 15 seen by the robot
  EXPECT_GT(a["visible_cells"].get<int>(), 0);
  EXPECT_EQ(j["map"]["desks"], 15);
  EXPECT_EQ(j["map"]["frontiers"], 0);  // the whole scene is known
  EXPECT_FALSE(j["estimation"]["candidates"].empty());
}

TEST(ScenarioMapCommand, OfficeFrontierExploration) {
  const auto r =
      test::run_coseek("reason --scenario " + shipped("office_frontier_exploration.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  const json& a = j["action"];
  ASSERT_EQ(a["kind"], "frontier-exploration") << a.dump(2);
  EXPECT_EQ(j["map"]["desks"], 5);      // 11-15 have their centre in the known part
  EXPECT_EQ(j["map"]["frontiers"], 2);  // south and north of the partition
  EXPECT_EQ(a["stats"]["desks_with_unseen_surface"], 0);
  // Its viewpoint is on the known side of the boundary, and the robot points at it when asked.
  EXPECT_GT(a["position"][0].get<double>(), 6.6);
  EXPECT_LT(a["position"][0].get<double>(), 6.7);
  EXPECT_EQ(j["person_question"]["answer"], "point");
  EXPECT_EQ(j["person_question"]["target"], a["position"]);
}

TEST(ScenarioMapCommand, BadSceneExitsTwo) {
  const fs::path dir = scratch("scenario_map_cli");
  write(dir / "s.yaml",
        "map: {scene: no_such_scene}\nobservations: [{position: [1, 1], time_s: 0}]\n");
  const fs::path out = dir / "out.json";
  const auto r =
      test::run_coseek("reason --scenario " + (dir / "s.yaml").string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find((dir / "s.yaml").string() + ":1:14: map: unknown scene 'no_such_scene'"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace coseek::reasoning
