#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/mapping/raster_scan.hpp"

namespace coseek::mapping {
namespace {

using coseek::Rng;
using coseek::uniform01;
using geometry::Cell;
using geometry::Grid2;

constexpr std::uint8_t U = 0, F = 1, O = 2;

// ---- Plain reference: per-cell check, BFS clustering, id rule by overlap. ----
// Cells are kept as global integer coordinates (grid origin / resolution + x) so that the
// reference survives a grown grid.
struct RefFrontier {
  int id = 0;
  std::vector<std::pair<long, long>> cells;  // sorted by (y, x)
};

std::vector<RefFrontier> reference_frontiers(const Grid2& g, const std::vector<std::uint8_t>& s,
                                             double min_length_m) {
  const int w = g.width, h = g.height;
  auto at = [&](int x, int y) -> int {
    if (x < 0 || y < 0 || x >= w || y >= h) return -1;  // outside: counts as unknown
    return s[static_cast<std::size_t>(y) * w + x];
  };
  std::vector<int> is_f(g.size(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (at(x, y) != F) continue;
      const int n[4] = {at(x - 1, y), at(x + 1, y), at(x, y - 1), at(x, y + 1)};
      for (int v : n) {
        if (v == U || v == -1) is_f[static_cast<std::size_t>(y) * w + x] = 1;
      }
    }
  }
  const long gx = std::lround(g.origin_x / g.resolution),
             gy = std::lround(g.origin_y / g.resolution);
  std::vector<int> seen(g.size(), 0);
  std::vector<RefFrontier> out;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      if (!is_f[i] || seen[i]) continue;
      std::vector<std::pair<int, int>> queue{{x, y}};
      seen[i] = 1;
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const auto [cx, cy] = queue[q];
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = cx + dx, ny = cy + dy;
            if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
            const std::size_t j = static_cast<std::size_t>(ny) * w + nx;
            if (is_f[j] && !seen[j]) {
              seen[j] = 1;
              queue.push_back({nx, ny});
            }
          }
        }
      }
      if (queue.size() * g.resolution + 1e-9 < min_length_m) continue;
      RefFrontier f;
      for (const auto& [cx, cy] : queue) f.cells.push_back({gy + cy, gx + cx});
      std::sort(f.cells.begin(), f.cells.end());
      out.push_back(f);
    }
  }
  // Already in order of first cell (seeds are scanned row-major).
  return out;
}

// The id rule, by brute force: for each (previous, current) pair, the shared cells and the
// current cells within radius_m of some previous cell; greedy by (shared desc, near desc,
// previous id asc, current order asc).
void reference_assign_ids(const std::vector<RefFrontier>& prev, std::vector<RefFrontier>& cur,
                          int& next_id, double resolution_m, double radius_m = 0.5) {
  struct Pair {
    std::size_t shared;
    std::size_t near;
    int prev_id;
    std::size_t cur_index;
  };
  std::vector<Pair> pairs;
  for (const RefFrontier& p : prev) {
    for (std::size_t j = 0; j < cur.size(); ++j) {
      std::size_t shared = 0, near = 0;
      for (const auto& c : cur[j].cells) {
        bool is_near = false;
        for (const auto& q : p.cells) {
          if (q == c) ++shared;
          const double dy = static_cast<double>(c.first - q.first);
          const double dx = static_cast<double>(c.second - q.second);
          if (std::hypot(dx, dy) * resolution_m <= radius_m + 1e-9) is_near = true;
        }
        if (is_near) ++near;
      }
      if (near > 0) pairs.push_back({shared, near, p.id, j});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    if (a.shared != b.shared) return a.shared > b.shared;
    if (a.near != b.near) return a.near > b.near;
    if (a.prev_id != b.prev_id) return a.prev_id < b.prev_id;
    return a.cur_index < b.cur_index;
  });
  std::vector<int> used;
  for (const Pair& p : pairs) {
    if (cur[p.cur_index].id != 0) continue;
    if (std::find(used.begin(), used.end(), p.prev_id) != used.end()) continue;
    used.push_back(p.prev_id);
    cur[p.cur_index].id = p.prev_id;
  }
  for (RefFrontier& f : cur) {
    if (f.id == 0) f.id = next_id++;
  }
}

