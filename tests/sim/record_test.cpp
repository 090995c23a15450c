#include "coseek/sim/recorder.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <map>

#include "coseek/core/error.hpp"
#include "coseek/datasets/scene_truth.hpp"
#include "coseek/datasets/tum.hpp"
#include "coseek/sim/primitives.hpp"
#include "datasets/test_dirs.hpp"

namespace coseek::sim {
namespace {
namespace fs = std::filesystem;

Wall wall(double x0, double y0, double x1, double y1) {
  Wall w;
  w.from = {x0, y0};
  w.to = {x1, y1};
  return w;
}

// A 6 m x 4 m room with two desks, a shelf and fixed targets on both desks.
Scene small_scene() {
  Scene s;
  s.name = "record_small";
  s.walls = {wall(0, 0, 6, 0), wall(6, 0, 6, 4), wall(6, 4, 0, 4), wall(0, 4, 0, 0)};
  Desk d;
  d.id = 1;
  d.center = {1.5, 2.0};
  s.desks.push_back(d);
  d.id = 2;
  d.center = {4.2, 3.0};
  d.yaw_rad = 0.3;
  s.desks.push_back(d);
  Box shelf;
  shelf.name = "shelf";
  shelf.kind = "shelf";
  shelf.center = {3.0, 0.35};
  shelf.size_m = {1.2, 0.4, 1.8};
  s.boxes.push_back(shelf);
  s.targets.fixed = {{1, {0.2, 0.1}}, {2, {-0.3, 0.0}}};
  s.targets.count = 2;
  s.robot_start = {4.5, 1.3, geometry::kPi};
  s.person_start = {5.2, 1.0, 0.0};
  return s;
}

Trajectory short_trajectory() {
  const auto w = parse_waypoints(
      "- {x: 4.5, y: 1.3, yaw_deg: 180, tilt_deg: -15}\n"
      "- {x: 3.0, y: 1.3, yaw_deg: 135, tilt_deg: -15, wait_s: 1}\n",
      "short.yaml");
  return trajectory_from_waypoints(w);
}

std::map<std::string, std::string> all_files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = test::file_bytes(e.path());
  }
  return out;
}

TEST(Record, SameSeedGivesIdenticalFilesAtAnyThreadCount) {
  const fs::path root = test::scratch_dir("record_determinism");
  const Scene scene = small_scene();
  const Trajectory tr = short_trajectory();
  RecordOptions o;
  o.max_frames = 4;
  o.write_labels = true;
  o.seed = 11;
  o.batch_frames = 3;
  o.threads = 1;
  (void)record_sequence(scene, tr, o, root / "one");
  o.threads = 2;
  (void)record_sequence(scene, tr, o, root / "two");
  o.seed = 12;
  (void)record_sequence(scene, tr, o, root / "other_seed");
  const auto one = all_files(root / "one"), two = all_files(root / "two");
  ASSERT_EQ(one.size(), two.size());
  // 4 frames x (rgb, depth, labels) + index files, ground truth, metadata.
  EXPECT_GE(one.size(), 12u + 9u);
  for (const auto& [name, bytes] : one) {
    ASSERT_TRUE(two.count(name)) << name;
    EXPECT_TRUE(bytes == two.at(name)) << name << " differs between 1 and 2 threads";
  }
  // The seed does reach the noise: another seed changes the depth images and scans.
  const auto other = all_files(root / "other_seed");
  EXPECT_NE(one.at("scans.txt"), other.at("scans.txt"));
  EXPECT_NE(one.at("depth/" + datasets::format_timestamp(0.5) + ".png"),
            other.at("depth/" + datasets::format_timestamp(0.5) + ".png"));
}

TEST(Record, AnInterruptedRecordingLeavesNothing) {
  const fs::path root = test::scratch_dir("record_interrupted");
  RecordOptions o;
  o.max_frames = 6;
  o.batch_frames = 1;
  EXPECT_THROW((void)record_sequence(small_scene(), short_trajectory(), o, root / "seq",
                                     [](std::size_t done, std::size_t) {
                                       if (done == 3) throw std::runtime_error("interrupted");
                                     }),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(root / "seq"));
  EXPECT_TRUE(fs::is_empty(root)) << "staging directory left behind";
}

struct CliResult {
  int exit_code = -1;
  std::string output;
};

CliResult run(const std::string& args) {
  const std::string cmd = std::string(COSEEK_BIN) + " " + args + " 2>&1";
  CliResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(Record, ShortTourRecordingReadsBackConsistently) {
  const fs::path root = test::scratch_dir("record_cli");
  const Scene scene = small_scene();
  test::put_file(root / "small.yaml", scene_to_yaml(scene));
  const fs::path out = root / "seq";
  const CliResult r = run("record --scene " + (root / "small.yaml").string() + " --out " +
                          out.string() + " --tour --frames 5 --labels --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("recorded 5 frames, 21 scans, 2.0 s simulated"), std::string::npos)
      << r.output;

  const datasets::TumSequence seq = datasets::TumSequence::open(out);
  ASSERT_EQ(seq.size(), 5u);
  EXPECT_TRUE(seq.has_intrinsics_file());
  EXPECT_EQ(seq.intrinsics().width, 640);
  const auto scans = datasets::read_scans(seq.scans_path());
  ASSERT_EQ(scans.size(), 21u);  // 10 Hz over 0..2 s
  EXPECT_EQ(scans[0].ranges_m.size(), 1081u);
  const datasets::SceneTruth truth = datasets::read_scene_truth(out / "scene_truth.json");
  ASSERT_EQ(truth.desks.size(), 2u);
  ASSERT_EQ(truth.objects.size(), 2u);

  // Every pixel labelled as a desk top back-projects (depth, intrinsics, pose) onto that desk's
  // top: the files agree with each other and with the scene.
  std::size_t desk_pixels = 0;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const perception::RgbdFrame f = seq.load(i);
    ASSERT_EQ(f.labels.size(), f.depth_m.size());
    for (int v = 0; v < f.intrinsics.height; v += 4) {
      for (int u = 0; u < f.intrinsics.width; u += 4) {
        const std::size_t p = f.pixel(u, v);
        if (label_kind(f.labels[p]) != ElementKind::kDeskTop || f.depth_m[p] <= 0) continue;
        const datasets::DeskTruth* desk = truth.find_desk(label_index(f.labels[p]));
        ASSERT_NE(desk, nullptr);
        const Eigen::Vector3d w = f.world_T_camera * f.intrinsics.back_project(u, v, f.depth_m[p]);
        // Top surface or its edge (the top is 3 cm thick); noise is a few millimetres here.
        ASSERT_NEAR(w.z(), desk->top_height_m - 0.015, 0.03)
            << "frame " << i << " pixel " << u << "," << v;
        ++desk_pixels;
      }
    }
  }
  EXPECT_GT(desk_pixels, 500u);

  // A bad trajectory file is exit 2 with FILE:LINE:COLUMN and leaves the earlier output alone.
  test::put_file(root / "bad.yaml", "- {x: 4.5, y: 1.3}\n- {x: 3.0, why: 1.3}\n");
  const CliResult bad = run("record --scene " + (root / "small.yaml").string() + " --out " +
                            out.string() + " --trajectory " + (root / "bad.yaml").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find((root / "bad.yaml").string() + ":2:12: unknown key 'why'"),
            std::string::npos)
      << bad.output;
  EXPECT_EQ(datasets::TumSequence::open(out).size(), 5u);
}

}  // namespace
}  // namespace coseek::sim
