// Scene files: shipped scenes, every validation message with its exact FILE:LINE:COLUMN, round
// trips through scene_to_yaml, scene lookup and target placement.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "coseek/core/error.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/scene_generator.hpp"

namespace coseek::sim {
namespace {

// A small valid room, 6 m x 5 m. Line numbers matter: tests replace whole lines.
const std::vector<std::string> kBase = {
    "name: t",                         // 1
    "walls:",                          // 2
    "  - {from: [0, 0], to: [6, 0]}",  // 3
    "  - {from: [6, 0], to: [6, 5]}",  // 4
    "  - {from: [6, 5], to: [0, 5]}",  // 5
    "  - {from: [0, 5], to: [0, 0]}",  // 6
    "desks:",                          // 7
    "  - {id: 1, center: [2, 2.5]}",   // 8
    "  - {id: 2, center: [4, 2.5]}",   // 9
    "robot_start: {x: 1, y: 1}",       // 10
    "person_start: {x: 5, y: 1}",      // 11
};

// kBase with line `line` (1-based) replaced by `text` (several lines allowed), or appended
// lines when line is 0.
std::string with_line(int line, const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < kBase.size(); ++i) {
    out += (static_cast<int>(i) + 1 == line ? text : kBase[i]) + "\n";
  }
  if (line == 0) out += text + "\n";
  return out;
}
std::string base() { return with_line(-1, ""); }

// The message of the Error thrown by parse_scene, or "" when it parses.
std::string error_of(const std::string& text) {
  try {
    (void)parse_scene(text, "t.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(SceneIo, BaseSceneParses) {
  const Scene s = parse_scene(base(), "t.yaml");
  EXPECT_EQ(s.name, "t");
  ASSERT_EQ(s.walls.size(), 4u);
  ASSERT_EQ(s.desks.size(), 2u);
  EXPECT_EQ(s.desks[1].id, 2);
  EXPECT_DOUBLE_EQ(s.desks[1].center.x(), 4.0);
  EXPECT_DOUBLE_EQ(s.desks[0].size_m.x(), 1.2);  // built-in default
  EXPECT_DOUBLE_EQ(s.desks[0].top_height_m, 0.72);
  EXPECT_DOUBLE_EQ(s.robot_start.x, 1.0);
  EXPECT_DOUBLE_EQ(s.person_start.yaw, 0.0);
  EXPECT_EQ(s.targets.count, 2);  // default 3, at most one per desk
  EXPECT_EQ(s.source, std::filesystem::path("t.yaml"));
}

TEST(SceneIo, DefaultsAndUnitsApply) {
  const std::string text = with_line(1,
                                     "name: t\n"
                                     "defaults:\n"
                                     "  desk: {size: [1.6, 0.8], top_height: 0.9}\n"
                                     "  wall: {thickness: 0.2}") +
                           "boxes:\n  - {kind: shelf, center: [3, 4.5], size: [2, 0.4, 1.8], "
                           "yaw_deg: 90}\n";
  const Scene s = parse_scene(text, "t.yaml");
  EXPECT_DOUBLE_EQ(s.desks[0].size_m.x(), 1.6);
  EXPECT_DOUBLE_EQ(s.desks[1].top_height_m, 0.9);
  EXPECT_DOUBLE_EQ(s.walls[2].thickness_m, 0.2);
  ASSERT_EQ(s.boxes.size(), 1u);
  EXPECT_EQ(s.boxes[0].name, "shelf_1");
  EXPECT_NEAR(s.boxes[0].yaw_rad, geometry::kPi / 2, 1e-15);
}

TEST(SceneIo, SyntaxErrorHasPosition) {
  EXPECT_EQ(error_of(with_line(8, "  - {id: 1, center: [2, 2.5]"))
                .rfind("t.yaml:9:3: YAML syntax error", 0),
            0u)
      << error_of(with_line(8, "  - {id: 1, center: [2, 2.5]"));
  EXPECT_EQ(error_of("name: [unclosed\n"),
            "t.yaml:2:1: YAML syntax error: end of sequence flow not found");
}

TEST(SceneIo, UnknownKeySuggestsClosest) {
  EXPECT_EQ(error_of(with_line(8, "  - {id: 1, center: [2, 2.5], sise: [1, 1]}")),
            "t.yaml:8:31: unknown key 'sise' in desk 1 (did you mean 'size'?)");
  EXPECT_EQ(error_of(with_line(10, "robot_strat: {x: 1, y: 1}")),
            "t.yaml:10:1: unknown key 'robot_strat' in the scene (did you mean 'robot_start'?)");
}

TEST(SceneIo, WrongType) {
  EXPECT_EQ(error_of(with_line(8, "  - {id: 1, center: [2, abc]}")),
            "t.yaml:8:25: center must be a number, not 'abc'");
  EXPECT_EQ(error_of(with_line(8, "  - {id: 1, center: [2, 2.5], size: 3}")),
            "t.yaml:8:37: size must be a list of 2 numbers [x, y]");
  EXPECT_EQ(error_of(with_line(8, "  - {id: one, center: [2, 2.5]}")),
            "t.yaml:8:10: id must be an integer, not 'one'");
  EXPECT_EQ(error_of("name: t\nwalls: 3\n"), "t.yaml:2:8: walls must be a list");
  EXPECT_EQ(error_of(with_line(10, "robot_start: [1, 1]")),
            "t.yaml:10:14: robot_start must be a mapping of keys to values");
}

TEST(SceneIo, MissingRequiredKey) {
  EXPECT_EQ(error_of(with_line(9, "  - {id: 2}")),
            "t.yaml:9:5: desk 2 is missing required key 'center'");
  EXPECT_EQ(error_of(with_line(10, "")),
            "t.yaml:1:1: the scene is missing required key 'robot_start'");
  EXPECT_EQ(error_of(with_line(11, "person_start: {x: 5}")),
            "t.yaml:11:15: person_start is missing required key 'y'");
}

TEST(SceneIo, NonPositiveSizes) {
  EXPECT_EQ(error_of(with_line(8, "  - {id: 1, center: [2, 2.5], size: [1.2, -0.7]}")),
            "t.yaml:8:43: size must be positive (got -0.7)");
  EXPECT_EQ(error_of(with_line(0, "boxes:\n  - {center: [3, 4], size: [1, 0, 1]}")),
            "t.yaml:13:32: size must be positive (got 0)");
  EXPECT_EQ(error_of(with_line(3, "  - {from: [0, 0], to: [6, 0], thickness: 0}")),
            "t.yaml:3:43: thickness must be positive (got 0)");
}

TEST(SceneIo, DuplicateDeskId) {
  EXPECT_EQ(error_of(with_line(9, "  - {id: 1, center: [4, 2.5]}")),
            "t.yaml:9:10: duplicate desk id 1 (first used at line 8)");
}

TEST(SceneIo, DeskIntersectingWallUsesThickness) {
  // Desk 1 spans x 0.06..1.26; the west wall (x = 0, 0.1 thick) ends at x = 0.05: clear.
  EXPECT_EQ(error_of(with_line(8, "  - {id: 1, center: [0.66, 2.5]}")), "");
  // A 0.2 m thick west wall reaches x = 0.1: the same desk now intersects it.
  const std::string thick = with_line(8, "  - {id: 1, center: [0.66, 2.5]}");
  std::string text = thick;
  text.replace(text.find("  - {from: [0, 5], to: [0, 0]}"), 30,
               "  - {from: [0, 5], to: [0, 0], thickness: 0.2}");
  EXPECT_EQ(error_of(text), "t.yaml:8:5: desk 1 intersects wall 4 (line 6)");
  // A rotated desk poking through the south wall.
  EXPECT_EQ(error_of(with_line(9, "  - {id: 2, center: [4, 0.55], yaw_deg: 90}")),
            "t.yaml:9:5: desk 2 intersects wall 1 (line 3)");
}

TEST(SceneIo, DesksOverlapping) {
  EXPECT_EQ(error_of(with_line(9, "  - {id: 2, center: [3.0, 2.5]}")),
            "t.yaml:9:5: desk 2 overlaps desk 1 (line 8)");
  // Touching along an edge is allowed (back-to-back desks).
  EXPECT_EQ(error_of(with_line(9, "  - {id: 2, center: [2, 3.2]}")), "");
  EXPECT_EQ(
      error_of(with_line(0, "boxes:\n  - {name: cab, center: [2.5, 2.9], size: [0.6, 0.6, 1]}")),
      "t.yaml:8:5: desk 1 overlaps box 'cab' (line 13)");
  // A box hanging above the desk top does not collide with it.
  EXPECT_EQ(error_of(with_line(0,
                               "boxes:\n  - {name: lamp, center: [2, 2.5], size: [0.3, 0.3, 0.2], "
                               "base_z: 1.5}")),
            "");
}

TEST(SceneIo, StartPoses) {
  EXPECT_EQ(error_of(with_line(10, "robot_start: {x: 2, y: 2.0}")),
            "t.yaml:10:14: robot_start (2.00, 2.00) is inside or within 0.25 m of desk 1");
  EXPECT_EQ(error_of(with_line(11, "person_start: {x: 5.8, y: 1}")),
            "t.yaml:11:15: person_start (5.80, 1.00) is inside or within 0.25 m of wall 2");
  EXPECT_EQ(
      error_of(with_line(10, "robot_start: {x: 7, y: 1}")),
      "t.yaml:10:14: robot_start (7.00, 1.00) is outside the walls (no closed wall surrounds it)");
  // An open wall (the north wall missing) leaves everything outside.
  EXPECT_EQ(
      error_of(with_line(5, "")),
      "t.yaml:10:14: robot_start (1.00, 1.00) is outside the walls (no closed wall surrounds it)");
  EXPECT_EQ(error_of(with_line(11, "person_start: {x: 1.3, y: 1}")),
            "t.yaml:11:15: person_start is within 0.50 m of robot_start (they would overlap)");
}

TEST(SceneIo, FixedTargets) {
  EXPECT_EQ(error_of(with_line(0, "targets:\n  fixed:\n  - {desk: 1, offset: [0.7, 0]}")),
            "t.yaml:14:23: fixed target 1 is not on desk 1's top (offset must be within +-0.56 x "
            "+-0.31 m of its centre)");
  EXPECT_EQ(error_of(with_line(0, "targets:\n  fixed:\n  - {desk: 9}")),
            "t.yaml:14:12: fixed target 1 names desk 9, which does not exist");
  EXPECT_EQ(error_of(with_line(0, "targets: {count: 3}")),
            "t.yaml:12:18: count (3) exceeds the number of desks (2)");
  const Scene s =
      parse_scene(with_line(0, "targets:\n  fixed:\n  - {desk: 2, offset: [0.5, -0.2]}"), "t.yaml");
  ASSERT_EQ(s.targets.fixed.size(), 1u);
  EXPECT_EQ(s.targets.count, 1);
}

TEST(SceneIo, DuplicateKeyAndBadColor) {
  EXPECT_EQ(error_of(with_line(8, "  - {id: 1, center: [2, 2.5], id: 3}")),
            "t.yaml:8:31: duplicate key 'id' in desk 1 (first at line 8)");
  EXPECT_EQ(error_of(with_line(8, "  - {id: 1, center: [2, 2.5], color: [1, 2, 300]}")),
            "t.yaml:8:45: color components must be in 0-255");
}

TEST(SceneIo, EmptyOrNonMappingFile) {
  EXPECT_EQ(error_of(""), "t.yaml: the scene file is empty");
  EXPECT_EQ(error_of("- 1\n- 2\n"), "t.yaml:1:1: the scene must be a mapping of keys to values");
  EXPECT_EQ(error_of(with_line(10, "robot_start: {x: .nan, y: 1}")),
            "t.yaml:10:18: x must be a finite number");
}

TEST(SceneIo, LoadSceneReportsMissingFile) {
  try {
    (void)load_scene("/nonexistent/x.yaml");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/x.yaml: cannot open scene file");
  }
}

// ---------------------------------------------------------------------------------------------

TEST(ShippedScenes, AllValidateAndPassReachability) {
  const std::vector<std::string> names = shipped_scene_names();
  EXPECT_EQ(names, (std::vector<std::string>{"lab", "office", "open_plan", "thesis_office"}));
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const Scene s = load_scene(resolve_scene(name));
    EXPECT_EQ(s.name, name);
    const ReachabilityReport r = check_desk_reachability(s);
    EXPECT_TRUE(r.ok()) << r.message();
    EXPECT_GT(s.chairs.size(), 0u);
  }
}

TEST(ShippedScenes, SizesAsDocumented) {
  const Scene office = load_scene(resolve_scene("office"));
  EXPECT_GE(office.desks.size(), 12u);
  EXPECT_LE(office.desks.size(), 16u);
  const Eigen::Vector2d office_size = office.max_corner() - office.min_corner();
  EXPECT_NEAR(office_size.x(), 14.15, 0.2);
  EXPECT_NEAR(office_size.y(), 10.15, 0.2);
  EXPECT_EQ(office.targets.count, 3);
  const Scene open_plan = load_scene(resolve_scene("open_plan"));
  EXPECT_GE(open_plan.desks.size(), 30u);
  const Eigen::Vector2d op_size = open_plan.max_corner() - open_plan.min_corner();
  EXPECT_NEAR(op_size.x(), 25.15, 0.2);
  EXPECT_NEAR(op_size.y(), 20.15, 0.2);
}

TEST(ResolveScene, NamesPathsAndUnknown) {
  const auto office = resolve_scene("office");
  EXPECT_EQ(office.filename(), "office.yaml");
  EXPECT_TRUE(std::filesystem::is_regular_file(office));
  EXPECT_EQ(resolve_scene(office.string()), office);
  try {
    (void)resolve_scene("ofice");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown scene 'ofice': neither a file nor a shipped scene (shipped: lab, office, "
              "open_plan, thesis_office)");
  }
  EXPECT_THROW((void)resolve_scene("no/such/file.yaml"), Error);
}

TEST(ResolveScene, EnvironmentOverridesScenesDir) {
  const char* tmp_root = std::getenv("COSEEK_TEST_TMP");
  const std::filesystem::path dir =
      std::filesystem::path(tmp_root ? tmp_root : "/tmp") / "scene_io_env";
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "tiny.yaml") << base(); }
  const char* old = std::getenv("COSEEK_SCENES_DIR");
  const std::string saved = old ? old : "";
  ::setenv("COSEEK_SCENES_DIR", dir.c_str(), 1);
  EXPECT_EQ(scenes_dir(), dir);
  EXPECT_EQ(shipped_scene_names(), std::vector<std::string>{"tiny"});
  EXPECT_EQ(load_scene(resolve_scene("tiny")).desks.size(), 2u);
  if (old) {
    ::setenv("COSEEK_SCENES_DIR", saved.c_str(), 1);
  } else {
    ::unsetenv("COSEEK_SCENES_DIR");
  }
}

