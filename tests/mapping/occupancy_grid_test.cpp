#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/mapping/ray_traversal.hpp"

namespace coseek::mapping {
namespace {

using geometry::Cell;
using geometry::Grid2;
using CellSet = std::set<std::pair<int, int>>;

// Length of the part of segment a-b inside the cell (Liang-Barsky clipping), in metres.
double length_in_cell(const Grid2& g, const Cell& c, const Eigen::Vector2d& a,
                      const Eigen::Vector2d& b) {
  const double x0 = g.origin_x + c.x * g.resolution, x1 = x0 + g.resolution;
  const double y0 = g.origin_y + c.y * g.resolution, y1 = y0 + g.resolution;
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - x0, x1 - a.x(), a.y() - y0, y1 - a.y()};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return 0.0;
    } else {
      const double t = q[k] / p[k];
      if (p[k] < 0.0) {
        t0 = std::max(t0, t);
      } else {
        t1 = std::min(t1, t);
      }
    }
  }
  return t1 > t0 ? (t1 - t0) * d.norm() : 0.0;
}

// Cells the segment passes through with positive length, by checking every cell of its box.
CellSet cells_crossed(const Grid2& g, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  CellSet out;
  const Cell ca = g.cell_of(a.cwiseMin(b)), cb = g.cell_of(a.cwiseMax(b));
  for (int y = ca.y - 1; y <= cb.y + 1; ++y) {
    for (int x = ca.x - 1; x <= cb.x + 1; ++x) {
      if (length_in_cell(g, {x, y}, a, b) > 1e-9) out.insert({x, y});
    }
  }
  return out;
}

Grid2 test_grid() {
  Grid2 g;
  g.origin_x = -5.0;
  g.origin_y = -5.0;
  g.resolution = 0.05;
  g.width = 200;
  g.height = 200;
  return g;
}

TEST(RayTraversal, VisitsExactlyTheCellsTheSegmentCrosses) {
  const Grid2 g = test_grid();
  coseek::Rng rng(coseek::derive_seed(1, "ray-traversal"));
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector2d a(-4.0 + 8.0 * coseek::uniform01(rng),
                            -4.0 + 8.0 * coseek::uniform01(rng));
    const Eigen::Vector2d b(-4.0 + 8.0 * coseek::uniform01(rng),
                            -4.0 + 8.0 * coseek::uniform01(rng));
    std::vector<Cell> visited;
    traverse_ray(g, a, b, [&](const Cell& c) {
      visited.push_back(c);
      return true;
    });
    ASSERT_FALSE(visited.empty());
    EXPECT_EQ(visited.front(), g.cell_of(a));
    EXPECT_EQ(visited.back(), g.cell_of(b));
    for (std::size_t i = 1; i < visited.size(); ++i) {
      EXPECT_EQ(
          std::abs(visited[i].x - visited[i - 1].x) + std::abs(visited[i].y - visited[i - 1].y), 1);
    }
    CellSet got;
    for (const Cell& c : visited) got.insert({c.x, c.y});
    EXPECT_EQ(got.size(), visited.size()) << "a cell visited twice";
    EXPECT_EQ(got, cells_crossed(g, a, b)) << "segment " << k;
  }
}

TEST(RayTraversal, GridLinesAndCornersAreDeterministic) {
  const Grid2 g = test_grid();
  // Along the horizontal grid line y = 0 (a cell boundary): stays in the row above it.
  std::vector<Cell> v;
  traverse_ray(g, {0.012, 0.0}, {0.51, 0.0}, [&](const Cell& c) {
    v.push_back(c);
    return true;
  });
  ASSERT_EQ(v.size(), 11u);
  for (std::size_t i = 0; i < v.size(); ++i)
    EXPECT_EQ(v[i], (Cell{100 + static_cast<int>(i), 100}));
  // Leftwards along the vertical line x = 0: the column to the right of it.
  v.clear();
  traverse_ray(g, {0.0, 0.26}, {0.0, 0.01}, [&](const Cell& c) {
    v.push_back(c);
    return true;
  });
  ASSERT_EQ(v.size(), 6u);
  for (std::size_t i = 0; i < v.size(); ++i)
    EXPECT_EQ(v[i], (Cell{100, 105 - static_cast<int>(i)}));
  // Exactly through corners on the diagonal, starting on a corner: x steps first.
  v.clear();
  traverse_ray(g, {0.0, 0.0}, {0.125, 0.125}, [&](const Cell& c) {
    v.push_back(c);
    return true;
  });
  const std::vector<Cell> want{{100, 100}, {101, 100}, {101, 101}, {102, 101}, {102, 102}};
  EXPECT_EQ(v, want);
}

// A scan of a straight wall at x = wall_x from a known pose.
LaserScan wall_scan(const geometry::Pose2& pose, double wall_x, int beams) {
  LaserScan s;
  s.world_T_laser = pose;
  s.angle_min_rad = -1.0;
  s.angle_increment_rad = 2.0 / (beams - 1);
  s.range_max_m = 20.0;
  for (int i = 0; i < beams; ++i) {
    const double bearing = pose.yaw + s.bearing(static_cast<std::size_t>(i));
    s.ranges_m.push_back(static_cast<float>((wall_x - pose.x) / std::cos(bearing)));
  }
  return s;
}