void expect_same(const Grid2& g, const std::vector<Frontier>& got,
                 const std::vector<RefFrontier>& want, const std::string& where) {
  ASSERT_EQ(got.size(), want.size()) << where;
  const long gx = std::lround(g.origin_x / g.resolution),
             gy = std::lround(g.origin_y / g.resolution);
  for (std::size_t k = 0; k < got.size(); ++k) {
    ASSERT_EQ(got[k].id, want[k].id) << where << " frontier " << k;
    ASSERT_EQ(got[k].cells.size(), want[k].cells.size()) << where << " frontier " << k;
    for (std::size_t i = 0; i < got[k].cells.size(); ++i) {
      ASSERT_EQ(gy + got[k].cells[i].y, want[k].cells[i].first) << where;
      ASSERT_EQ(gx + got[k].cells[i].x, want[k].cells[i].second) << where;
    }
  }
}

std::vector<std::uint8_t> random_blob_grid(Rng& rng, int w, int h) {
  std::vector<std::uint8_t> s(static_cast<std::size_t>(w) * h, U);
  const int blobs = 1 + static_cast<int>(uniform01(rng) * 8);
  for (int b = 0; b < blobs; ++b) {
    const double cx = uniform01(rng) * w, cy = uniform01(rng) * h;
    const double r = 1.0 + uniform01(rng) * 8.0;
    const std::uint8_t v = uniform01(rng) < 0.75 ? F : (uniform01(rng) < 0.5 ? O : U);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r)
          s[static_cast<std::size_t>(y) * w + x] = v;
      }
    }
  }
  // Salt: single random cells of any class.
  const int salt = static_cast<int>(uniform01(rng) * 30);
  for (int k = 0; k < salt; ++k) {
    s[static_cast<std::size_t>(uniform01(rng) * s.size())] =
        static_cast<std::uint8_t>(uniform01(rng) * 3);
  }
  return s;
}

TEST(Frontiers, DetectionEqualsBruteForceOnRandomGrids) {
  Rng rng(coseek::derive_seed(11, "frontier-random-grids"));
  Grid2 g;
  g.resolution = 0.05;
  g.width = 30;
  g.height = 30;
  int total = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const std::vector<std::uint8_t> s = random_blob_grid(rng, g.width, g.height);
    FrontierOptions o;
    o.min_length_m = trial % 3 == 0 ? 0.0 : 0.3;
    FrontierMap fm(o);
    fm.recompute(g, s);
    std::vector<RefFrontier> want = reference_frontiers(g, s, o.min_length_m);
    int next = 1;
    reference_assign_ids({}, want, next, g.resolution);
    expect_same(g, fm.frontiers(), want, "trial " + std::to_string(trial));
    total += static_cast<int>(want.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
      ASSERT_EQ(is_frontier_cell(g, s, i), fm.frontier_id_at(g.cell_at(i)) != 0 ||
                                               (is_frontier_cell(g, s, i) && o.min_length_m > 0));
    }
  }
  EXPECT_GT(total, 1000);  // the random grids do produce frontiers
}

TEST(Frontiers, PropertiesMatchTheirDefinitions) {
  Rng rng(coseek::derive_seed(12, "frontier-properties"));
  Grid2 g;
  g.origin_x = 1.0;
  g.origin_y = -2.0;
  g.resolution = 0.1;
  g.width = 30;
  g.height = 30;
  for (int trial = 0; trial < 100; ++trial) {
    const std::vector<std::uint8_t> s = random_blob_grid(rng, g.width, g.height);
    FrontierMap fm;
    fm.recompute(g, s);
    for (const Frontier& f : fm.frontiers()) {
      EXPECT_NEAR(f.length_m, f.cells.size() * 0.1, 1e-12);
      EXPECT_GE(f.length_m, 0.3 - 1e-9);
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      int min_x = 1 << 30, max_x = -1, min_y = 1 << 30, max_y = -1;
      for (const Cell& c : f.cells) {
        sum += g.center_of(c);
        min_x = std::min(min_x, c.x);
        max_x = std::max(max_x, c.x);
        min_y = std::min(min_y, c.y);
        max_y = std::max(max_y, c.y);
        EXPECT_EQ(fm.frontier_id_at(c), f.id);
      }
      EXPECT_LT((f.centroid_world - sum / f.cells.size()).norm(), 1e-9);
      EXPECT_EQ(f.bbox.min_x, min_x);
      EXPECT_EQ(f.bbox.max_x, max_x);
      EXPECT_EQ(f.bbox.min_y, min_y);
      EXPECT_EQ(f.bbox.max_y, max_y);
      const Eigen::Vector2d q(1.0 + 3.0 * uniform01(rng), -2.0 + 3.0 * uniform01(rng));
      const Cell near = f.nearest_cell(g, q);
      for (const Cell& c : f.cells) {
        EXPECT_LE((g.center_of(near) - q).norm(), (g.center_of(c) - q).norm() + 1e-12);
      }
      EXPECT_EQ(fm.find(f.id), &f);
    }
  }
}