// ---------------------------------------------------------------------------------------------

void expect_same_scene(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.floor_color, b.floor_color);
  ASSERT_EQ(a.walls.size(), b.walls.size());
  for (std::size_t i = 0; i < a.walls.size(); ++i) {
    EXPECT_EQ(a.walls[i].from, b.walls[i].from);
    EXPECT_EQ(a.walls[i].to, b.walls[i].to);
    EXPECT_EQ(a.walls[i].thickness_m, b.walls[i].thickness_m);
    EXPECT_EQ(a.walls[i].height_m, b.walls[i].height_m);
    EXPECT_EQ(a.walls[i].color, b.walls[i].color);
  }
  ASSERT_EQ(a.desks.size(), b.desks.size());
  for (std::size_t i = 0; i < a.desks.size(); ++i) {
    const Desk &x = a.desks[i], &y = b.desks[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.center, y.center);
    EXPECT_EQ(x.size_m, y.size_m);
    EXPECT_EQ(x.yaw_rad, y.yaw_rad);
    EXPECT_EQ(x.top_height_m, y.top_height_m);
    EXPECT_EQ(x.top_thickness_m, y.top_thickness_m);
    EXPECT_EQ(x.leg_width_m, y.leg_width_m);
    EXPECT_EQ(x.color, y.color);
  }
  ASSERT_EQ(a.boxes.size(), b.boxes.size());
  for (std::size_t i = 0; i < a.boxes.size(); ++i) {
    EXPECT_EQ(a.boxes[i].name, b.boxes[i].name);
    EXPECT_EQ(a.boxes[i].kind, b.boxes[i].kind);
    EXPECT_EQ(a.boxes[i].center, b.boxes[i].center);
    EXPECT_EQ(a.boxes[i].size_m, b.boxes[i].size_m);
    EXPECT_EQ(a.boxes[i].yaw_rad, b.boxes[i].yaw_rad);
    EXPECT_EQ(a.boxes[i].base_z_m, b.boxes[i].base_z_m);
    EXPECT_EQ(a.boxes[i].color, b.boxes[i].color);
  }
  ASSERT_EQ(a.chairs.size(), b.chairs.size());
  for (std::size_t i = 0; i < a.chairs.size(); ++i) {
    EXPECT_EQ(a.chairs[i].center, b.chairs[i].center);
    EXPECT_EQ(a.chairs[i].yaw_rad, b.chairs[i].yaw_rad);
    EXPECT_EQ(a.chairs[i].color, b.chairs[i].color);
  }
  EXPECT_EQ(a.targets.count, b.targets.count);
  EXPECT_EQ(a.targets.radius_m, b.targets.radius_m);
  EXPECT_EQ(a.targets.color, b.targets.color);
  ASSERT_EQ(a.targets.fixed.size(), b.targets.fixed.size());
  for (std::size_t i = 0; i < a.targets.fixed.size(); ++i) {
    EXPECT_EQ(a.targets.fixed[i].desk_id, b.targets.fixed[i].desk_id);
    EXPECT_EQ(a.targets.fixed[i].offset_m, b.targets.fixed[i].offset_m);
  }
  EXPECT_EQ(a.robot_start.x, b.robot_start.x);
  EXPECT_EQ(a.robot_start.y, b.robot_start.y);
  EXPECT_EQ(a.robot_start.yaw, b.robot_start.yaw);
  EXPECT_EQ(a.person_start.x, b.person_start.x);
  EXPECT_EQ(a.person_start.y, b.person_start.y);
  EXPECT_EQ(a.person_start.yaw, b.person_start.yaw);
}