TEST(OccupancyGrid, WallScanMarksWallCellsOccupiedAndRayCellsFree) {
  const Grid2 g = test_grid();
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  OccupancyGrid grid(g, o);
  const geometry::Pose2 pose{-1.013, 0.271, 0.05};
  const double wall_x = 1.5 + 0.0237;  // inside a cell column, away from its boundaries
  const LaserScan scan = wall_scan(pose, wall_x, 361);
  const ScanUpdate u = grid.integrate(scan);
  EXPECT_EQ(u.beams_used, 361);
  // Expected, computed independently: endpoints' cells are occupied; every other cell a beam
  // segment crosses is free.
  CellSet occupied, free;
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double b = pose.yaw + scan.bearing(i);
    const Eigen::Vector2d end = pose.position() + static_cast<double>(scan.ranges_m[i]) *
                                                      Eigen::Vector2d(std::cos(b), std::sin(b));
    const Cell c = g.cell_of(end);
    occupied.insert({c.x, c.y});
    for (const auto& cell : cells_crossed(g, pose.position(), end)) free.insert(cell);
  }
  for (const auto& c : occupied) free.erase(c);
  const int wall_col = g.cell_of({wall_x, 0.0}).x;
  for (const auto& c : occupied) EXPECT_EQ(c.first, wall_col);
  CellBox box;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const CellState s = grid.state(Cell{x, y});
      const bool want_occ = occupied.count({x, y}) > 0;
      const bool want_free = free.count({x, y}) > 0;
      ASSERT_EQ(s == CellState::kOccupied, want_occ) << x << "," << y;
      ASSERT_EQ(s == CellState::kFree, want_free) << x << "," << y;
      if (want_occ || want_free) box.add(Cell{x, y});
    }
  }
  EXPECT_EQ(u.changed, box);
  EXPECT_EQ(grid.changed_cells().size(), occupied.size() + free.size());
  // The log-odds of one update: logit(0.7) and logit(0.4).
  const Cell any_occ{occupied.begin()->first, occupied.begin()->second};
  EXPECT_NEAR(grid.probability(any_occ), 0.7, 1e-6);
  const Cell any_free{free.begin()->first, free.begin()->second};
  EXPECT_NEAR(grid.probability(any_free), 0.4, 1e-6);
}

TEST(OccupancyGrid, RepeatedScansClampAndMissesCanFlipOccupied) {
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  OccupancyGrid grid(test_grid(), o);
  const geometry::Pose2 pose{0.013, 0.021, 0.0};
  const LaserScan scan = wall_scan(pose, 2.0237, 101);
  for (int k = 0; k < 30; ++k) (void)grid.integrate(scan);
  const Cell wall = grid.grid().cell_of({2.0237, 0.021});
  const Cell ray = grid.grid().cell_of({1.0, 0.021});
  EXPECT_NEAR(grid.probability(wall), 0.97, 1e-5);
  EXPECT_NEAR(grid.probability(ray), 0.12, 1e-5);
  // The wall removed: beams without return clear the former wall cells (0.97 -> free needs
  // ceil((logit 0.97 - 0) / -logit 0.4) + ... misses; simulate until flipped and count).
  LaserScan open = scan;
  std::fill(open.ranges_m.begin(), open.ranges_m.end(), LaserScan::no_return());
  int scans = 0;
  double l = std::log(0.97 / 0.03);
  while (l >= 0.0) {
    l = std::max(l + std::log(0.4 / 0.6), std::log(0.12 / 0.88));
    ++scans;
  }
  for (int k = 0; k < scans - 1; ++k) (void)grid.integrate(open);
  EXPECT_EQ(grid.state(wall), CellState::kOccupied);
  const ScanUpdate u = grid.integrate(open);
  EXPECT_EQ(grid.state(wall), CellState::kFree);
  EXPECT_TRUE(u.changed.contains(wall));
}

// Cells at the lower clamp take misses without other access; set_state, hits and long runs of
// scans (per-scan bookkeeping reset after each) must keep that consistent with the plain model.
TEST(OccupancyGrid, LowerClampCellsStayExactAcrossSetStateHitsAndCounterWrap) {
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  OccupancyGrid grid(test_grid(), o);
  const float hit = static_cast<float>(std::log(0.7 / 0.3));
  const float miss = static_cast<float>(std::log(0.4 / 0.6));
  const float lo = static_cast<float>(std::log(0.12 / 0.88));
  const float hi = static_cast<float>(std::log(0.97 / 0.03));
  const geometry::Pose2 pose{0.013, 0.021, 0.0};
  const LaserScan scan = wall_scan(pose, 2.0237, 101);
  const Cell ray = grid.grid().cell_of({1.0, 0.021});
  const Cell ray2 = grid.grid().cell_of({1.5, 0.021});
  const Cell ray3 = grid.grid().cell_of({0.5, 0.021});
  for (int k = 0; k < 300; ++k) (void)grid.integrate(scan);  // more than two counter wraps
  EXPECT_EQ(grid.log_odds(ray), lo);
  grid.set_state(ray, CellState::kOccupied);
  grid.set_state(ray3, CellState::kUnknown);
  (void)grid.integrate(scan);
  EXPECT_EQ(grid.log_odds(ray), hi + miss);  // one miss after set_state, not skipped
  EXPECT_EQ(grid.log_odds(ray3), miss);      // a first update again
  EXPECT_EQ(grid.state(ray3), CellState::kFree);
  // A return inside a cell at the lower clamp lifts it; the next scans lower it again.
  LaserScan short_scan = scan;
  for (std::size_t i = 0; i < short_scan.ranges_m.size(); ++i) {
    const double c = std::cos(short_scan.bearing(i));
    short_scan.ranges_m[i] = static_cast<float>((1.5 + 0.0237 - pose.x) / c);
  }
  EXPECT_EQ(grid.log_odds(ray2), lo);
  (void)grid.integrate(short_scan);
  EXPECT_EQ(grid.log_odds(ray2), lo + hit);
  EXPECT_EQ(grid.state(ray2), CellState::kFree);  // -1.99 + 0.85 < 0
  for (int k = 0; k < 130; ++k) (void)grid.integrate(scan);
  EXPECT_EQ(grid.log_odds(ray2), lo);
  EXPECT_EQ(grid.log_odds(ray), lo);
  grid.set_state(ray, CellState::kFree);
  (void)grid.integrate(short_scan);
  EXPECT_EQ(grid.log_odds(ray), lo);  // still a miss: the short return lies beyond it
}

