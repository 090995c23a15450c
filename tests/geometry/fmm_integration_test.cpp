// The travel-time cache, `coseek fmm` on a ROS map, and agreement with scikit-fmm.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "coseek/geometry/travel_time_cache.hpp"

namespace coseek::geometry {
namespace {
namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  fs::path p = fs::path(root ? root : fs::temp_directory_path().string()) / ("fmm_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

int run(const std::string& cmd) { return std::system((cmd + " > /dev/null 2>&1").c_str()); }

TEST(TravelTimeCache, UpdatesOnlyWhatChangedAndMatchesFresh) {
  Grid2 g;
  g.resolution = 0.1;
  g.width = 60;
  g.height = 40;
  std::vector<Occupancy> occ(g.size(), Occupancy::kUnknown);
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 30; ++x) occ[g.index({x, y})] = Occupancy::kFree;
  }
  TravelTimeCache cache(SpeedMap(g, occ));
  const SourceKey desk{SourceKind::kDesk, 1}, agent{SourceKind::kAgent, 0};
  FieldSources desk_src;
  for (int x = 5; x < 9; ++x) desk_src.cells.push_back({x, 5});
  cache.set_source(desk, desk_src);
  cache.set_source(agent, FieldSources{{{2.05, 2.05}}, {}});
  EXPECT_NEAR(cache.travel_time(agent, {2.55, 2.05}), 0.5, 1e-9);
  EXPECT_FALSE(std::isfinite(cache.travel_time(agent, {4.55, 2.05})));  // unknown beyond x = 3
  EXPECT_TRUE(std::isfinite(cache.travel_time(desk, {1.0, 1.0})));
  EXPECT_EQ(cache.stats().fresh_solves, 2u);
  // Reveal the right half.
  std::vector<SpeedMap::Change> reveal;
  for (int y = 0; y < 40; ++y) {
    for (int x = 30; x < 60; ++x) reveal.push_back({{x, y}, Occupancy::kFree});
  }
  cache.apply(reveal);
  const double t = cache.travel_time(agent, {4.55, 2.05});
  EXPECT_NEAR(t, 2.5, 1e-9);
  EXPECT_EQ(cache.stats().fresh_solves, 2u);  // updated, not re-solved
  EXPECT_EQ(cache.stats().incremental_updates, 1u);
  // Same sources: nothing to do; moved agent: solved afresh.
  cache.set_source(agent, FieldSources{{{2.05, 2.05}}, {}});
  EXPECT_NEAR(cache.travel_time(agent, {4.55, 2.05}), 2.5, 1e-9);
  cache.set_source(agent, FieldSources{{{3.05, 2.05}}, {}});
  EXPECT_NEAR(cache.travel_time(agent, {4.55, 2.05}), 1.5, 1e-9);
  EXPECT_EQ(cache.stats().fresh_solves, 3u);
  // The desk field, asked for later, catches up with the change and equals a fresh solve.
  const TravelTimeField fresh(cache.speeds(), desk_src);
  const TravelTimeField* f = cache.field(desk);
  ASSERT_NE(f, nullptr);
  const auto a = f->times(), b = fresh.times();
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::isfinite(a[i]), std::isfinite(b[i]));
    if (std::isfinite(a[i])) {
      ASSERT_NEAR(a[i], b[i], 1e-9);
    }
  }
  EXPECT_EQ(cache.field({SourceKind::kFrontier, 9}), nullptr);
}