// A random office-like raster: outer walls, a few inner walls and boxes.
std::vector<std::uint8_t> random_world(Rng& rng, const Grid2& g) {
  std::vector<std::uint8_t> b(g.size(), 0);
  auto rect = [&](int x0, int y0, int x1, int y1) {
    for (int y = std::max(0, y0); y <= std::min(g.height - 1, y1); ++y) {
      for (int x = std::max(0, x0); x <= std::min(g.width - 1, x1); ++x) b[g.index({x, y})] = 1;
    }
  };
  rect(2, 2, g.width - 3, 3);
  rect(2, g.height - 4, g.width - 3, g.height - 3);
  rect(2, 2, 3, g.height - 3);
  rect(g.width - 4, 2, g.width - 3, g.height - 3);
  const int items = 3 + static_cast<int>(uniform01(rng) * 6);
  for (int k = 0; k < items; ++k) {
    const int x = 5 + static_cast<int>(uniform01(rng) * (g.width - 10));
    const int y = 5 + static_cast<int>(uniform01(rng) * (g.height - 10));
    if (uniform01(rng) < 0.5) {
      rect(x, y, x + static_cast<int>(uniform01(rng) * 25), y + 1);  // a wall
    } else {
      rect(x, y, x + 2 + static_cast<int>(uniform01(rng) * 4),
           y + 2 + static_cast<int>(uniform01(rng) * 4));
    }
  }
  return b;
}

void run_scan_sequences(bool grow, bool box_updates, std::uint64_t seed) {
  Rng rng(coseek::derive_seed(seed, "frontier-incremental"));
  for (int seq = 0; seq < 12; ++seq) {
    Grid2 world;
    world.origin_x = -3.0;
    world.origin_y = -2.0;
    world.resolution = 0.05;
    world.width = 120;
    world.height = 100;
    const std::vector<std::uint8_t> blocked = random_world(rng, world);
    OccupancyGridOptions go;
    go.grow_on_demand = grow;
    go.grow_margin_m = 0.5;
    OccupancyGrid grid = grow ? OccupancyGrid(go) : OccupancyGrid(world, go);
    FrontierOptions fo;
    fo.min_length_m = seq % 2 == 0 ? 0.3 : 0.15;
    FrontierMap inc(fo), full(fo);
    std::vector<RefFrontier> ref;
    int next_id = 1;
    RasterScanOptions so;
    so.beams = 181;
    so.range_max_m = 2.0 + 4.0 * uniform01(rng);
    for (int k = 0; k < 15; ++k) {
      // A free pose inside the room.
      Eigen::Vector2d p;
      do {
        p = Eigen::Vector2d(-2.6 + 5.2 * uniform01(rng), -1.6 + 4.2 * uniform01(rng));
      } while (!world.contains(world.cell_of(p)) || blocked[world.index(world.cell_of(p))]);
      LaserScan scan = cast_scan(world, blocked, {p.x(), p.y(), 6.283 * uniform01(rng)}, so);
      // Some corrupted beams: spurious short returns and invalid readings.
      for (float& r : scan.ranges_m) {
        const double u = uniform01(rng);
        if (u < 0.03) r = static_cast<float>(0.1 + uniform01(rng) * 1.5);
        if (u > 0.98) r = std::numeric_limits<float>::quiet_NaN();
      }
      const ScanUpdate u = grid.integrate(scan);
      if (box_updates) {
        inc.update(grid.grid(), grid.states(), u.changed);
      } else {
        inc.update(grid);
      }
      full.recompute(grid);
      std::vector<RefFrontier> cur =
          reference_frontiers(grid.grid(), grid.states(), fo.min_length_m);
      reference_assign_ids(ref, cur, next_id, grid.grid().resolution);
      ref = cur;
      const std::string where = "sequence " + std::to_string(seq) + " scan " + std::to_string(k);
      expect_same(grid.grid(), inc.frontiers(), ref, where + " (incremental)");
      expect_same(grid.grid(), full.frontiers(), ref, where + " (full)");
      if (!box_updates && k > 0) {
        // Only the changed cells and their 4-neighbours are examined.
        EXPECT_LE(inc.last_cells_examined(), 5 * grid.changed_cells().size()) << where;
      }
      // Byte-identical derived values.
      for (std::size_t i = 0; i < ref.size(); ++i) {
        ASSERT_EQ(inc.frontiers()[i].centroid_world, full.frontiers()[i].centroid_world);
      }
    }
  }
}