TEST(OccupancyGrid, NoReturnBeamsClearToMaxRangeOnlyAndNanIsIgnored) {
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  OccupancyGrid grid(test_grid(), o);
  LaserScan s;
  s.world_T_laser = {0.0123, 0.0311, 0.0};
  s.angle_min_rad = 0.3;
  s.angle_increment_rad = 0.5;
  s.range_max_m = 2.0;
  s.ranges_m = {LaserScan::no_return(), std::numeric_limits<float>::quiet_NaN(), 0.01f, 25.0f};
  const ScanUpdate u = grid.integrate(s);
  EXPECT_EQ(u.beams_used, 2);
  EXPECT_EQ(u.beams_ignored, 2);
  CellSet free;
  for (std::size_t i : {std::size_t{0}, std::size_t{3}}) {
    const double b = s.bearing(i);
    const Eigen::Vector2d end =
        s.world_T_laser.position() + 2.0 * Eigen::Vector2d(std::cos(b), std::sin(b));
    for (const auto& c : cells_crossed(grid.grid(), s.world_T_laser.position(), end))
      free.insert(c);
    const Cell e = grid.grid().cell_of(end);
    free.erase({e.x, e.y});  // the cell at range_max itself is not cleared
  }
  for (int y = 0; y < grid.grid().height; ++y) {
    for (int x = 0; x < grid.grid().width; ++x) {
      const CellState st = grid.state(Cell{x, y});
      ASSERT_NE(st, CellState::kOccupied);
      ASSERT_EQ(st == CellState::kFree, free.count({x, y}) > 0) << x << "," << y;
    }
  }
}

TEST(OccupancyGrid, GrowsOnDemandKeepingContentsAligned) {
  OccupancyGridOptions o;
  o.grow_margin_m = 1.0;
  OccupancyGrid grid(o);
  const geometry::Pose2 p1{0.013, 0.021, 0.0};
  (void)grid.integrate(wall_scan(p1, 2.0237, 101));
  const Grid2 g1 = grid.grid();
  EXPECT_GE(g1.max_corner().x(), 2.0237 + 1.0 - 1e-9);
  const std::vector<std::uint8_t> before = grid.states();
  // A scan far away to the lower left forces growth on two sides.
  const geometry::Pose2 p2{-8.013, -6.021, 3.0};
  const ScanUpdate u = grid.integrate(wall_scan(p2, -12.0237, 51));
  EXPECT_TRUE(u.grew);
  const Grid2& g2 = grid.grid();
  const double dx = (g1.origin_x - g2.origin_x) / g2.resolution;
  const double dy = (g1.origin_y - g2.origin_y) / g2.resolution;
  EXPECT_NEAR(dx, std::round(dx), 1e-9);
  EXPECT_NEAR(dy, std::round(dy), 1e-9);
  const int ox = static_cast<int>(std::lround(dx)), oy = static_cast<int>(std::lround(dy));
  for (int y = 0; y < g1.height; ++y) {
    for (int x = 0; x < g1.width; ++x) {
      const auto old = static_cast<CellState>(before[g1.index({x, y})]);
      const Eigen::Vector2d c = g1.center_of({x, y});
      if (c.x() < -3.0) continue;  // the second scan may reach here
      ASSERT_EQ(grid.state(Cell{x + ox, y + oy}), old);
    }
  }
}

// Hit and miss cells of one scan by a whole traverse_ray per beam (the plain sensor model), and
// the number of cells those traversals visit before their end cells.
struct ReferenceSets {
  std::set<std::size_t> hits, misses;
  std::size_t visits = 0;
};

ReferenceSets reference_sets(const Grid2& g, const LaserScan& scan) {
  ReferenceSets out;
  const Eigen::Vector2d origin = scan.world_T_laser.position();
  const double cy = std::cos(scan.world_T_laser.yaw), sy = std::sin(scan.world_T_laser.yaw);
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const float r = scan.ranges_m[i];
    if (std::isnan(r) || r < scan.range_min_m) continue;
    const bool ret = r <= scan.range_max_m;
    const double range = ret ? r : scan.range_max_m;
    const double c = std::cos(scan.bearing(i)), s = std::sin(scan.bearing(i));
    const Eigen::Vector2d end(origin.x() + range * (cy * c - sy * s),
                              origin.y() + range * (sy * c + cy * s));
    const Cell e = g.cell_of(end);
    if (ret && g.contains(e)) out.hits.insert(g.index(e));
    traverse_ray(g, origin, end, [&](const Cell& cell) {
      if (cell == e) return false;
      ++out.visits;
      if (g.contains(cell)) out.misses.insert(g.index(cell));
      return true;
    });
  }
  return out;
}

// The plain sensor model per cell in the grid's float arithmetic (OctoMap's defaults): a scan's
// hits first, then misses of the cells no hit took, each cell once per scan.
struct PlainModel {
  explicit PlainModel(const Grid2& grid)
      : l(grid.size(), 0.f), s(grid.size(), CellState::kUnknown) {}
  const float hit = static_cast<float>(std::log(0.7 / 0.3));
  const float miss = static_cast<float>(std::log(0.4 / 0.6));
  const float lo = static_cast<float>(std::log(0.12 / 0.88));
  const float hi = static_cast<float>(std::log(0.97 / 0.03));
  std::vector<float> l;
  std::vector<CellState> s;

  // A miss changes nothing here.
  [[nodiscard]] bool at_lower_clamp(std::size_t i) const {
    return s[i] == CellState::kFree && l[i] <= lo;
  }
  void set(std::size_t i, CellState state) {
    s[i] = state;
    l[i] = state == CellState::kOccupied ? hi : (state == CellState::kFree ? lo : 0.f);
  }
  // Applies one scan's sets; returns the cells whose state changed.
  std::set<std::size_t> apply(const ReferenceSets& ref) {
    std::set<std::size_t> changed;
    auto update = [&](std::size_t i, float delta) {
      float v = s[i] == CellState::kUnknown ? delta : l[i] + delta;
      v = std::min(std::max(v, lo), hi);
      l[i] = v;
      const CellState now = v >= 0.f ? CellState::kOccupied : CellState::kFree;
      if (now != s[i]) changed.insert(i);
      s[i] = now;
    };
    for (std::size_t i : ref.hits) update(i, hit);
    for (std::size_t i : ref.misses) {
      if (!ref.hits.count(i)) update(i, miss);
    }
    return changed;
  }
  // Every cell's state, and its log-odds where known, bit for bit.
  [[nodiscard]] ::testing::AssertionResult matches(const OccupancyGrid& grid) const {
    const Grid2& g = grid.grid();
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (grid.state(i) != s[i]) return ::testing::AssertionFailure() << "state of cell " << i;
      if (s[i] != CellState::kUnknown && grid.log_odds(g.cell_at(i)) != l[i]) {
        return ::testing::AssertionFailure()
               << "log-odds of cell " << i << ": " << grid.log_odds(g.cell_at(i)) << " vs " << l[i];
      }
    }
    return ::testing::AssertionSuccess();
  }
};