TEST(SceneYaml, RoundTripShippedScenes) {
  for (const std::string& name : shipped_scene_names()) {
    SCOPED_TRACE(name);
    const Scene a = load_scene(resolve_scene(name));
    const std::string text = scene_to_yaml(a);
    const Scene b = parse_scene(text, name + "-copy.yaml");
    expect_same_scene(a, b);
    EXPECT_EQ(scene_to_yaml(b), text);
  }
}

TEST(SceneYaml, RoundTripEveryField) {
  const std::string text = with_line(1,
                                     "name: \"odd \\\"name\\\"\"\n"
                                     "description: two\\lines\n"
                                     "floor_color: [1, 2, 3]") +
                           "boxes:\n"
                           "  - {name: b, kind: cabinet, center: [5, 4.2], size: [0.9, 0.5, 1.1], "
                           "yaw_deg: 33.3, base_z: 0.25, color: [9, 8, 7]}\n"
                           "chairs:\n  - {center: [2, 1.7], yaw_deg: 91.25, color: [4, 5, 6]}\n"
                           "targets:\n  radius: 0.05\n  color: [10, 11, 12]\n  fixed:\n"
                           "    - {desk: 1, offset: [0.1, -0.05]}\n"
                           "    - {desk: 2, offset: [-0.3, 0.2]}\n";
  std::string t = text;
  t.replace(t.find("  - {id: 2, center: [4, 2.5]}"), 29,
            "  - {id: 2, center: [4, 2.5], size: [1.3, 0.75], yaw_deg: -17.5, top_height: 0.8, "
            "top_thickness: 0.04, leg_width: 0.06, color: [1, 1, 1]}");
  const Scene a = parse_scene(t, "t.yaml");
  EXPECT_EQ(a.name, "odd \"name\"");
  EXPECT_EQ(a.description, "two\\lines");
  const Scene b = parse_scene(scene_to_yaml(a), "copy.yaml");
  expect_same_scene(a, b);
}

