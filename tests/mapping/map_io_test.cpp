#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/mapping/map_io.hpp"

namespace coseek::mapping {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  fs::path dir = fs::path(root ? root : "/tmp/coseek_test_tmp") / "map_io" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

// A random map with all three classes and probabilities drawn per class.
MapFile random_map(std::uint64_t seed, const MapFileOptions& options) {
  coseek::Rng rng(coseek::derive_seed(seed, "map-io-test"));
  geometry::Grid2 grid;
  grid.origin_x = -3.25;
  grid.origin_y = 1.5;
  grid.resolution = 0.05;
  grid.width = 37;
  grid.height = 23;
  std::vector<CellState> states(grid.size());
  std::vector<float> occ(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const double u = coseek::uniform01(rng);
    const double v = coseek::uniform01(rng);
    if (u < 0.4) {
      states[i] = CellState::kFree;
      occ[i] = static_cast<float>(v * options.free_thresh * 0.9);
    } else if (u < 0.7) {
      states[i] = CellState::kOccupied;
      occ[i] = static_cast<float>(options.occupied_thresh + 0.01 +
                                  v * (1.0 - options.occupied_thresh - 0.01));
    } else {
      states[i] = CellState::kUnknown;
      occ[i] = 0.5f;
    }
  }
  return make_map_file(grid, states, occ, options);
}

TEST(MapIo, RoundTripKeepsClassesAndGeometryForAllModesAndNegate) {
  int k = 0;
  for (MapMode mode : {MapMode::kTrinary, MapMode::kScale, MapMode::kRaw}) {
    for (bool negate : {false, true}) {
      MapFileOptions o;
      o.mode = mode;
      o.negate = negate;
      const MapFile m = random_map(static_cast<std::uint64_t>(k), o);
      const fs::path dir = scratch("roundtrip" + std::to_string(k++));
      write_map(dir / "m.yaml", m);
      ASSERT_TRUE(fs::exists(dir / "m.pgm"));
      const MapFile r = read_map(dir / "m.yaml");
      EXPECT_EQ(r.grid, m.grid);
      EXPECT_EQ(r.options.negate, negate);
      EXPECT_EQ(r.options.mode, mode);
      EXPECT_DOUBLE_EQ(r.options.occupied_thresh, 0.65);
      EXPECT_DOUBLE_EQ(r.options.free_thresh, 0.196);
      ASSERT_EQ(r.states.size(), m.states.size());
      for (std::size_t i = 0; i < m.states.size(); ++i) {
        ASSERT_EQ(r.states[i], m.states[i]) << "cell " << i;
        if (mode != MapMode::kTrinary && m.states[i] != CellState::kUnknown) {
          // 8-bit quantisation: half a grey level (or half a percent in raw mode).
          EXPECT_NEAR(r.occupancy[i], m.occupancy[i], mode == MapMode::kRaw ? 0.0051 : 0.0021);
        }
      }
    }
  }
}

TEST(MapIo, RowZeroOfThePgmIsTheTopOfTheMap) {
  MapFile m = random_map(7, {});
  std::fill(m.states.begin(), m.states.end(), CellState::kFree);
  m.states[m.grid.index({2, m.grid.height - 1})] = CellState::kOccupied;  // top row, x = 2
  const fs::path dir = scratch("flip");
  write_map(dir / "m.yaml", m);
  const PgmImage img = read_pgm(dir / "m.pgm");
  EXPECT_EQ(img.pixels[2], 0);    // row 0, column 2: occupied (black)
  EXPECT_EQ(img.pixels[3], 254);  // free (white)
  EXPECT_EQ(img.pixels[static_cast<std::size_t>(img.width) * (img.height - 1) + 2], 254);
}

TEST(MapIo, ReadsRosStyleFilesWithThresholdsAndAsciiPgm) {
  const fs::path dir = scratch("ros");
  // 3x2, ASCII, maxval 255; a comment in the header.
  write_text(dir / "img.pgm", "P2\n# made by hand\n3 2\n255\n0 100 205\n254 160 90\n");
  write_text(dir / "map.yaml",
             "image: img.pgm\nresolution: 0.1\norigin: [1.0, -2.0, 0.0]\nnegate: 0\n"
             "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  const MapFile m = read_map(dir / "map.yaml");
  ASSERT_EQ(m.grid.width, 3);
  ASSERT_EQ(m.grid.height, 2);
  EXPECT_DOUBLE_EQ(m.grid.origin_x, 1.0);
  EXPECT_DOUBLE_EQ(m.grid.origin_y, -2.0);
  // Expected classes computed from occ = (255 - p) / 255 against the thresholds.
  auto expect_class = [&](int ix, int iy, int p) {
    const double occ = (255 - p) / 255.0;
    const CellState want =
        occ > 0.65 ? CellState::kOccupied : (occ < 0.196 ? CellState::kFree : CellState::kUnknown);
    EXPECT_EQ(m.state({ix, iy}), want) << "pixel " << p;
    EXPECT_NEAR(m.occupancy[m.grid.index({ix, iy})], occ, 1e-6);
  };
  // Top PGM row is iy = 1.
  expect_class(0, 1, 0);
  expect_class(1, 1, 100);
  expect_class(2, 1, 205);
  expect_class(0, 0, 254);
  expect_class(1, 0, 160);
  expect_class(2, 0, 90);
  // Custom thresholds change the classes of the same pixels.
  write_text(dir / "map2.yaml",
             "image: img.pgm\nresolution: 0.1\norigin: [1.0, -2.0, 0.0]\nnegate: 1\n"
             "occupied_thresh: 0.5\nfree_thresh: 0.3\n");
  const MapFile n = read_map(dir / "map2.yaml");
  EXPECT_EQ(n.state({0, 1}), CellState::kFree);      // occ = 0
  EXPECT_EQ(n.state({2, 1}), CellState::kOccupied);  // occ = 205/255 = 0.80
  EXPECT_EQ(n.state({1, 1}), CellState::kUnknown);   // occ = 100/255 = 0.39
  EXPECT_EQ(n.state({2, 0}), CellState::kUnknown);   // occ = 90/255 = 0.35
}

std::string error_of(const fs::path& yaml) {
  try {
    (void)read_map(yaml);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MapIo, WrongPgmHeaderNamesTheFile) {
  const fs::path dir = scratch("badheader");
  write_text(dir / "m.pgm", "P6\n3 2\n255\n......");
  write_text(dir / "m.yaml", "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n");
  const std::string msg = error_of(dir / "m.yaml");
  EXPECT_NE(msg.find((dir / "m.pgm").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a PGM"), std::string::npos) << msg;
  write_text(dir / "m.pgm", "P5\n3 x\n255\n......");
  const std::string msg2 = error_of(dir / "m.yaml");
  EXPECT_NE(msg2.find("height"), std::string::npos) << msg2;
}

TEST(MapIo, TruncatedPgmIsReported) {
  const fs::path dir = scratch("truncated");
  write_text(dir / "m.pgm", std::string("P5\n4 3\n255\n") + std::string(7, '\xfe'));
  write_text(dir / "m.yaml", "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n");
  const std::string msg = error_of(dir / "m.yaml");
  EXPECT_NE(msg.find((dir / "m.pgm").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 12"), std::string::npos) << msg;
  write_text(dir / "m.pgm", "P2\n2 2\n255\n1 2 3\n");
  EXPECT_NE(error_of(dir / "m.yaml").find("truncated"), std::string::npos);
}

TEST(MapIo, YamlMissingResolutionNamesFileAndLine) {
  const fs::path dir = scratch("noresolution");
  write_text(dir / "m.pgm", std::string("P5\n1 1\n255\n") + '\xfe');
  write_text(dir / "m.yaml", "image: m.pgm\norigin: [0, 0, 0]\n");
  const std::string msg = error_of(dir / "m.yaml");
  EXPECT_EQ(msg.rfind((dir / "m.yaml").string() + ":1: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("missing key 'resolution'"), std::string::npos) << msg;
}

TEST(MapIo, YamlBadTypeNamesFileAndLine) {
  const fs::path dir = scratch("badtype");
  write_text(dir / "m.pgm", std::string("P5\n1 1\n255\n") + '\xfe');
  write_text(dir / "m.yaml", "image: m.pgm\norigin: [0, 0, 0]\nresolution: fine\n");
  std::string msg = error_of(dir / "m.yaml");
  EXPECT_EQ(msg.rfind((dir / "m.yaml").string() + ":3: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("'resolution' must be a number"), std::string::npos) << msg;
  write_text(dir / "m.yaml", "image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n");
  msg = error_of(dir / "m.yaml");
  EXPECT_EQ(msg.rfind((dir / "m.yaml").string() + ":3: ", 0), 0u) << msg;
  write_text(dir / "m.yaml", "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\n");
  msg = error_of(dir / "m.yaml");
  EXPECT_EQ(msg.rfind((dir / "m.yaml").string() + ":4: ", 0), 0u) << msg;
  write_text(dir / "m.yaml", "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 2\n");
  msg = error_of(dir / "m.yaml");
  EXPECT_NE(msg.find("'negate' must be 0 or 1"), std::string::npos) << msg;
}

// What a file claims is checked against what it holds before anything is allocated: a header of
// 100000 x 100000 pixels over a few bytes is a truncated image, not 10 GB of memory.
TEST(MapIo, ClaimsBeyondTheFileAndNonFiniteNumbersAreBadInput) {
  const fs::path dir = scratch("claims");
  const std::string yaml = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  for (const std::string pgm : {std::string("P5\n100000 100000\n255\n") + '\xfe',
                                std::string("P2\n100000 100000\n255\n0 0 0\n")}) {
    write_text(dir / "m.pgm", pgm);
    write_text(dir / "m.yaml", yaml);
    const std::string msg = error_of(dir / "m.yaml");
    EXPECT_NE(msg.find((dir / "m.pgm").string() + ": truncated PGM"), std::string::npos) << msg;
    EXPECT_NE(msg.find("100000x100000"), std::string::npos) << msg;
  }
  write_text(dir / "m.yaml", "image: .\nresolution: 0.05\norigin: [0, 0, 0]\n");
  std::string msg = error_of(dir / "m.yaml");
  EXPECT_NE(msg.find("is a directory, not a map image"), std::string::npos) << msg;
  write_text(dir / "m.pgm", std::string("P5\n1 1\n255\n") + '\xfe');
  write_text(dir / "m.yaml", "image: m.pgm\nresolution: 0.05\norigin: [.nan, 0, 0]\n");
  msg = error_of(dir / "m.yaml");
  EXPECT_EQ(msg.rfind((dir / "m.yaml").string() + ":3: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("'origin x' must be finite, got .nan"), std::string::npos) << msg;
}

TEST(MapIo, MissingImageAndFailedWriteLeaveNoHalfFiles) {
  const fs::path dir = scratch("missing");
  write_text(dir / "m.yaml", "image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n");
  const std::string msg = error_of(dir / "m.yaml");
  EXPECT_NE(msg.find((dir / "nothere.pgm").string()), std::string::npos) << msg;
  // Thresholds leaving no pixel for unknown cells: nothing is written.
  MapFileOptions o;
  o.mode = MapMode::kTrinary;
  MapFile m = random_map(3, o);
  m.options.free_thresh = 0.5;
  m.options.occupied_thresh = 0.5;
  EXPECT_THROW(write_map(dir / "out.yaml", m), Error);
  EXPECT_FALSE(fs::exists(dir / "out.yaml"));
  EXPECT_FALSE(fs::exists(dir / "out.pgm"));
}

}  // namespace
}  // namespace coseek::mapping