// The sensor model by plain per-scan sets over traverse_ray, in the same float arithmetic:
// hits first, then misses of the cells no hit took, each cell once per scan.
TEST(OccupancyGrid, RandomScansEqualAPlainReferenceBitForBit) {
  const Grid2 g = test_grid();
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  OccupancyGrid grid(g, o);
  PlainModel model(g);
  coseek::Rng rng(coseek::derive_seed(5, "grid-reference-scans"));
  auto u01 = [&] { return coseek::uniform01(rng); };
  for (int k = 0; k < 40; ++k) {
    LaserScan scan;
    // Mostly inside the grid, some poses outside it (every beam then clipped).
    scan.world_T_laser = {-6.0 + 12.0 * u01(), -6.0 + 12.0 * u01(), 6.283 * u01()};
    scan.angle_min_rad = -2.3;
    scan.angle_increment_rad = 4.6 / 360;
    scan.range_max_m = 3.0 + 6.0 * u01();
    scan.ranges_m.resize(361);
    for (float& r : scan.ranges_m) {
      const double u = u01();
      r = static_cast<float>(0.02 + 9.0 * u01());  // some below range_min, some above max
      if (u < 0.1) r = LaserScan::no_return();
      if (u > 0.95) r = std::numeric_limits<float>::quiet_NaN();
    }
    // Some beams share their end cell (hits win over misses of other beams).
    for (std::size_t i = 1; i < scan.ranges_m.size(); i += 7) {
      scan.ranges_m[i] = scan.ranges_m[i - 1];
    }
    const ReferenceSets ref = reference_sets(g, scan);
    // Misses on cells free at the lower clamp change nothing; the grid may skip them uncounted.
    std::size_t want_updates = ref.hits.size(), no_op_misses = 0;
    for (std::size_t i : ref.misses) {
      if (ref.hits.count(i)) continue;
      ++want_updates;
      if (model.at_lower_clamp(i)) ++no_op_misses;
    }
    const std::set<std::size_t> changed = model.apply(ref);
    const ScanUpdate u = grid.integrate(scan);
    EXPECT_LE(u.cells_updated, want_updates) << "scan " << k;
    EXPECT_GE(u.cells_updated + no_op_misses, want_updates) << "scan " << k;
    ASSERT_TRUE(model.matches(grid)) << "scan " << k;
    const std::set<std::size_t> got(grid.changed_cells().begin(), grid.changed_cells().end());
    EXPECT_EQ(got, changed) << "scan " << k;
    EXPECT_EQ(grid.changed_cells().size(), changed.size()) << "scan " << k;
    CellBox box;
    for (std::size_t i : changed) box.add(g.cell_at(i));
    EXPECT_EQ(u.changed, box) << "scan " << k;
  }
}

// A grid that grows between scans (odd sizes: blocks cut by the edge, contents moved to new
// blocks) equals the plain model kept per world cell: states, float log-odds and changed cells.
TEST(OccupancyGrid, GrowingGridEqualsThePlainModelCellForCell) {
  Grid2 g0;
  g0.origin_x = -1.0;
  g0.origin_y = -0.75;
  g0.resolution = 0.05;
  g0.width = 37;
  g0.height = 29;
  OccupancyGridOptions o;
  o.grow_margin_m = 0.65;
  OccupancyGrid grid(g0, o);
  const float hit = static_cast<float>(std::log(0.7 / 0.3));
  const float miss = static_cast<float>(std::log(0.4 / 0.6));
  const float lo = static_cast<float>(std::log(0.12 / 0.88));
  const float hi = static_cast<float>(std::log(0.97 / 0.03));
  // The plain model per world cell (offset from g0's origin, in cells).
  std::map<std::pair<int, int>, std::pair<float, CellState>> ref;
  coseek::Rng rng(coseek::derive_seed(11, "grid-growth-scans"));
  auto u01 = [&] { return coseek::uniform01(rng); };
  int growths = 0;
  for (int k = 0; k < 24; ++k) {
    LaserScan scan;
    const double reach = 1.0 + 0.25 * k;  // wanders outward: the grid grows on every side
    scan.world_T_laser = {reach * (2.0 * u01() - 1.0), reach * (2.0 * u01() - 1.0), 6.283 * u01()};
    scan.angle_min_rad = -3.1;
    scan.angle_increment_rad = 6.2 / 180;
    scan.range_max_m = 2.0 + 2.0 * u01();
    scan.ranges_m.resize(181);
    for (float& r : scan.ranges_m) {
      r = static_cast<float>(0.3 + 3.5 * u01());
      if (u01() < 0.1) r = LaserScan::no_return();
    }
    const ScanUpdate u = grid.integrate(scan);
    growths += u.grew ? 1 : 0;
    const Grid2& g = grid.grid();
    const int ox = static_cast<int>(std::lround((g.origin_x - g0.origin_x) / g.resolution));
    const int oy = static_cast<int>(std::lround((g.origin_y - g0.origin_y) / g.resolution));
    auto key = [&](std::size_t i) {
      const Cell c = g.cell_at(i);
      return std::make_pair(c.x + ox, c.y + oy);
    };
    const ReferenceSets sets = reference_sets(g, scan);
    std::set<std::pair<int, int>> changed;
    auto apply = [&](std::size_t i, float delta) {
      auto it = ref.find(key(i));
      const bool unknown = it == ref.end();
      float l = unknown ? delta : it->second.first + delta;
      l = std::min(std::max(l, lo), hi);
      const CellState now = l >= 0.f ? CellState::kOccupied : CellState::kFree;
      if (unknown || now != it->second.second) changed.insert(key(i));
      ref[key(i)] = {l, now};
    };
    for (std::size_t i : sets.hits) apply(i, hit);
    for (std::size_t i : sets.misses) {
      if (!sets.hits.count(i)) apply(i, miss);
    }
    for (std::size_t i = 0; i < g.size(); ++i) {
      const auto it = ref.find(key(i));
      if (it == ref.end()) {
        ASSERT_EQ(grid.state(i), CellState::kUnknown) << "scan " << k << " cell " << i;
        ASSERT_EQ(grid.log_odds(g.cell_at(i)), 0.f) << "scan " << k << " cell " << i;
      } else {
        ASSERT_EQ(grid.state(i), it->second.second) << "scan " << k << " cell " << i;
        ASSERT_EQ(grid.log_odds(g.cell_at(i)), it->second.first) << "scan " << k << " cell " << i;
      }
    }
    std::set<std::pair<int, int>> got;
    for (std::uint32_t i : grid.changed_cells()) got.insert(key(i));
    EXPECT_EQ(got, changed) << "scan " << k;
  }
  EXPECT_GE(growths, 4);
}

