// coseek detect --dataset and coseek bench detect end to end on a small generated scene (two
// desks), checked against the scene's ground truth; bad sequences exit 2 and leave nothing.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "coseek/datasets/detection_eval.hpp"
#include "coseek/datasets/scene_truth.hpp"

#include "support/run_coseek.hpp"

namespace {
namespace fs = std::filesystem;
namespace datasets = coseek::datasets;
using coseek::test::CliRun;
using coseek::test::run_coseek;

fs::path scratch(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  const fs::path dir =
      fs::path(root && *root ? root : fs::temp_directory_path().string()) / "detect_ds" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Nothing named OUT or OUT.partial-* next to it.
bool nothing_left(const fs::path& out) {
  if (fs::exists(out)) return false;
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    if (e.path().filename().string().rfind(out.filename().string() + ".partial", 0) == 0)
      return false;
  return true;
}

std::vector<Eigen::Vector2d> polygon_of(const nlohmann::json& j) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : j) out.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
  return out;
}

// A generated two-desk room and a tour of it, recorded once (1 Hz, noise on).
const fs::path& sequence() {
  static const fs::path dir = [] {
    const fs::path root = scratch("seq");
    const CliRun g =
        run_coseek("-q scene generate --seed 3 --desks 2 --out " + (root / "room.yaml").string());
    EXPECT_EQ(g.exit_code, 0) << g.output;
    const CliRun r =
        run_coseek("-q record --scene " + (root / "room.yaml").string() +
                   " --tour --rgbd-hz 1 --laser-hz 5 --out " + (root / "seq").string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return root / "seq";
  }();
  return dir;
}

TEST(DetectDatasetCli, DesksTargetsAndTimelineMatchTheSceneTruth) {
  const fs::path out = scratch("out") / "result";
  const CliRun r = run_coseek("detect --dataset " + sequence().string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"desks.json", "timeline.jsonl", "frontiers.json", "overlay.png"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  const datasets::SceneTruth truth = datasets::read_scene_truth(sequence() / "scene_truth.json");
  ASSERT_EQ(truth.desks.size(), 2u);
  const nlohmann::json j = nlohmann::json::parse(bytes_of(out / "desks.json"));

  // Every truth desk found once (IoU >= 0.5, height within 3 cm), no other desk.
  ASSERT_EQ(j.at("desks").size(), truth.desks.size()) << j.dump(1);
  for (const datasets::DeskTruth& t : truth.desks) {
    int matched = 0;
    for (const auto& d : j["desks"]) {
      if (datasets::polygon_iou(polygon_of(d.at("polygon")), t.polygon) < 0.5) continue;
      ++matched;
      EXPECT_NEAR(d.at("top_height_m").get<double>(), t.top_height_m, 0.03);
      EXPECT_GT(d.at("area_m2").get<double>(), 0.3);
    }
    EXPECT_EQ(matched, 1) << "truth desk " << t.id;
  }
  // Every object on a desk is a true apple (within 10 cm) on that desk; most apples are found.
  std::size_t found = 0;
  for (const auto& d : j["desks"]) {
    for (const auto& o : d.at("objects")) {
      EXPECT_EQ(o.at("kind"), "apple");
      const Eigen::Vector3d p(o["position"][0].get<double>(), o["position"][1].get<double>(),
                              o["position"][2].get<double>());
      const datasets::ObjectTruth* best = nullptr;
      for (const datasets::ObjectTruth& t : truth.objects)
        if (best == nullptr || (t.position - p).norm() < (best->position - p).norm()) best = &t;
      ASSERT_NE(best, nullptr);
      EXPECT_LT((best->position - p).norm(), 0.1) << o.dump();
      const datasets::DeskTruth* desk = truth.find_desk(best->desk_id);
      ASSERT_NE(desk, nullptr);
      EXPECT_GE(datasets::polygon_iou(polygon_of(d["polygon"]), desk->polygon), 0.5);
      ++found;
    }
  }
  EXPECT_GE(found, truth.objects.size() - 1) << j.dump(1);
  EXPECT_TRUE(j.at("unassigned_objects").empty()) << j.dump(1);

  // The timeline has one line per frame with growing frame numbers, and ends with the desks of
  // desks.json.
  std::istringstream lines(bytes_of(out / "timeline.jsonl"));
  std::string line;
  std::size_t n = 0;
  nlohmann::json last;
  while (std::getline(lines, line)) {
    last = nlohmann::json::parse(line);
    EXPECT_EQ(last.at("frame").get<std::size_t>(), ++n);
  }
  EXPECT_GT(n, 10u);
  ASSERT_EQ(last.at("desks").size(), j["desks"].size());
  for (std::size_t i = 0; i < j["desks"].size(); ++i)
    EXPECT_EQ(last["desks"][i].at("id"), j["desks"][i].at("id"));
  EXPECT_GE(last.at("frontiers").get<int>(), 0);
  EXPECT_EQ(bytes_of(out / "overlay.png").substr(1, 3), "PNG");

  // Same input, same bytes.
  const fs::path again = out.parent_path() / "again";
  ASSERT_EQ(run_coseek("-q detect --dataset " + sequence().string() + " --out " + again.string())
                .exit_code,
            0);
  for (const char* f : {"desks.json", "timeline.jsonl", "frontiers.json", "overlay.png"})
    EXPECT_EQ(bytes_of(out / f), bytes_of(again / f)) << f;
}

TEST(DetectDatasetCli, BadSequencesExitTwoNamingTheFileAndLeaveNothing) {
  const fs::path root = scratch("bad");
  {
    const fs::path out = root / "out_missing";
    const CliRun r =
        run_coseek("detect --dataset " + (root / "absent").string() + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("absent"), std::string::npos) << r.output;
    EXPECT_TRUE(nothing_left(out));
  }
  {
    const fs::path seq = root / "no_rgb";
    fs::copy(sequence(), seq, fs::copy_options::recursive);
    fs::remove(seq / "rgb.txt");
    const fs::path out = root / "out_no_rgb";
    const CliRun r = run_coseek("detect --dataset " + seq.string() + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("rgb.txt"), std::string::npos) << r.output;
    EXPECT_TRUE(nothing_left(out));
  }
  {
    const fs::path seq = root / "bad_truth";
    fs::copy(sequence(), seq, fs::copy_options::recursive);
    std::ofstream(seq / "scene_truth.json", std::ios::trunc) << "{\"desks\": [\n";
    const fs::path out = root / "out_bad_truth";
    const CliRun r = run_coseek("detect --dataset " + seq.string() + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("scene_truth.json"), std::string::npos) << r.output;
    EXPECT_TRUE(nothing_left(out));
  }
  {
    // --cloud and --dataset together: one input only.
    const CliRun r = run_coseek("detect --dataset " + sequence().string() +
                                " --cloud x.pcd --out " + (root / "out_both").string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
  }
}

TEST(BenchDetectCli, SmallGeneratedSceneAgainstItsTruth) {
  const fs::path out = scratch("bench") / "result";
  const CliRun r = run_coseek(
      "-q bench detect --scenes generated:1 --generated-desks 2 --rgbd-hz 1 --laser-hz 5 "
      "--out " +
      out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(bytes_of(out / "detection.json"));
  const nlohmann::json& o = j.at("overall");
  for (const char* k : {"desk_precision", "desk_recall", "mean_iou", "id_switches",
                        "desk_update_ms", "frontier_precision", "frontier_recall"})
    EXPECT_TRUE(o.contains(k)) << k;
  ASSERT_EQ(j.at("scenes").size(), 1u);
  const nlohmann::json& s = j["scenes"].begin().value();
  // The generator made exactly two desks and the tour views both.
  EXPECT_EQ(s.at("truth_desks").get<int>(), 2);
  EXPECT_EQ(s.at("matched_desks").get<int>(), 2);
  EXPECT_EQ(s.at("detected_desks").get<int>(), 2);
  EXPECT_DOUBLE_EQ(o.at("desk_precision").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(o.at("desk_recall").get<double>(), 1.0);
  EXPECT_GE(o.at("mean_iou").get<double>(), 0.8);
  EXPECT_LT(s.at("height_error_m").get<double>(), 0.03);
  EXPECT_LT(s.at("centroid_error_m").get<double>(), 0.05);
  EXPECT_EQ(o.at("id_switches").get<int>(), 0);
  EXPECT_GT(o.at("frontier_recall").get<double>(), 0.5);
  EXPECT_GT(o.at("frontier_precision").get<double>(), 0.5);
  EXPECT_GE(s.at("targets").get<int>(), 1);
  EXPECT_EQ(s.at("targets_found"), s.at("targets"));
  EXPECT_EQ(s.at("targets_on_right_desk"), s.at("targets"));
  const std::string md = bytes_of(out / "detection.md");
  EXPECT_NE(md.find("| **overall** |"), std::string::npos) << md;

  // Bad scene lists are exit 2 and leave nothing.
  const fs::path bad = out.parent_path() / "bad";
  for (const char* scenes : {"generated:0", "office,,lab", "no_such_scene"}) {
    const CliRun b =
        run_coseek(std::string("-q bench detect --scenes ") + scenes + " --out " + bad.string());
    EXPECT_EQ(b.exit_code, 2) << scenes << ": " << b.output;
    EXPECT_TRUE(nothing_left(bad)) << scenes;
  }
}

}  // namespace
