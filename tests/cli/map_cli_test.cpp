// End-to-end: `coseek map` on a recorded sequence, `coseek map info` on its files, bad inputs.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "coseek/datasets/map_sequence.hpp"
#include "coseek/datasets/tum.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/mapping/map_io.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/desk_detector.hpp"
#include "coseek/perception/map_pipeline.hpp"

#include "support/run_coseek.hpp"

namespace {
namespace fs = std::filesystem;
using namespace coseek;

using Result = coseek::test::CliRun;
Result run(const std::string& args) { return coseek::test::run_coseek(args); }

fs::path scratch(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  const fs::path dir = fs::path(root && *root ? root : "/tmp/coseek_test_tmp") / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void put(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// Nothing named OUT or OUT.partial-* next to it.
bool nothing_left(const fs::path& out) {
  if (fs::exists(out)) return false;
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    if (e.path().filename().string().rfind(out.filename().string() + ".partial", 0) == 0)
      return false;
  return true;
}

// A short noise-free office recording (8 frames, laser at 2 Hz), made once.
const fs::path& sequence() {
  static const fs::path dir = [] {
    const fs::path root = scratch("map_cli");
    const Result r =
        run("-q record --scene office --tour --frames 8 --no-noise --laser-hz 2 --out " +
            (root / "seq").string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return root / "seq";
  }();
  return dir;
}

fs::path copy_of_sequence(const std::string& name) {
  const fs::path dir = scratch("map_cli_" + name) / "seq";
  fs::copy(sequence(), dir, fs::copy_options::recursive);
  return dir;
}

TEST(MapCli, WritesFiveFilesThatReadBackAsThePipelineMadeThem) {
  const fs::path out = scratch("map_cli_out") / "maps";
  const Result r = run("map --dataset " + sequence().string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("mapped 8 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("points in"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("occupancy from laser scans"), std::string::npos) << r.output;
  for (const char* f : {"occupancy.pgm", "occupancy.yaml", "octomap.bt", "labelmap.png",
                        "frontiers.json", "desks.json"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;

  // The same pipeline in process: the files hold exactly its maps.
  perception::MapPipeline pipeline;
  datasets::map_sequence(pipeline, sequence());
  perception::DeskTracker desks;
  desks.recompute(*pipeline.slice(), pipeline.voxel_map().tree());
  desks.write_to(pipeline.label_map());
  const nlohmann::json desks_json = nlohmann::json::parse(bytes_of(out / "desks.json"));
  ASSERT_EQ(desks_json.at("desks").size(), desks.desks().size());
  for (std::size_t i = 0; i < desks.desks().size(); ++i) {
    EXPECT_EQ(desks_json["desks"][i].at("id").get<int>(), desks.desks()[i].id);
    EXPECT_DOUBLE_EQ(desks_json["desks"][i].at("top_height_m").get<double>(),
                     desks.desks()[i].top_height_m);
    EXPECT_EQ(desks_json["desks"][i].at("polygon").size(), desks.desks()[i].polygon.size());
  }
  const mapping::MapFile map = mapping::read_map(out / "occupancy.yaml");
  ASSERT_EQ(map.grid, pipeline.occupancy().grid());
  for (std::size_t i = 0; i < map.grid.size(); ++i)
    ASSERT_EQ(static_cast<int>(map.states[i]), static_cast<int>(pipeline.occupancy().state(i)));

  const mapping::VoxelMap voxels = mapping::VoxelMap::load(out / "octomap.bt");
  std::size_t occupied = 0, free = 0;
  perception::count_voxels(voxels.tree(), occupied, free);
  EXPECT_EQ(occupied, pipeline.stats().occupied_voxels);
  EXPECT_EQ(free, pipeline.stats().free_voxels);
  EXPECT_GT(occupied, 1000u);

  int w = 0, h = 0;
  const std::vector<std::uint8_t> png =
      datasets::decode_rgb_png(bytes_of(out / "labelmap.png"), "labelmap.png", w, h);
  const mapping::RgbImage expected = mapping::render_label_map(pipeline.label_map());
  ASSERT_EQ(w, expected.width);
  ASSERT_EQ(h, expected.height);
  EXPECT_TRUE(png == expected.rgb);

  const mapping::FrontiersFile fr = mapping::read_frontiers_json(out / "frontiers.json");
  EXPECT_EQ(fr.grid, pipeline.occupancy().grid());
  ASSERT_EQ(fr.frontiers.size(), pipeline.frontiers().frontiers().size());
  for (std::size_t i = 0; i < fr.frontiers.size(); ++i) {
    EXPECT_EQ(fr.frontiers[i].id, pipeline.frontiers().frontiers()[i].id);
    EXPECT_EQ(fr.frontiers[i].cells.size(), pipeline.frontiers().frontiers()[i].cells.size());
  }

  // map info reads them all back.
  const Result info = run("map info " + out.string());
  EXPECT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("occupied"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("frontiers"), std::string::npos) << info.output;

  // A second run replaces the output with identical bytes.
  const fs::path again = out.parent_path() / "again";
  ASSERT_EQ(run("-q map --dataset " + sequence().string() + " --out " + again.string()).exit_code,
            0);
  for (const char* f : {"occupancy.pgm", "occupancy.yaml", "octomap.bt", "labelmap.png",
                        "frontiers.json", "desks.json"})
    EXPECT_EQ(bytes_of(out / f), bytes_of(again / f)) << f;
}

TEST(MapCli, NoScansProjectsTheVoxelMapAndSaysSo) {
  const fs::path out = scratch("map_cli_noscans") / "maps";
  const Result r =
      run("map --no-scans --dataset " + sequence().string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("0 scans"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no laser scans used"), std::string::npos) << r.output;
  const mapping::MapFile map = mapping::read_map(out / "occupancy.yaml");
  std::size_t known = 0;
  for (mapping::CellState s : map.states) known += s != mapping::CellState::kUnknown ? 1 : 0;
  EXPECT_GT(known, 500u);
}

void expect_bad_dataset(const fs::path& dataset, const std::string& names) {
  const fs::path out = dataset.parent_path() / "out";
  const Result r = run("map --dataset " + dataset.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(names), std::string::npos) << r.output;
  EXPECT_TRUE(nothing_left(out)) << out;
}

TEST(MapCli, CorruptDepthImageIsExitTwoAndLeavesNothing) {
  const fs::path seq = copy_of_sequence("corrupt_depth");
  const auto index = datasets::read_index_file(seq / "depth.txt");
  ASSERT_GE(index.size(), 4u);
  const fs::path png = seq / index[3].file;
  put(png, bytes_of(png).substr(0, 200));
  expect_bad_dataset(seq, index[3].file);
}

TEST(MapCli, MissingRgbIndexIsExitTwoAndLeavesNothing) {
  const fs::path seq = copy_of_sequence("no_rgb");
  fs::remove(seq / "rgb.txt");
  expect_bad_dataset(seq, "rgb.txt");
}

TEST(MapCli, BadGroundTruthLineIsExitTwoAndLeavesNothing) {
  const fs::path seq = copy_of_sequence("bad_gt");
  std::string gt = bytes_of(seq / "groundtruth.txt");
  gt += "17.000000 1.0 2.0 oops 0 0 0 1\n";
  put(seq / "groundtruth.txt", gt);
  expect_bad_dataset(seq, "groundtruth.txt");
}

TEST(MapCli, MissingDatasetAndMissingOptionsAreExitTwo) {
  const fs::path root = scratch("map_cli_missing");
  expect_bad_dataset(root / "nothing_here", "nothing_here");
  const Result r = run("map --out " + (root / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--dataset"), std::string::npos) << r.output;
}

TEST(MapCli, OutputOverAForeignDirectoryIsRefused) {
  const fs::path root = scratch("map_cli_foreign");
  fs::create_directories(root / "mine");
  put(root / "mine" / "keep.txt", "user data");
  const Result r =
      run("map --dataset " + sequence().string() + " --out " + (root / "mine").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(bytes_of(root / "mine" / "keep.txt"), "user data");
}

// Broken map files through the command that reads them.
TEST(MapCli, BrokenMapFilesAreExitTwoNamingTheFile) {
  const fs::path root = scratch("map_cli_broken");
  const fs::path out = root / "maps";
  ASSERT_EQ(run("-q map --frames 2 --dataset " + sequence().string() + " --out " + out.string())
                .exit_code,
            0);

  // A PGM with a wrong header (magic P6), read through its YAML and directly.
  std::string pgm = bytes_of(out / "occupancy.pgm");
  ASSERT_EQ(pgm.substr(0, 2), "P5");
  pgm[1] = '6';
  put(out / "occupancy.pgm", pgm);
  Result r = run("map info " + (out / "occupancy.yaml").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("occupancy.pgm"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("P6"), std::string::npos) << r.output;
  r = run("map info " + (out / "occupancy.pgm").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;

  // A YAML without `resolution`.
  std::string yaml = bytes_of(out / "occupancy.yaml");
  const std::size_t at = yaml.find("resolution");
  ASSERT_NE(at, std::string::npos);
  yaml.erase(at, yaml.find('\n', at) - at + 1);
  put(root / "noresolution.yaml", yaml);
  r = run("map info " + (root / "noresolution.yaml").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("noresolution.yaml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("resolution"), std::string::npos) << r.output;

  // A truncated .bt.
  const std::string bt = bytes_of(out / "octomap.bt");
  put(root / "truncated.bt", bt.substr(0, bt.size() / 2));
  r = run("map info " + (root / "truncated.bt").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("truncated.bt"), std::string::npos) << r.output;
}

}  // namespace