// Dense 1081-beam scans in rectangular rooms with clutter (short beams, no-return beams, gaps),
// from random poses and from cell centres with axis-aligned yaw (beams exactly along cell rows
// and exactly through cell corners): one scan on an empty grid marks exactly the reference's
// hits occupied and its other misses free, with far fewer visits than whole traversals.
// Ranges from the sensor to the walls of the room [x0, x1] x [y0, y1] around it, with clutter:
// runs of short beams (chair legs), a doorway without returns, a few NaN (u01: uniform [0, 1)).
template <typename U01>
void cluttered_room_ranges(LaserScan& scan, double x0, double x1, double y0, double y1, U01& u01) {
  const Eigen::Vector2d o2 = scan.world_T_laser.position();
  const std::size_t n = scan.ranges_m.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double a = scan.world_T_laser.yaw + scan.bearing(i);
    const double c = std::cos(a), s = std::sin(a);
    double t = std::numeric_limits<double>::infinity();
    if (c > 0) t = std::min(t, (x1 - o2.x()) / c);
    if (c < 0) t = std::min(t, (x0 - o2.x()) / c);
    if (s > 0) t = std::min(t, (y1 - o2.y()) / s);
    if (s < 0) t = std::min(t, (y0 - o2.y()) / s);
    scan.ranges_m[i] = static_cast<float>(t);
  }
  for (int run = 0; run < 6; ++run) {
    const auto first = static_cast<std::size_t>(static_cast<double>(n - 11) * u01());
    const float r = static_cast<float>(0.1 + 1.5 * u01());
    for (std::size_t i = first; i < std::min<std::size_t>(first + 12, n); ++i) {
      scan.ranges_m[i] = std::min(scan.ranges_m[i], r);
    }
  }
  const auto door = static_cast<std::size_t>(static_cast<double>(n - 81) * u01());
  for (std::size_t i = door; i < door + 40; ++i) scan.ranges_m[i] = LaserScan::no_return();
  for (int j = 0; j < 5; ++j) {
    scan.ranges_m[static_cast<std::size_t>(static_cast<double>(n - 1) * u01())] =
        std::numeric_limits<float>::quiet_NaN();
  }
}

TEST(OccupancyGrid, DenseScansEqualWholeTraversalsWithFewerVisits) {
  const Grid2 g = test_grid();
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  coseek::Rng rng(coseek::derive_seed(11, "grid-dense-scans"));
  std::size_t total_visits = 0, total_reference_visits = 0;
  auto u01 = [&] { return coseek::uniform01(rng); };
  for (int k = 0; k < 24; ++k) {
    LaserScan scan;
    if (k % 3 == 0) {  // a cell centre, yaw a multiple of 90 degrees
      const Cell c{60 + static_cast<int>(80 * u01()), 60 + static_cast<int>(80 * u01())};
      const Eigen::Vector2d p = g.center_of(c);
      scan.world_T_laser = {p.x(), p.y(), 1.5707963267948966 * static_cast<int>(4 * u01())};
    } else {
      scan.world_T_laser = {-2.0 + 4.0 * u01(), -2.0 + 4.0 * u01(), 6.283 * u01() - 3.1415};
    }
    scan.angle_min_rad = -0.75 * 3.141592653589793;
    scan.angle_increment_rad = 1.5 * 3.141592653589793 / 1080;
    scan.range_max_m = k % 4 == 1 ? 1.5 : 20.0;  // short range_max: no-return beams end near
    scan.ranges_m.resize(1081);
    // A room [x0, x1] x [y0, y1] around the sensor (inside the grid), ranges to its walls.
    const Eigen::Vector2d o2 = scan.world_T_laser.position();
    const double x0 = o2.x() - 0.3 - 2.5 * u01(), x1 = o2.x() + 0.3 + 2.5 * u01();
    const double y0 = o2.y() - 0.3 - 2.5 * u01(), y1 = o2.y() + 0.3 + 2.5 * u01();
    cluttered_room_ranges(scan, x0, x1, y0, y1, u01);

    const ReferenceSets ref = reference_sets(g, scan);
    OccupancyGrid grid(g, o);
    const ScanUpdate u = grid.integrate(scan);
    std::size_t free_cells = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      CellState want = CellState::kUnknown;
      if (ref.hits.count(i)) {
        want = CellState::kOccupied;
      } else if (ref.misses.count(i)) {
        want = CellState::kFree;
        ++free_cells;
      }
      ASSERT_EQ(grid.state(i), want) << "scan " << k << " cell " << i;
    }
    EXPECT_EQ(u.cells_updated, ref.hits.size() + free_cells) << "scan " << k;
    total_visits += u.cells_visited;
    total_reference_visits += ref.visits;
  }
  // Beams overlap near the sensor: at least a third of the whole traversals' visits is saved.
  EXPECT_LT(3 * total_visits, 2 * total_reference_visits)
      << total_visits << " visits, whole traversals " << total_reference_visits;
}