// Reads a 2D float64 .npy as written by coseek (C order, little endian).
std::vector<double> read_npy(const fs::path& p, int* rows, int* cols) {
  std::ifstream in(p, std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(all.substr(0, 6), "\x93NUMPY");
  const std::size_t hlen = static_cast<unsigned char>(all[8]) |
                           (static_cast<std::size_t>(static_cast<unsigned char>(all[9])) << 8);
  const std::string header = all.substr(10, hlen);
  EXPECT_NE(header.find("'<f8'"), std::string::npos);
  std::sscanf(header.c_str() + header.find("(") + 1, "%d, %d", rows, cols);
  std::vector<double> v(static_cast<std::size_t>(*rows) * *cols);
  EXPECT_EQ(all.size(), 10 + hlen + v.size() * 8);
  std::memcpy(v.data(), all.data() + 10 + hlen, v.size() * 8);
  return v;
}

TEST(FmmCommand, TravelTimesOnARosMap) {
  const fs::path dir = scratch("cli");
  // 40 x 20 pixels at 0.05 m, origin (-1, 2): a wall (black) in column 20 except the top 5 rows,
  // unknown (grey 205) in the bottom-right corner, free (254) elsewhere.
  {
    std::ofstream pgm(dir / "map.pgm", std::ios::binary);
    pgm << "P5\n40 20\n255\n";
    for (int r = 0; r < 20; ++r) {
      for (int c = 0; c < 40; ++c) {
        unsigned char v = 254;
        if (c == 20 && r >= 5) v = 0;
        if (c >= 35 && r >= 15) v = 205;
        pgm.put(static_cast<char>(v));
      }
    }
    std::ofstream yaml(dir / "map.yaml");
    yaml << "image: map.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  }
  const std::string bin = COSEEK_BIN;
  // Source at the centre of the pixel in row 17 (from the top), column 2.
  const double sx = -1.0 + 2.5 * 0.05, sy = 2.0 + (20 - 17 - 0.5) * 0.05;
  const std::string src = std::to_string(sx) + "," + std::to_string(sy);
  ASSERT_EQ(
      run(bin + " fmm --map " + (dir / "map.yaml").string() + " --source " + src +
          " --speed 0.5 --out " + (dir / "t.npy").string() + " --png " + (dir / "t.png").string()),
      0);
  int rows = 0, cols = 0;
  const std::vector<double> t = read_npy(dir / "t.npy", &rows, &cols);
  ASSERT_EQ(rows, 20);
  ASSERT_EQ(cols, 40);
  EXPECT_TRUE(fs::file_size(dir / "t.png") > 100);
  auto at = [&](int r, int c) { return t[static_cast<std::size_t>(r) * cols + c]; };
  EXPECT_NEAR(at(17, 2), 0.0, 1e-9);
  EXPECT_NEAR(at(17, 12), 10 * 0.05 / 0.5, 1e-9);  // along the row: exact
  EXPECT_FALSE(std::isfinite(at(10, 20)));         // wall
  EXPECT_FALSE(std::isfinite(at(18, 37)));         // unknown is impassable
  // Behind the wall: around its top end, so longer than the straight line.
  const double behind = at(17, 25);
  ASSERT_TRUE(std::isfinite(behind));
  EXPECT_GT(behind, 2.0 * std::hypot(12 * 0.05, 12 * 0.05) / 0.5);
  // Bad input: exit code 2, no output written.
  EXPECT_EQ(WEXITSTATUS(run(bin + " fmm --map " + (dir / "missing.yaml").string() +
                            " --source 0,0 --out " + (dir / "bad.npy").string())),
            2);
  EXPECT_EQ(WEXITSTATUS(run(bin + " fmm --map " + (dir / "map.yaml").string() +
                            " --source 100,0 --out " + (dir / "bad.npy").string())),
            2);
  EXPECT_EQ(WEXITSTATUS(run(bin + " fmm --map " + (dir / "map.yaml").string() +
                            " --source 1,x --out " + (dir / "bad.npy").string())),
            2);
  EXPECT_FALSE(fs::exists(dir / "bad.npy"));
  // A picture that cannot be written (no such directory, or a directory) is exit 2 and leaves
  // no .npy either; so is a directory given as the .npy.
  for (const std::string outputs :
       {" --out " + (dir / "bad.npy").string() + " --png " + (dir / "missing" / "t.png").string(),
        " --out " + (dir / "bad.npy").string() + " --png " + dir.string(),
        " --out " + dir.string()}) {
    EXPECT_EQ(WEXITSTATUS(run(bin + " fmm --map " + (dir / "map.yaml").string() + " --source " +
                              src + outputs)),
              2)
        << outputs;
    EXPECT_FALSE(fs::exists(dir / "bad.npy")) << outputs;
  }
}

TEST(FmmCommand, AgreesWithScikitFmmOnTheBenchmarkGrids) {
  if (run("/usr/bin/python3 -c 'import skfmm'") != 0) {
    GTEST_SKIP() << "python3-scikit-fmm is not installed (Debian: apt install python3-scikit-fmm)";
  }
  const fs::path dir = scratch("skfmm");
  const std::string bin = COSEEK_BIN;
  ASSERT_EQ(run(bin + " --quiet bench fmm --repetitions 1 --dump " + dir.string()), 0);
  // Same reached cells, arrival times within one cell's travel time (the sources start half a
  // cell apart), on all three grids.
  const std::string script = R"PY(
import json, sys, numpy as np, skfmm
d = sys.argv[1]
info = json.load(open(d + '/grids.json'))
assert set(info) == {'empty', 'maze', 'random'}, info.keys()
for name, g in info.items():
    blocked = np.load(d + '/' + name + '_blocked.npy').astype(bool)
    ours = np.load(d + '/' + name + '_coseek.npy')
    phi = np.ones(blocked.shape); phi[g['source_row'], g['source_col']] = -1
    t = skfmm.travel_time(np.ma.MaskedArray(phi, blocked), np.ones(blocked.shape) * g['speed_mps'],
                          dx=g['resolution_m'], order=1)
    reached = ~np.ma.getmaskarray(t)
    assert np.array_equal(reached, np.isfinite(ours)), name + ': reached cells differ'
    diff = np.max(np.abs(ours[reached] - np.asarray(t)[reached]))
    cell = g['resolution_m'] / g['speed_mps']
    assert diff <= cell, '%s: max difference %g s > %g s' % (name, diff, cell)
    assert diff > 0.1 * cell, name + ': suspiciously identical'
print('ok')
)PY";
  {
    std::ofstream py(dir / "check.py");
    py << script;
  }
  EXPECT_EQ(
      std::system(("/usr/bin/python3 " + (dir / "check.py").string() + " " + dir.string()).c_str()),
      0);
}

}  // namespace
}  // namespace coseek::geometry