TEST(Frontiers, IncrementalEqualsFullAfterRandomScans) { run_scan_sequences(false, false, 1); }
TEST(Frontiers, IncrementalEqualsFullWithDirtyBoxes) { run_scan_sequences(false, true, 2); }
TEST(Frontiers, IncrementalEqualsFullOnAGrowingGrid) { run_scan_sequences(true, false, 3); }

TEST(Frontiers, IdRuleLargestOverlapFirstTiesToSmallerId) {
  // Two previous frontiers (ids 1 and 2) along the same unknown band; a merge keeps the id of
  // the one sharing more cells and the other id retires.
  Grid2 g;
  g.resolution = 0.1;
  g.width = 20;
  g.height = 5;
  std::vector<std::uint8_t> s(g.size(), U);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 20; ++x) s[g.index({x, y})] = F;
  }
  // Row 1 is a frontier (row 2 unknown; the grid edge is not unknown here); a wall at x = 8
  // on rows 0-2 splits row 1 into two clusters: x 0-7 (8 cells) and x 9-19 (11 cells).
  for (int y = 0; y < 3; ++y) s[g.index({8, y})] = O;
  FrontierOptions o;
  o.grid_edge_is_unknown = false;  // only row 1 is a frontier
  FrontierMap fm(o);
  fm.recompute(g, s);
  ASSERT_EQ(fm.frontiers().size(), 2u);
  EXPECT_EQ(fm.frontiers()[0].id, 1);  // x 0-7, first cell index smaller
  EXPECT_EQ(fm.frontiers()[1].id, 2);
  // Remove the wall: one frontier of 20 cells sharing 8 cells with id 1 and 11 with id 2.
  for (int y = 0; y < 3; ++y) s[g.index({8, y})] = F;
  s[g.index({8, 2})] = U;
  fm.update(g, s,
            std::vector<std::uint32_t>{static_cast<std::uint32_t>(g.index({8, 0})),
                                       static_cast<std::uint32_t>(g.index({8, 1})),
                                       static_cast<std::uint32_t>(g.index({8, 2}))});
  ASSERT_EQ(fm.frontiers().size(), 1u);
  EXPECT_EQ(fm.frontiers()[0].id, 2);
  // Split it again: the left part shares 8 cells with id 2 (taken by the right part, 11 cells)
  // and gets a fresh id, 3.
  for (int y = 0; y < 3; ++y) s[g.index({8, y})] = O;
  fm.update(g, s,
            std::vector<std::uint32_t>{static_cast<std::uint32_t>(g.index({8, 0})),
                                       static_cast<std::uint32_t>(g.index({8, 1})),
                                       static_cast<std::uint32_t>(g.index({8, 2}))});
  ASSERT_EQ(fm.frontiers().size(), 2u);
  EXPECT_EQ(fm.frontiers()[0].id, 3);
  EXPECT_EQ(fm.frontiers()[1].id, 2);
}