// Block skipping at the lower clamp: a robot-like walk in a cluttered room maps most cells to the
// lower clamp, then clutter comes and goes (hits inside clamped blocks lift cells off it again),
// from random poses and from cell centres with axis-aligned yaw (beams along cell rows, block
// edges and through corners). After every scan every cell equals the plain per-beam model's
// (traverse_ray, hits first, each cell once per scan) bit for bit, and blocks were skipped.
TEST(OccupancyGrid, BlockSkipsAtTheLowerClampEqualThePlainModelBitForBit) {
  const Grid2 g = test_grid();
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  OccupancyGrid grid(g, o);
  PlainModel model(g);
  coseek::Rng rng(coseek::derive_seed(17, "grid-block-skips"));
  auto u01 = [&] { return coseek::uniform01(rng); };
  std::size_t skipped = 0;
  for (int k = 0; k < 48; ++k) {
    LaserScan scan;
    if (k % 4 == 3) {  // a cell centre or a cell corner, yaw a multiple of 90 degrees
      const Cell c{88 + static_cast<int>(24 * u01()), 88 + static_cast<int>(24 * u01())};
      const Eigen::Vector2d p =
          g.center_of(c) - (k % 8 == 3 ? 0.5 * g.resolution : 0.0) * Eigen::Vector2d::Ones();
      scan.world_T_laser = {p.x(), p.y(), 1.5707963267948966 * static_cast<int>(4 * u01())};
    } else {
      scan.world_T_laser = {-0.6 + 1.2 * u01(), -0.6 + 1.2 * u01(), 6.283 * u01() - 3.1415};
    }
    scan.angle_min_rad = -0.75 * 3.141592653589793;
    scan.angle_increment_rad = 1.5 * 3.141592653589793 / 720;
    scan.range_max_m = k % 5 == 2 ? 1.2 : 8.0;
    scan.ranges_m.resize(721);
    // A room [-2.6, 2.4] x [-2.3, 2.7]; a doorway without returns; clutter in 1 scan of 3.
    const Eigen::Vector2d o2 = scan.world_T_laser.position();
    for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
      const double a = scan.world_T_laser.yaw + scan.bearing(i);
      const double c = std::cos(a), s = std::sin(a);
      double t = std::numeric_limits<double>::infinity();
      if (c > 0) t = std::min(t, (2.4 - o2.x()) / c);
      if (c < 0) t = std::min(t, (-2.6 - o2.x()) / c);
      if (s > 0) t = std::min(t, (2.7 - o2.y()) / s);
      if (s < 0) t = std::min(t, (-2.3 - o2.y()) / s);
      const Eigen::Vector2d wall = o2 + t * Eigen::Vector2d(c, s);
      if (wall.y() > 2.6 && wall.x() > -0.4 && wall.x() < 0.6) t = LaserScan::no_return();
      scan.ranges_m[i] = static_cast<float>(t);
    }
    if (k % 3 == 1) {
      for (int run = 0; run < 8; ++run) {
        const auto first = static_cast<std::size_t>(700 * u01());
        const float r = static_cast<float>(0.2 + 2.0 * u01());
        for (std::size_t i = first; i < std::min<std::size_t>(first + 10, 721); ++i) {
          scan.ranges_m[i] = std::min(scan.ranges_m[i], r);
        }
      }
    }
    scan.ranges_m[static_cast<std::size_t>(720 * u01())] = std::numeric_limits<float>::quiet_NaN();

    const ReferenceSets ref = reference_sets(g, scan);
    const std::set<std::size_t> changed = model.apply(ref);
    const ScanUpdate u = grid.integrate(scan);
    skipped += u.blocks_skipped;
    ASSERT_TRUE(model.matches(grid)) << "scan " << k;
    const std::set<std::size_t> got(grid.changed_cells().begin(), grid.changed_cells().end());
    EXPECT_EQ(got, changed) << "scan " << k;
    EXPECT_EQ(grid.changed_cells().size(), changed.size()) << "scan " << k;
  }
  // The shortcut was taken (most of the room sits at the lower clamp after a few scans).
  EXPECT_GT(skipped, 48u * 200u);
}