// ---------------------------------------------------------------------------------------------

TEST(PlaceTargets, DeterministicDistinctOnTop) {
  const Scene office = load_scene(resolve_scene("office"));
  std::set<int> ever_chosen;
  std::set<std::vector<int>> combinations;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const std::vector<Target> t = place_targets(office, seed);
    const std::vector<Target> again = place_targets(office, seed);
    ASSERT_EQ(t.size(), 3u);
    ASSERT_EQ(again.size(), 3u);
    std::set<int> desks;
    std::vector<int> ids;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_EQ(t[i].center, again[i].center);
      EXPECT_EQ(t[i].desk_id, again[i].desk_id);
      desks.insert(t[i].desk_id);
      ids.push_back(t[i].desk_id);
      ever_chosen.insert(t[i].desk_id);
      const Desk* d = office.find_desk(t[i].desk_id);
      ASSERT_NE(d, nullptr);
      EXPECT_EQ(t[i].radius_m, 0.04);
      // Resting on the top: centre one radius above the top surface.
      EXPECT_DOUBLE_EQ(t[i].center.z(), d->top_height_m + 0.04);
      // Inside the top with the margin radius + 5 cm, in the desk's own frame.
      const Eigen::Vector2d rel = t[i].center.head<2>() - d->center;
      const double c = std::cos(d->yaw_rad), s = std::sin(d->yaw_rad);
      const Eigen::Vector2d local(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y());
      EXPECT_LE(std::abs(local.x()), d->size_m.x() / 2 - 0.09 + 1e-9);
      EXPECT_LE(std::abs(local.y()), d->size_m.y() / 2 - 0.09 + 1e-9);
    }
    EXPECT_EQ(desks.size(), 3u) << "targets on distinct desks";
    combinations.insert(ids);
  }
  // Every desk is drawn at some seed, and the seeds give many different trials.
  EXPECT_EQ(ever_chosen.size(), office.desks.size());
  EXPECT_GT(combinations.size(), 150u);
}

