#include "coseek/datasets/scene_truth.hpp"

#include <gtest/gtest.h>

#include "coseek/core/error.hpp"
#include "datasets/test_dirs.hpp"

namespace coseek::datasets {
namespace {
namespace fs = std::filesystem;

SceneTruth sample_truth() {
  SceneTruth t;
  t.scene = "office";
  t.desks.push_back({1, {{0.1, 0.2}, {1.3, 0.2}, {1.3, 0.9}, {0.1, 0.9}}, 0.72});
  t.desks.push_back({4, {{3.0, 1.0}, {3.7, 1.7}, {3.0, 2.4}}, 0.75});
  t.obstacles.push_back({"shelf_1", "shelf", {{5, 5}, {6, 5}, {6, 5.4}, {5, 5.4}}, 0.0, 1.8});
  t.objects.push_back({"apple", 1, {0.5, 0.6, 0.76}, 0.04});
  t.objects.push_back({"apple", 4, {3.3, 1.7, 0.79}, 0.035});
  return t;
}

TEST(SceneTruth, JsonRoundTrip) {
  const fs::path dir = test::scratch_dir("scene_truth");
  const SceneTruth want = sample_truth();
  write_scene_truth(dir / "scene_truth.json", want);
  const SceneTruth got = read_scene_truth(dir / "scene_truth.json");
  EXPECT_EQ(got.scene, want.scene);
  ASSERT_EQ(got.desks.size(), 2u);
  EXPECT_EQ(got.desks[1].id, 4);
  EXPECT_EQ(got.desks[1].polygon, want.desks[1].polygon);
  EXPECT_EQ(got.desks[0].top_height_m, 0.72);
  ASSERT_EQ(got.obstacles.size(), 1u);
  EXPECT_EQ(got.obstacles[0].kind, "shelf");
  EXPECT_EQ(got.obstacles[0].top_height_m, 1.8);
  EXPECT_EQ(got.obstacles[0].footprint, want.obstacles[0].footprint);
  ASSERT_EQ(got.objects.size(), 2u);
  EXPECT_EQ(got.objects[1].desk_id, 4);
  EXPECT_EQ(got.objects[1].position, want.objects[1].position);
  EXPECT_EQ(got.objects[1].radius_m, 0.035);
  ASSERT_NE(got.find_desk(4), nullptr);
  EXPECT_EQ(got.find_desk(2), nullptr);
  // Same truth, same bytes.
  EXPECT_EQ(scene_truth_to_json(got), test::file_bytes(dir / "scene_truth.json"));
}

void expect_error(const std::string& text, const std::vector<std::string>& parts) {
  try {
    (void)parse_scene_truth(text, "t.json");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts)
      EXPECT_NE(msg.find(p), std::string::npos) << msg << "\nlacks: " << p;
  }
}

TEST(SceneTruth, BadFilesNameTheProblem) {
  expect_error("{\n  \"scene\": \"x\",\n  \"desks\": [,]\n}", {"t.json:3:", "parse error"});
  expect_error(
      R"({"scene": "x", "desks": [{"id": 1, "top_height_m": 0.7, "polygon": [[0, 0], [1, 0]]}]})",
      {"t.json: desks[0].polygon", "at least 3"});
  expect_error(R"({"scene": "x", "desks": [{"id": "a", "top_height_m": 0.7, "polygon": []}]})",
               {"desks[0].id", "integer"});
  expect_error(R"({"scene": "x", "desks": [], "tables": []})", {"unknown key 'tables'"});
  expect_error(R"({"desks": []})", {"missing key 'scene'"});
  const SceneTruth t = sample_truth();
  std::string dup = scene_truth_to_json(t);
  dup.replace(dup.find("\"id\": 4"), 7, "\"id\": 1");
  expect_error(dup, {"desks[1].id", "duplicate desk id 1"});
}

}  // namespace
}  // namespace coseek::datasets