// The per-block masks (cells a miss changes; cells updated this scan) and the block-level
// traversal: a room set to the lower clamp with single live cells scattered through it (unknown,
// occupied, or free above the clamp, inside otherwise clamped blocks), changed between scans
// with set_state; beams that end inside blocks with live cells (returns and no-return beams at
// the range limit), returns lifting clamped cells, beams crossing the same live cell in one scan,
// and poses at cell centres and corners with axis-aligned yaw (block crossings exactly at block
// corners). After every scan every cell equals the plain per-beam model's bit for bit.
TEST(OccupancyGrid, LiveCellsInClampedBlocksEqualThePlainModelBitForBit) {
  const Grid2 g = test_grid();
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  OccupancyGrid grid(g, o);
  PlainModel model(g);
  auto set_both = [&](const Cell& c, CellState s) {
    grid.set_state(c, s);
    model.set(g.index(c), s);
  };
  // The room [-2.59, 2.41] x [-2.29, 2.71] at the lower clamp (walls off the cell boundaries).
  const Cell room_lo = g.cell_of({-2.59, -2.29}), room_hi = g.cell_of({2.41, 2.71});
  for (int y = room_lo.y; y <= room_hi.y; ++y) {
    for (int x = room_lo.x; x <= room_hi.x; ++x) set_both({x, y}, CellState::kFree);
  }
  coseek::Rng rng(coseek::derive_seed(23, "grid-live-cells"));
  auto u01 = [&] { return coseek::uniform01(rng); };
  auto room_cell = [&] {
    return Cell{room_lo.x + static_cast<int>((room_hi.x - room_lo.x + 1) * u01()),
                room_lo.y + static_cast<int>((room_hi.y - room_lo.y + 1) * u01())};
  };
  std::size_t total_live_misses = 0;
  for (int k = 0; k < 60; ++k) {
    // Scattered live cells, mostly alone in their block; some set back to the clamp. (Returns
    // inside the room lift clamped cells: free above the clamp, or occupied.)
    for (int j = 0; j < 40; ++j) {
      const double u = u01();
      set_both(room_cell(),
               u < 0.4 ? CellState::kUnknown : (u < 0.7 ? CellState::kOccupied : CellState::kFree));
    }
    LaserScan scan;
    if (k % 3 == 2) {  // a cell centre or corner, yaw a multiple of 90 degrees
      const Cell c{92 + static_cast<int>(16 * u01()), 92 + static_cast<int>(16 * u01())};
      const Eigen::Vector2d p =
          g.center_of(c) - (k % 6 == 2 ? 0.5 * g.resolution : 0.0) * Eigen::Vector2d::Ones();
      scan.world_T_laser = {p.x(), p.y(), 1.5707963267948966 * static_cast<int>(4 * u01())};
    } else {
      scan.world_T_laser = {-1.5 + 3.0 * u01(), -1.5 + 3.0 * u01(), 6.283 * u01() - 3.1415};
    }
    scan.angle_min_rad = -0.75 * 3.141592653589793;
    scan.angle_increment_rad = 1.5 * 3.141592653589793 / 540;
    scan.range_max_m = k % 4 == 1 ? 0.3 + 1.5 * u01() : 8.0;  // no-return beams end in the room
    scan.ranges_m.resize(541);
    const Eigen::Vector2d o2 = scan.world_T_laser.position();
    for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
      const double a = scan.world_T_laser.yaw + scan.bearing(i);
      const double c = std::cos(a), s = std::sin(a);
      double t = std::numeric_limits<double>::infinity();
      if (c > 0) t = std::min(t, (2.41 - o2.x()) / c);
      if (c < 0) t = std::min(t, (-2.59 - o2.x()) / c);
      if (s > 0) t = std::min(t, (2.71 - o2.y()) / s);
      if (s < 0) t = std::min(t, (-2.29 - o2.y()) / s);
      if (u01() < 0.15) t = 0.1 + (t - 0.1) * u01();  // a return inside the room
      if (u01() < 0.05) t = LaserScan::no_return();
      scan.ranges_m[i] = static_cast<float>(t);
    }
    const ReferenceSets ref = reference_sets(g, scan);
    std::size_t live_misses = 0;
    for (std::size_t i : ref.misses) {
      if (!ref.hits.count(i) && !model.at_lower_clamp(i)) ++live_misses;
    }
    const std::set<std::size_t> changed = model.apply(ref);
    const ScanUpdate u = grid.integrate(scan);
    ASSERT_TRUE(model.matches(grid)) << "scan " << k;
    const std::set<std::size_t> got(grid.changed_cells().begin(), grid.changed_cells().end());
    EXPECT_EQ(got, changed) << "scan " << k;
    // Every hit, and a miss exactly on the cells it changes.
    EXPECT_EQ(u.cells_updated, ref.hits.size() + live_misses) << "scan " << k;
    total_live_misses += live_misses;
  }
  EXPECT_GT(total_live_misses, 60u * 20u);  // the live cells were crossed
}

// Cells in the plain model's update order: the hits in beam order, then the misses in beam and
// traversal order, each cell once (a hit's cell takes no miss).
std::vector<std::size_t> update_order(const Grid2& g, const LaserScan& scan) {
  std::vector<std::size_t> hits, misses;
  std::set<std::size_t> seen;
  const Eigen::Vector2d origin = scan.world_T_laser.position();
  const double cy = std::cos(scan.world_T_laser.yaw), sy = std::sin(scan.world_T_laser.yaw);
  std::vector<Eigen::Vector2d> ends(scan.ranges_m.size());
  std::vector<bool> used(scan.ranges_m.size(), false);
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const float r = scan.ranges_m[i];
    if (std::isnan(r) || r < scan.range_min_m) continue;
    used[i] = true;
    const double range = r <= scan.range_max_m ? r : scan.range_max_m;
    const double c = std::cos(scan.bearing(i)), s = std::sin(scan.bearing(i));
    ends[i] = {origin.x() + range * (cy * c - sy * s), origin.y() + range * (sy * c + cy * s)};
    const Cell e = g.cell_of(ends[i]);
    if (r <= scan.range_max_m && g.contains(e) && seen.insert(g.index(e)).second) {
      hits.push_back(g.index(e));
    }
  }
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    if (!used[i]) continue;
    const Cell e = g.cell_of(ends[i]);
    traverse_ray(g, origin, ends[i], [&](const Cell& cell) {
      if (cell == e) return false;
      if (g.contains(cell) && seen.insert(g.index(cell)).second) misses.push_back(g.index(cell));
      return true;
    });
  }
  hits.insert(hits.end(), misses.begin(), misses.end());
  return hits;
}

// Beams along rational directions from within 1e-9 to 4e-6 cells of cell corners, so that they
// pass next to many cell corners (where the beam's cell at a
// boundary needs the exact comparison of boundary parameters, ties to x): every cell equals
// the plain model's bit for bit after every scan, and the changed cells come in update order.
TEST(OccupancyGrid, BeamsThroughAndNearCellCornersEqualThePlainModelInUpdateOrder) {
  const Grid2 g = test_grid();
  OccupancyGridOptions o;
  o.grow_on_demand = false;
  OccupancyGrid grid(g, o);
  PlainModel model(g);
  coseek::Rng rng(coseek::derive_seed(23, "grid-corner-beams"));
  auto u01 = [&] { return coseek::uniform01(rng); };
  const int directions[][2] = {{1, 0}, {1, 1}, {2, 1}, {1, 2}, {3, 1}, {3, 2}, {5, 3}, {7, 2}};
  // Offsets of the sensor from the corner in cells, below and above the 1e-6 margin (never on the
  // corner: there the sensor's cell by division and the traversal's by multiplication can differ,
  // which changes which beam updates a cell next to the sensor first).
  const double offsets[] = {1e-9, -1e-9, 3e-7, -3e-7, 4e-6, -4e-6};
  std::size_t changed_total = 0;
  for (int k = 0; k < 160; ++k) {
    const int* d = directions[static_cast<int>(8 * u01())];
    const Cell corner{70 + static_cast<int>(60 * u01()), 70 + static_cast<int>(60 * u01())};
    const double ox = offsets[static_cast<int>(6 * u01())] * g.resolution;
    const double oy = offsets[static_cast<int>(6 * u01())] * g.resolution;
    const Eigen::Vector2d p = g.center_of(corner) - 0.5 * g.resolution * Eigen::Vector2d::Ones() +
                              Eigen::Vector2d(ox, oy);
    LaserScan scan;
    // Four beams 90 degrees apart: both major axes, all four quadrants.
    scan.world_T_laser = {p.x(), p.y(), std::atan2(d[1], d[0])};
    scan.angle_min_rad = 0.0;
    scan.angle_increment_rad = 0.5 * 3.141592653589793;
    scan.range_max_m = 4.0;
    const double step_m = std::hypot(d[0], d[1]) * g.resolution;  // corner to corner
    for (int b = 0; b < 4; ++b) {
      const double u = u01();
      double r = step_m * (1 + static_cast<int>(std::floor(4.0 / step_m) * u01()));
      if (u < 0.3) r += (u01() - 0.5) * 1e-7;  // ending next to a corner
      if (u > 0.85) r = LaserScan::no_return();
      scan.ranges_m.push_back(static_cast<float>(r));
    }
    const ReferenceSets ref = reference_sets(g, scan);
    const std::set<std::size_t> changed = model.apply(ref);
    (void)grid.integrate(scan);
    ASSERT_TRUE(model.matches(grid)) << "scan " << k;
    std::vector<std::size_t> want;
    for (std::size_t i : update_order(g, scan)) {
      if (changed.count(i)) want.push_back(i);
    }
    const std::vector<std::size_t> got(grid.changed_cells().begin(), grid.changed_cells().end());
    ASSERT_EQ(got, want) << "scan " << k;
    changed_total += want.size();
  }
  EXPECT_GT(changed_total, 160u * 10u);
}

