// coseek detect --cloud end to end: desks.json and the overlay on a real capture, and bad inputs
// (exit 2, one message naming the file, no output directory).
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "coseek/datasets/pcd_sequence.hpp"

#include "support/run_coseek.hpp"

namespace {
namespace fs = std::filesystem;

using CliRun = coseek::test::CliRun;
CliRun run(const std::string& args) { return coseek::test::run_coseek(args); }

fs::path scratch(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  const fs::path dir =
      fs::path(root && *root ? root : fs::temp_directory_path().string()) / "detect_cli" / name;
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

fs::path real_file(const std::string& name) {
  const char* env = std::getenv("COSEEK_REAL_DATA");
  const fs::path dir = env && *env ? fs::path(env) : fs::path(COSEEK_REAL_DATA_DEFAULT);
  return dir / name;
}

TEST(DetectCli, OfficeCloudGivesOneDeskAboveTheFloor) {
  const fs::path office = real_file("office1.pcd");
  if (!fs::exists(office))
    GTEST_SKIP() << "real capture " << office
                 << " not found (set COSEEK_REAL_DATA to the folder with the real captures)";
  const fs::path out = scratch("office") / "result";
  const CliRun r = run("detect --cloud " + office.string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read_file(out / "desks.json"));
  ASSERT_FALSE(j["floor"].is_null());
  EXPECT_EQ(j["frame"], "floor");
  ASSERT_EQ(j["up"].size(), 3u);
  int in_band = 0;
  for (const auto& d : j["desks"]) {
    ASSERT_TRUE(d["top_height_m"].is_number());
    const double h = d["top_height_m"].get<double>();
    if (h >= 0.6 && h <= 0.9) ++in_band;
    EXPECT_GE(d["polygon"].size(), 3u);
    EXPECT_GT(d["area_m2"].get<double>(), 0.0);
    EXPECT_TRUE(d["objects"].is_array());
  }
  EXPECT_EQ(in_band, 1);
  const std::string png = read_file(out / "overlay.png");
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

void expect_bad_input(const std::string& name, const fs::path& input) {
  const fs::path out = input.parent_path() / "out";
  const CliRun r = run("detect --cloud " + input.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << name << ": " << r.output;
  EXPECT_NE(r.output.find(input.filename().string()), std::string::npos)
      << name << ": " << r.output;
  EXPECT_FALSE(fs::exists(out)) << name;
}

TEST(DetectCli, BadInputsExitTwoWithoutOutput) {
  {
    const fs::path dir = scratch("empty");
    std::ofstream(dir / "empty.pcd").close();
    expect_bad_input("empty file", dir / "empty.pcd");
  }
  {
    const fs::path dir = scratch("text");
    std::ofstream(dir / "notes.pcd") << "this is not a point cloud\n1 2 3\n";
    expect_bad_input("non-PCD file", dir / "notes.pcd");
  }
  {
    const fs::path dir = scratch("missing");
    expect_bad_input("missing file", dir / "absent.pcd");
  }
  {
    const fs::path dir = scratch("nan");
    coseek::datasets::PcdCloud nan_cloud;
    nan_cloud.width = 16;
    nan_cloud.height = 8;
    nan_cloud.points.assign(16 * 8,
                            Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    nan_cloud.nan_count = nan_cloud.points.size();
    coseek::datasets::write_pcd(dir / "nan.pcd", nan_cloud);
    expect_bad_input("only NaNs", dir / "nan.pcd");
  }
  {
    const CliRun r = run("detect --out " + (scratch("noinput") / "out").string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
  }
}

}  // namespace
