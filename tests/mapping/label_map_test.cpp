#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "coseek/core/error.hpp"
#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/mapping/raster_scan.hpp"

namespace coseek::mapping {
namespace {

namespace fs = std::filesystem;
using geometry::Cell;
using geometry::Grid2;

fs::path scratch(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  fs::path dir = fs::path(root ? root : "/tmp/coseek_test_tmp") / "label_map" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A 6 m x 4 m room with a wall stub and a desk footprint; two scans from known poses.
struct Scenario {
  Grid2 grid;
  OccupancyGrid occupancy;
  FrontierMap frontiers;
  LabelMap labels;
};

Scenario make_scenario() {
  Grid2 g;
  g.origin_x = -0.5;
  g.origin_y = -0.5;
  g.resolution = 0.05;
  g.width = 140;
  g.height = 100;
  std::vector<std::uint8_t> blocked(g.size(), 0);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const bool wall = x == 5 || y == 5 || x == 125 || y == 85 || (x == 60 && y < 50);
      if (wall) blocked[g.index({x, y})] = 1;
    }
  }
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  Scenario s{g, OccupancyGrid(g, o), FrontierMap(), LabelMap(g)};
  RasterScanOptions so;
  so.range_max_m = 3.0;
  for (const geometry::Pose2& p :
       {geometry::Pose2{1.0, 1.0, 0.7}, geometry::Pose2{2.0, 3.0, 0.0}}) {
    (void)s.occupancy.integrate(cast_scan(g, blocked, p, so));
    s.frontiers.update(s.occupancy);
  }
  s.labels.update_occupancy(s.occupancy);
  s.labels.set_frontiers(s.frontiers.frontiers());
  for (int y = 30; y < 44; ++y) {
    for (int x = 20; x < 44; ++x) s.labels.set_desk_id({x, y}, 3);
  }
  s.labels.mark_disc({0.9, 1.1}, 0.4, kSeenByRobot);
  s.labels.mark_disc({2.3, 2.6}, 0.5, kSearchedByPerson);
  s.labels.mark_disc({2.0, 1.0}, 0.3, kPredictedForPerson);
  s.labels.mark_path({{1.0, 1.0}, {2.0, 3.0}}, kRobotPath);
  s.labels.mark_path({{0.2, 3.5}, {2.5, 3.6}, {2.6, 1.6}}, kPersonPath);
  return s;
}

TEST(LabelMap, LayersFollowTheOccupancyGridAndFrontiers) {
  const Scenario s = make_scenario();
  ASSERT_FALSE(s.frontiers.frontiers().empty());
  for (std::size_t i = 0; i < s.grid.size(); ++i) {
    const Cell c = s.grid.cell_at(i);
    ASSERT_EQ(s.labels.state(c), s.occupancy.state(c));
    ASSERT_EQ(s.labels.frontier_id(c), s.frontiers.frontier_id_at(c));
  }
  // The robot path covers both end cells and is 4-connected: at least |dx| + |dy| + 1 cells.
  EXPECT_GE(s.labels.count(kRobotPath), 20u + 40u + 1u);
  EXPECT_TRUE(s.labels.coverage(s.grid.cell_of({1.0, 1.0})) & kRobotPath);
  EXPECT_TRUE(s.labels.coverage(s.grid.cell_of({2.0, 3.0})) & kRobotPath);
  // Disc: cells whose centre lies within the radius.
  std::size_t want = 0;
  for (std::size_t i = 0; i < s.grid.size(); ++i) {
    if ((s.grid.center_of(s.grid.cell_at(i)) - Eigen::Vector2d(0.9, 1.1)).norm() <= 0.4) ++want;
  }
  EXPECT_EQ(s.labels.count(kSeenByRobot), want);
}

TEST(LabelMap, GrowingGridKeepsLayersAligned) {
  OccupancyGridOptions o;
  o.grow_margin_m = 0.5;
  OccupancyGrid occ(o);
  LaserScan scan;
  scan.world_T_laser = {0.01, 0.02, 0.0};
  scan.angle_min_rad = -0.5;
  scan.angle_increment_rad = 0.01;
  scan.ranges_m.assign(101, 1.5f);
  (void)occ.integrate(scan);
  LabelMap labels;
  labels.update_occupancy(occ);
  const Cell c = occ.grid().cell_of({0.5, 0.1});
  labels.set_desk_id(c, 7);
  labels.add_coverage(c, kSeenByRobot);
  scan.world_T_laser = {-3.0, -3.0, 3.0};
  ASSERT_TRUE(occ.integrate(scan).grew);
  labels.update_occupancy(occ);
  const Cell moved = occ.grid().cell_of({0.5, 0.1});
  EXPECT_NE(moved, c);
  EXPECT_EQ(labels.desk_id(moved), 7);
  EXPECT_EQ(labels.coverage(moved), kSeenByRobot);
  EXPECT_EQ(labels.count(kSeenByRobot), 1u);
}

TEST(LabelMap, PictureHasCellColoursWithYUpAndALegend) {
  const Scenario s = make_scenario();
  LabelMapRenderOptions ro;
  ro.pixels_per_cell = 4;
  const RgbImage img = render_label_map(s.labels, ro);
  const int k = 4;
  EXPECT_EQ(img.width, s.grid.width * k + 250);
  EXPECT_GE(img.height, s.grid.height * k);
  const LabelMapColors col;
  // Pixel at the centre of cell c (y up: row from the top).
  auto pixel = [&](const Cell& c) {
    return img.at(c.x * k + k / 2, (s.grid.height - 1 - c.y) * k + k / 2);
  };
  int checked_free = 0, checked_occ = 0, checked_unknown = 0, checked_frontier = 0;
  for (std::size_t i = 0; i < s.grid.size(); ++i) {
    const Cell c = s.grid.cell_at(i);
    const std::uint8_t cover = s.labels.coverage(c);
    if (s.labels.desk_id(c) != 0) {
      if (cover == 0 && s.labels.frontier_id(c) == 0) continue;  // desk labels may cover it
      continue;
    }
    if (cover & kPersonPath) {
      ASSERT_EQ(pixel(c), col.person_path);
    } else if (cover & kRobotPath) {
      ASSERT_EQ(pixel(c), col.robot_path);
    } else if (s.labels.frontier_id(c) > 0) {
      ASSERT_EQ(pixel(c), col.frontier);
      ++checked_frontier;
    } else if (cover == 0) {
      const CellState st = s.labels.state(c);
      const Rgb8 want = st == CellState::kFree       ? col.free
                        : st == CellState::kOccupied ? col.occupied
                                                     : col.unknown;
      ASSERT_EQ(pixel(c), want) << c.x << "," << c.y;
      checked_free += st == CellState::kFree;
      checked_occ += st == CellState::kOccupied;
      checked_unknown += st == CellState::kUnknown;
    } else if (cover == kSeenByRobot) {
      const Rgb8 p = pixel(c);
      // A tint: neither the base colour nor the overlay colour itself.
      EXPECT_FALSE(p == col.free);
      EXPECT_FALSE(p == col.seen_by_robot);
    }
  }
  EXPECT_GT(checked_free, 100);
  EXPECT_GT(checked_occ, 50);
  EXPECT_GT(checked_unknown, 100);
  EXPECT_GT(checked_frontier, 5);
  // A desk cell away from its label text has the desk colour.
  ASSERT_EQ(s.labels.coverage({43, 43}), 0);
  EXPECT_EQ(pixel({43, 43}), desk_color(3));

  const fs::path dir = scratch("png");
  write_label_map_png(dir / "labels.png", s.labels, ro);
  // PNG signature and the IHDR size.
  std::ifstream in(dir / "labels.png", std::ios::binary);
  std::string head(24, '\0');
  in.read(head.data(), 24);
  ASSERT_EQ(head.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  auto be32 = [&](int at) {
    return (static_cast<unsigned char>(head[at]) << 24) |
           (static_cast<unsigned char>(head[at + 1]) << 16) |
           (static_cast<unsigned char>(head[at + 2]) << 8) |
           static_cast<unsigned char>(head[at + 3]);
  };
  EXPECT_EQ(be32(16), img.width);
  EXPECT_EQ(be32(20), img.height);
}

TEST(LabelMap, FrontierAndCoverageJsonRoundTrip) {
  const Scenario s = make_scenario();
  const fs::path dir = scratch("json");
  write_frontiers_json(dir / "frontiers.json", s.grid, s.frontiers.frontiers());
  const FrontiersFile f = read_frontiers_json(dir / "frontiers.json");
  EXPECT_EQ(f.grid, s.grid);
  ASSERT_EQ(f.frontiers.size(), s.frontiers.frontiers().size());
  for (std::size_t k = 0; k < f.frontiers.size(); ++k) {
    const Frontier& a = f.frontiers[k];
    const Frontier& b = s.frontiers.frontiers()[k];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.cells, b.cells);
    EXPECT_EQ(a.bbox, b.bbox);
    EXPECT_NEAR((a.centroid_world - b.centroid_world).norm(), 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(a.length_m, b.length_m);
  }
  write_coverage_json(dir / "coverage.json", s.labels);
  LabelMap other(s.grid);
  read_coverage_json(dir / "coverage.json", other);
  EXPECT_EQ(other.coverage_layer(), s.labels.coverage_layer());
  // Another grid: refused, naming the file.
  LabelMap small(Grid2{0.0, 0.0, 0.05, 10, 10});
  try {
    read_coverage_json(dir / "coverage.json", small);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("coverage.json"), std::string::npos);
  }
}

TEST(LabelMap, BadJsonFilesGiveClearErrors) {
  const fs::path dir = scratch("badjson");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  auto message = [](const fs::path& p) {
    try {
      (void)read_frontiers_json(p);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string m = message(write("a.json", "{not json"));
  EXPECT_NE(m.find("a.json"), std::string::npos) << m;
  EXPECT_NE(m.find("not valid JSON"), std::string::npos) << m;
  m = message(write("b.json", R"({"format": "coseek-coverage", "version": 1})"));
  EXPECT_NE(m.find("not a coseek-frontiers file"), std::string::npos) << m;
  m = message(write("c.json", R"({"format": "coseek-frontiers", "version": 1,
      "grid": {"origin": [0, 0], "resolution": 0.05, "width": 4, "height": 4},
      "frontiers": [{"id": 1, "cells": [[1, 1], [9, 1]]}]})"));
  EXPECT_NE(m.find("outside the grid"), std::string::npos) << m;
  m = message(write("d.json", R"({"format": "coseek-frontiers", "version": 1,
      "grid": {"origin": [0, 0], "resolution": "fine", "width": 4, "height": 4},
      "frontiers": []})"));
  EXPECT_NE(m.find("\"grid\""), std::string::npos) << m;
}

}  // namespace
}  // namespace coseek::mapping