// integrate() has a baseline build and an AVX2 build picked at run time (COSEEK_GRID_KERNELS=
// baseline forces the first): along the same scans both give the same grid bit for bit (states,
// float log-odds, changed cells in order, every ScanUpdate field), on a fixed grid that clips
// beams and on a growing one, with clutter, no-return beams, NaN and short beams.
TEST(OccupancyGrid, BaselineAndAvx2BuildsGiveTheSameGridBitForBit) {
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("bmi2")) {
    GTEST_SKIP() << "this CPU has no AVX2 / BMI2: integrate() has only the baseline build here";
  }
#else
  GTEST_SKIP() << "integrate() has only the baseline build on this platform";
#endif
  for (const bool grow : {false, true}) {
    OccupancyGridOptions o;
    o.grow_on_demand = grow;
    Grid2 g = test_grid();
    g.width = 150;  // odd block count: blocks cut by the edge
    g.height = 123;
    ASSERT_EQ(setenv("COSEEK_GRID_KERNELS", "baseline", 1), 0);
    OccupancyGrid baseline = grow ? OccupancyGrid(o) : OccupancyGrid(g, o);
    ASSERT_EQ(unsetenv("COSEEK_GRID_KERNELS"), 0);
    OccupancyGrid fast = grow ? OccupancyGrid(o) : OccupancyGrid(g, o);
    coseek::Rng rng(coseek::derive_seed(17, "grid-builds"));
    auto u01 = [&] { return coseek::uniform01(rng); };
    std::size_t changed_total = 0;
    Eigen::Vector2d p(0.0, 0.0);
    for (int k = 0; k < 60; ++k) {
      LaserScan scan;
      // A walk through a room, every fifth pose at a cell corner with axis-aligned yaw.
      p += Eigen::Vector2d(0.4 * u01() - 0.2, 0.4 * u01() - 0.2);
      scan.world_T_laser = {p.x(), p.y(), 6.283 * u01() - 3.1415};
      if (k % 5 == 0)
        scan.world_T_laser = {0.05 * std::round(p.x() / 0.05), 0.05 * std::round(p.y() / 0.05),
                              1.5707963267948966 * static_cast<int>(4 * u01())};
      scan.angle_min_rad = -0.75 * 3.141592653589793;
      scan.angle_increment_rad = 1.5 * 3.141592653589793 / 1080;
      scan.range_max_m = k % 4 == 1 ? 1.5 : 8.0;
      scan.ranges_m.resize(1081);
      const double x0 = -3.5 - 2.0 * u01(), x1 = 3.5 + 2.0 * u01();  // walls beyond the grid
      const double y0 = -3.0 - 2.0 * u01(), y1 = 2.0 + 2.0 * u01();  // at times (clipped)
      cluttered_room_ranges(scan, x0, x1, y0, y1, u01);
      for (int j = 0; j < 5; ++j) {
        scan.ranges_m[static_cast<std::size_t>(1080 * u01())] = 0.01f;  // below range_min
      }
      const ScanUpdate a = baseline.integrate(scan);
      const ScanUpdate b = fast.integrate(scan);
      EXPECT_EQ(a.changed, b.changed) << "scan " << k;
      EXPECT_EQ(a.cells_updated, b.cells_updated) << "scan " << k;
      EXPECT_EQ(a.cells_visited, b.cells_visited) << "scan " << k;
      EXPECT_EQ(a.blocks_skipped, b.blocks_skipped) << "scan " << k;
      EXPECT_EQ(a.beams_used, b.beams_used) << "scan " << k;
      EXPECT_EQ(a.beams_ignored, b.beams_ignored) << "scan " << k;
      EXPECT_EQ(a.grew, b.grew) << "scan " << k;
      ASSERT_EQ(baseline.grid().width, fast.grid().width);
      ASSERT_EQ(baseline.grid().height, fast.grid().height);
      ASSERT_EQ(baseline.changed_cells(), fast.changed_cells()) << "scan " << k;
      ASSERT_EQ(baseline.states(), fast.states()) << "scan " << k;
      for (int y = 0; y < fast.grid().height; ++y) {
        for (int x = 0; x < fast.grid().width; ++x) {
          const float la = baseline.log_odds({x, y}), lb = fast.log_odds({x, y});
          ASSERT_EQ(std::memcmp(&la, &lb, sizeof la), 0)
              << "scan " << k << " cell " << x << "," << y;
        }
      }
      changed_total += fast.changed_cells().size();
    }
    EXPECT_GT(changed_total, 1000u);
  }
}

}  // namespace
}  // namespace coseek::mapping