// A robot drives down a straight corridor (1.8 m wide, closed 35 m along, open behind the start)
// with a 360 degree laser of 4 m range: the frontier ahead is pushed forward scan after scan, the
// one behind stays; at the end wall the one ahead is closed off.
TEST(Frontiers, PushedFrontierKeepsItsIdAndRetiredIdsNeverReturn) {
  Grid2 g;
  g.resolution = 0.05;
  g.origin_x = 0.0;
  g.origin_y = -1.0;
  g.width = 800;
  g.height = 40;
  std::vector<std::uint8_t> blocked(g.size(), 0);
  for (int x = 0; x < g.width; ++x) {
    for (int y : {0, 1, 38, 39}) blocked[g.index({x, y})] = 1;
  }
  for (int y = 0; y < g.height; ++y) {
    for (int x : {700, 701}) blocked[g.index({x, y})] = 1;  // the end wall at 35 m
  }
  OccupancyGridOptions go;
  go.grow_on_demand = false;
  OccupancyGrid grid(g, go);
  FrontierMap fm, shared_only([] {
    FrontierOptions o;
    o.id_match_radius_m = 0.0;  // the old rule: shared cells only
    return o;
  }());
  FrontierMap full;
  RasterScanOptions so;
  so.beams = 1440;
  so.fov_rad = 2.0 * M_PI;
  so.range_max_m = 4.0;
  int front_id = -1, rear_id = -1, shared_only_front_changes = 0, shared_only_front = -1;
  std::set<int> alive, retired;
  for (int k = 0;; ++k) {
    const double x = 10.0 + 0.1 * k;
    if (x > 33.0) break;
    (void)grid.integrate(cast_scan(g, blocked, {x, 0.013, 0.0}, so));
    fm.update(grid);
    shared_only.update(grid);
    full.recompute(grid);
    const std::string where = "x " + std::to_string(x);
    ASSERT_EQ(fm.frontiers().size(), full.frontiers().size()) << where;
    for (std::size_t i = 0; i < fm.frontiers().size(); ++i) {
      ASSERT_EQ(fm.frontiers()[i].id, full.frontiers()[i].id) << where;
      ASSERT_EQ(fm.frontiers()[i].cells, full.frontiers()[i].cells) << where;
    }
    std::set<int> now;
    for (const Frontier& f : fm.frontiers()) {
      ASSERT_EQ(retired.count(f.id), 0u) << where << ": id " << f.id << " came back";
      now.insert(f.id);
    }
    for (int id : alive) {
      if (!now.count(id)) retired.insert(id);
    }
    alive = now;
    if (x > 30.5) continue;  // the end wall comes into range
    // Before the end wall: exactly one frontier ahead (across the corridor near x + 4 m) and
    // one behind (near 6 m).
    const Frontier *ahead = nullptr, *behind = nullptr;
    for (const Frontier& f : fm.frontiers()) {
      if (f.centroid_world.x() > x + 3.0) {
        ASSERT_EQ(ahead, nullptr) << where;
        ahead = &f;
      } else if (f.centroid_world.x() < x - 3.0) {
        ASSERT_EQ(behind, nullptr) << where;
        behind = &f;
      }
    }
    ASSERT_NE(ahead, nullptr) << where;
    ASSERT_NE(behind, nullptr) << where;
    EXPECT_GT(ahead->length_m, 1.5) << where;
    if (k == 0) {
      front_id = ahead->id;
      rear_id = behind->id;
      EXPECT_NE(front_id, rear_id);
    }
    ASSERT_EQ(ahead->id, front_id) << where;
    ASSERT_EQ(behind->id, rear_id) << where;
    // The same scans with shared cells only: the pushed frontier keeps losing its id.
    for (const Frontier& f : shared_only.frontiers()) {
      if (f.centroid_world.x() <= x + 3.0) continue;
      if (shared_only_front != -1 && f.id != shared_only_front) ++shared_only_front_changes;
      shared_only_front = f.id;
    }
  }
  EXPECT_GT(shared_only_front_changes, 10);
  // Closed off by the end wall: the frontier ahead is gone, its id retired; the one behind stays.
  for (const Frontier& f : fm.frontiers()) EXPECT_LT(f.centroid_world.x(), 20.0);
  EXPECT_EQ(fm.find(front_id), nullptr);
  EXPECT_EQ(retired.count(front_id), 1u);
  EXPECT_NE(fm.find(rear_id), nullptr);
}

}  // namespace
}  // namespace coseek::mapping