TEST(PlaceTargets, FixedTargetsFollowDeskYaw) {
  const Scene s =
      parse_scene(with_line(9, "  - {id: 2, center: [4, 2.5], yaw_deg: 90}") +
                      "targets:\n  radius: 0.05\n  fixed:\n    - {desk: 2, offset: [0.3, 0.1]}\n",
                  "t.yaml");
  for (std::uint64_t seed : {0u, 7u}) {
    const std::vector<Target> t = place_targets(s, seed);
    ASSERT_EQ(t.size(), 1u);
    EXPECT_EQ(t[0].desk_id, 2);
    // Desk x axis points to world +y: offset (0.3, 0.1) lands at (4 - 0.1, 2.5 + 0.3).
    EXPECT_NEAR(t[0].center.x(), 3.9, 1e-12);
    EXPECT_NEAR(t[0].center.y(), 2.8, 1e-12);
    EXPECT_DOUBLE_EQ(t[0].center.z(), 0.72 + 0.05);
  }
}

TEST(PlaceTargets, CountLimitedByDesks) {
  Scene s = parse_scene(base(), "t.yaml");
  s.targets.count = 2;
  std::set<int> desks;
  for (const Target& t : place_targets(s, 3)) desks.insert(t.desk_id);
  EXPECT_EQ(desks, (std::set<int>{1, 2}));
  s.targets.count = 0;
  EXPECT_TRUE(place_targets(s, 3).empty());
}

}  // namespace
}  // namespace coseek::sim

namespace coseek::sim {
namespace {

// The annotated example in docs/scenes.md is a valid scene.
TEST(SceneDocs, ExampleValidates) {
  std::ifstream in(std::string(COSEEK_SOURCE_DIR) + "/docs/scenes.md");
  ASSERT_TRUE(in) << "docs/scenes.md not found";
  std::string line, yaml;
  bool inside = false;
  while (std::getline(in, line)) {
    if (!inside && line == "```yaml") {
      inside = true;
    } else if (inside && line == "```") {
      break;
    } else if (inside) {
      yaml += line + "\n";
    }
  }
  ASSERT_FALSE(yaml.empty());
  const Scene s = parse_scene(yaml, "docs/scenes.md");
  EXPECT_EQ(s.name, "small_office");
  EXPECT_EQ(s.targets.fixed.size(), 2u);
  EXPECT_DOUBLE_EQ(s.walls[0].thickness_m, 0.12);  // from defaults
  EXPECT_DOUBLE_EQ(s.walls[1].thickness_m, 0.2);
  EXPECT_TRUE(check_desk_reachability(s).ok());
}

}  // namespace
}  // namespace coseek::sim
