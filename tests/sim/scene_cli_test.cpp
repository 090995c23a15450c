// End to end: the `coseek scene` commands run as a separate process.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "coseek/sim/scene.hpp"
#include "coseek/sim/scene_generator.hpp"
#include "coseek/sim/scene_render.hpp"

namespace coseek::sim {
#include "support/run_coseek.hpp"

namespace {
namespace fs = std::filesystem;

using CliRun = coseek::test::CliRun;
CliRun run(const std::string& args) { return coseek::test::run_coseek(args); }

fs::path scratch(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  const fs::path dir =
      fs::path(root ? root : fs::temp_directory_path().string()) / "scene_cli" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Width and height from a PNG's IHDR chunk (big-endian at bytes 16..23).
std::pair<int, int> png_size(const std::string& bytes) {
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned char>(bytes[at]) << 24) |
           (static_cast<unsigned char>(bytes[at + 1]) << 16) |
           (static_cast<unsigned char>(bytes[at + 2]) << 8) |
           static_cast<unsigned char>(bytes[at + 3]);
  };
  if (bytes.size() < 24) return {0, 0};
  return {static_cast<int>(be32(16)), static_cast<int>(be32(20))};
}

TEST(SceneCli, ValidateShippedScenes) {
  const CliRun r = run("scene validate office lab open_plan");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("office: ok (15 desks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("lab: ok (16 desks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("open_plan: ok (47 desks"), std::string::npos) << r.output;
}

TEST(SceneCli, ValidateBadFileExits2WithPosition) {
  const fs::path dir = scratch("validate");
  const fs::path bad = dir / "bad.yaml";
  std::string text = read_file(resolve_scene("office"));
  const std::string from = "  - {id: 7, center: [2.6, 5.2]}";
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos);
  // Which line the desk is on, counted in the shipped file.
  const int line =
      1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  text.replace(at, from.size(), "  - {id: 7, centre: [2.6, 5.2]}");
  std::ofstream(bad) << text;
  const CliRun r = run("scene validate " + resolve_scene("office").string() + " " + bad.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(bad.string() + ":" + std::to_string(line) +
                          ":13: unknown key 'centre' in desk 7 (did you mean 'center'?)"),
            std::string::npos)
      << r.output;
  // The good file is still reported as good.
  EXPECT_NE(r.output.find("office.yaml: ok"), std::string::npos) << r.output;
}

TEST(SceneCli, ValidateReportsUnreachableDesk) {
  const fs::path dir = scratch("unreachable");
  const fs::path file = dir / "walled.yaml";
  Scene s = load_scene(resolve_scene("lab"));
  // A wall closing the door between the two rooms.
  Wall w;
  w.from = {6, 2.9};
  w.to = {6, 4.1};
  w.thickness_m = 0.12;
  s.walls.push_back(w);
  std::ofstream(file) << scene_to_yaml(s);
  const CliRun r = run("scene validate " + file.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(file.string() +
                          ": desks 7, 8, 9, 10, 11, 12, 13, 14, 15, 16 have no viewing spot "
                          "reachable from robot_start"),
            std::string::npos)
      << r.output;
}

TEST(SceneCli, RenderOfficeWritesPng) {
  const fs::path dir = scratch("render");
  const fs::path png = dir / "office.png";
  const CliRun r = run("scene render office --out " + png.string() + " --seed 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string bytes = read_file(png);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  // Same size as the in-process picture: 14.15 m x 10.15 m at 50 px/m plus margins and title.
  const Scene office = load_scene(resolve_scene("office"));
  const TopDownImage image = render_top_down(office, place_targets(office, 4));
  const auto [w, h] = png_size(bytes);
  EXPECT_EQ(w, image.width);
  EXPECT_EQ(h, image.height);
  EXPECT_NEAR(w, 14.15 * 50 + 80, 2);
  EXPECT_NEAR(h, 10.15 * 50 + 80 + 34, 2);
  EXPECT_EQ(encode_png(image), bytes);
  // No temporary files left beside it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(SceneCli, RenderToMissingDirectoryFails) {
  const fs::path dir = scratch("render_bad");
  const CliRun r = run("scene render office --out " + (dir / "no" / "x.png").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "no"));
  const CliRun unknown = run("scene render nowhere --out " + (dir / "x.png").string());
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.output.find("unknown scene 'nowhere'"), std::string::npos) << unknown.output;
  EXPECT_FALSE(fs::exists(dir / "x.png"));
}

TEST(SceneCli, GenerateWritesValidScene) {
  const fs::path dir = scratch("generate");
  const fs::path file = dir / "gen.yaml";
  const CliRun r = run("scene generate --seed 11 --desks 14 --rooms 3 --out " + file.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Scene s = load_scene(file);
  EXPECT_EQ(s.desks.size(), 14u);
  EXPECT_TRUE(check_desk_reachability(s).ok());
  // The command writes exactly what the library generates for the same options.
  GeneratorOptions o;
  o.seed = 11;
  o.desks = 14;
  o.rooms = 3;
  EXPECT_EQ(read_file(file), scene_to_yaml(generate_scene(o)));
  const CliRun v = run("scene validate " + file.string());
  EXPECT_EQ(v.exit_code, 0) << v.output;
  const CliRun bad = run("scene generate --seed 1 --desks 0 --out " + (dir / "x.yaml").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "x.yaml"));
}

TEST(SceneCli, ListShippedScenes) {
  const CliRun r = run("scene list");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.output, "lab\noffice\nopen_plan\nthesis_office\n");
}

}  // namespace
}  // namespace coseek::sim
