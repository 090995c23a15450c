// Fast Marching travel times: analytic distances, Dijkstra bounds, incremental == fresh.

#include "coseek/geometry/travel_time_field.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <queue>
#include <set>

#include "coseek/core/random.hpp"
#include "coseek/geometry/grid_ray.hpp"

namespace coseek::geometry {
namespace {

Grid2 make_grid(int w, int h, double res = 0.1) {
  Grid2 g;
  g.resolution = res;
  g.width = w;
  g.height = h;
  return g;
}

// Dijkstra over passable cells from one start cell; 8-connected steps cost sqrt(2) cells
// (diagonals only where both orthogonal cells are passable), 4-connected steps one cell.
std::vector<double> dijkstra(const SpeedMap& sm, const Cell& start, double start_t, bool diag) {
  const Grid2& g = sm.grid();
  std::vector<double> d(g.size(), kInfiniteTime);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  d[g.index(start)] = start_t;
  q.push({start_t, g.index(start)});
  while (!q.empty()) {
    const auto [t, i] = q.top();
    q.pop();
    if (t > d[i]) continue;
    const Cell c = g.cell_at(i);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx == 0 && dy == 0) || (!diag && dx != 0 && dy != 0)) continue;
        const Cell n{c.x + dx, c.y + dy};
        if (!sm.passable(n)) continue;
        if (dx != 0 && dy != 0 && (!sm.passable({c.x + dx, c.y}) || !sm.passable({c.x, c.y + dy})))
          continue;
        const double step =
            (dx != 0 && dy != 0 ? std::sqrt(2.0) : 1.0) * g.resolution / sm.speed_mps(n);
        if (t + step < d[g.index(n)]) {
          d[g.index(n)] = t + step;
          q.push({t + step, g.index(n)});
        }
      }
    }
  }
  return d;
}

// Known first-order error for a point source on an open grid: O(h log(r / h)), largest on the
// diagonals (fitted constant, see docs/fmm.md).
double first_order_bound(double r, double h) { return h * (0.35 * std::log1p(r / h) + 0.35); }

TEST(TravelTimeField, EmptyGridPointSourceFirstOrderWithinBound) {
  const Grid2 g = make_grid(121, 121, 0.05);
  const double speed = 2.0;
  SpeedOptions so;
  so.nominal_speed_mps = speed;
  const SpeedMap sm = SpeedMap::all_free(g, so);
  const Eigen::Vector2d src = g.center_of({60, 60});
  const TravelTimeField f(sm, FieldSources{{src}, {}});
  ASSERT_EQ(f.reachable_cells(), g.size());
  double max_err = 0.0;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const double r = (g.center_of({x, y}) - src).norm();
      const double t = f.time_at(Cell{x, y});
      const double exact = r / speed;
      // The scheme over-estimates, and never by more than its bound.
      EXPECT_GE(t, exact - 1e-12);
      EXPECT_LE(t - exact, first_order_bound(r, g.resolution) / speed) << x << "," << y;
      max_err = std::max(max_err, t - exact);
      // Along the axes the upwind scheme is exact.
      if (x == 60 || y == 60) {
        EXPECT_NEAR(t, exact, 1e-9);
      }
    }
  }
  EXPECT_GT(max_err, 0.5 * g.resolution / speed);  // the bound is not vacuous
}

TEST(TravelTimeField, SecondOrderClearlySmallerError) {
  const Grid2 g = make_grid(101, 101, 0.1);
  const SpeedMap sm = SpeedMap::all_free(g);
  const Eigen::Vector2d src = g.center_of({50, 50});
  TravelTimeOptions o2;
  o2.order = 2;
  const TravelTimeField f1(sm, FieldSources{{src}, {}});
  const TravelTimeField f2(sm, FieldSources{{src}, {}}, o2);
  double max1 = 0, max2 = 0, sum1 = 0, sum2 = 0;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const double exact = (g.center_of({x, y}) - src).norm();
      const double e1 = std::abs(f1.time_at(Cell{x, y}) - exact);
      const double e2 = std::abs(f2.time_at(Cell{x, y}) - exact);
      max1 = std::max(max1, e1);
      max2 = std::max(max2, e2);
      sum1 += e1;
      sum2 += e2;
    }
  }
  EXPECT_LT(max2, 0.5 * max1);
  EXPECT_LT(sum2, 0.4 * sum1);
}

SpeedMap random_obstacles(const Grid2& g, double fraction, std::uint64_t seed) {
  Rng rng(derive_seed(seed, "fmm-obstacles"));
  std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
  for (auto& o : occ) {
    if (uniform01(rng) < fraction) {
      o = Occupancy::kOccupied;
    }
  }
  // A few walls too.
  for (int k = 0; k < 4; ++k) {
    const int x0 = static_cast<int>(uniform01(rng) * g.width);
    const int y0 = static_cast<int>(uniform01(rng) * g.height);
    const int len = 5 + static_cast<int>(uniform01(rng) * g.width / 2);
    const bool horiz = uniform01(rng) < 0.5;
    for (int i = 0; i < len; ++i) {
      const Cell c = horiz ? Cell{x0 + i, y0} : Cell{x0, y0 + i};
      if (g.contains(c)) occ[g.index(c)] = Occupancy::kOccupied;
    }
  }
  return SpeedMap(g, occ);
}

void check_dijkstra_bounds(double clutter, bool check_d8) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Grid2 g = make_grid(70, 60, 0.1);
    const SpeedMap sm = random_obstacles(g, clutter, seed);
    const Cell sc{35, 30};
    if (!sm.passable(sc)) continue;
    const Eigen::Vector2d src = g.center_of(sc);
    const TravelTimeField f(sm, FieldSources{{src}, {}});
    const std::vector<double> d4 = dijkstra(sm, sc, 0.0, false);
    const std::vector<double> d8 = dijkstra(sm, sc, 0.0, true);
    const std::vector<double> t = f.times();
    for (std::size_t i = 0; i < g.size(); ++i) {
      // Same reachable cells as 4-connected search (the upwind stencil is 4-connected).
      ASSERT_EQ(std::isfinite(t[i]), std::isfinite(d4[i])) << i;
      if (!std::isfinite(t[i])) continue;
      const double r = (g.center_of(g.cell_at(i)) - src).norm();
      EXPECT_GE(t[i], r - 1e-9);  // never below the straight line
      EXPECT_LE(t[i], d4[i] + 1e-9);
      if (check_d8) {
        // Never above the 8-connected Dijkstra beyond the scheme's own open-grid error (plus
        // half a cell for the wave's diffraction around obstacle corners).
        EXPECT_LE(t[i], d8[i] + first_order_bound(r, g.resolution) + 0.5 * g.resolution) << i;
      }
    }
  }
}

// Walls: between the straight line and the 8-connected Dijkstra (up to the scheme's error).
TEST(TravelTimeField, WallsBetweenStraightLineAndDijkstra) { check_dijkstra_bounds(0.0, true); }

// Random clutter: the 4-point stencil cannot cut between diagonal neighbours, so there the
// bound is the 4-connected Dijkstra.
TEST(TravelTimeField, ClutterBetweenStraightLineAndDijkstra4) { check_dijkstra_bounds(0.2, false); }

// A full fresh first-order solve with one passable speed runs the bucketed march; a finite time
// bound (never reached here) sends the same solve through the heap-ordered march. Both must give
// the Fast Marching solution: same reached cells, same times (up to rounding).
TEST(TravelTimeField, BucketedMarchEqualsHeapMarch) {
  int cases = 0;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    Rng rng(derive_seed(seed, "fmm-bucketed-vs-heap"));
    const int w = 20 + static_cast<int>(uniform01(rng) * 80);
    const int h = 20 + static_cast<int>(uniform01(rng) * 80);
    const Grid2 g = make_grid(w, h, seed % 2 == 0 ? 0.05 : 0.1);
    const double clutter = 0.1 * static_cast<double>(seed % 4);  // 0, 0.1, 0.2, 0.3
    std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
    for (auto& o : occ) {
      if (uniform01(rng) < clutter) o = Occupancy::kOccupied;
    }
    SpeedOptions so;
    so.nominal_speed_mps = seed % 3 == 0 ? 2.5 : 1.0;
    const SpeedMap sm(g, occ, so);
    FieldSources src;
    // Point sources anywhere (corners and borders included), sometimes a row of cell sources.
    const Cell corner{seed % 2 == 0 ? 0 : w - 1, seed % 3 == 0 ? 0 : h - 1};
    for (const Cell& c : {Cell{w / 2, h / 2}, corner}) {
      if (sm.passable(c)) {
        src.points.push_back(g.center_of(c) +
                             0.4 * g.resolution * Eigen::Vector2d(uniform01(rng), -uniform01(rng)));
      }
    }
    if (seed % 4 == 1) {
      for (int x = 0; x < w / 3; ++x) {
        if (sm.passable({x, 0})) src.cells.push_back({x, 0});
      }
    }
    if (src.points.empty() && src.cells.empty()) continue;
    const TravelTimeField bucketed(sm, src);
    TravelTimeOptions heap_options;
    heap_options.max_time_s = 1e300;
    const TravelTimeField heap(sm, src, heap_options);
    const std::vector<double> a = bucketed.times(), b = heap.times();
    ASSERT_EQ(bucketed.reachable_cells(), heap.reachable_cells()) << "seed " << seed;
    ASSERT_GT(bucketed.reachable_cells(), 0u);
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(std::isfinite(a[i]), std::isfinite(b[i])) << "seed " << seed << " cell " << i;
      if (std::isfinite(a[i])) {
        ASSERT_NEAR(a[i], b[i], 1e-9 * (1.0 + b[i])) << "seed " << seed << " cell " << i;
      }
    }
    ++cases;
  }
  EXPECT_GE(cases, 20);
}

// The heap-ordered march (sources on occupied cells, as a desk's outline, or a time bound) is the
// Fast March that freezes cells in (time, cell) order: a plain ordered-set march doing the same
// upwind arithmetic gives the same times bit for bit, whatever the queue's buckets.
TEST(TravelTimeField, HeapMarchFreezesInTimeThenCellOrder) {
  for (std::uint64_t seed = 1; seed <= 16; ++seed) {
    Rng rng(derive_seed(seed, "fmm-heap-order"));
    const int w = 30 + static_cast<int>(uniform01(rng) * 90);
    const int h = 30 + static_cast<int>(uniform01(rng) * 90);
    const Grid2 g = make_grid(w, h, seed % 2 == 0 ? 0.05 : 0.1);
    std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
    for (auto& o : occ) {
      if (uniform01(rng) < 0.05 * static_cast<double>(seed % 5)) o = Occupancy::kOccupied;
    }
    // Half the seeds: a desk, its outline occupied and the sources; else points.
    FieldSources src;
    const bool desk = seed % 4 < 2;
    if (desk) {
      const int x0 = w / 3, y0 = h / 3, x1 = x0 + 6, y1 = y0 + 4;
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          if (x != x0 && x != x1 && y != y0 && y != y1) continue;
          occ[g.index({x, y})] = Occupancy::kOccupied;
          src.cells.push_back({x, y});
        }
      }
    }
    SpeedOptions so;
    so.nominal_speed_mps = seed % 3 == 0 ? 2.5 : 1.0;
    const SpeedMap sm(g, occ, so);
    for (const Cell& c : {Cell{w / 2, h / 2}, Cell{w - 1, 0}}) {
      if (!desk && sm.passable(c)) {
        src.points.push_back(g.center_of(c) +
                             0.4 * g.resolution * Eigen::Vector2d(uniform01(rng), -uniform01(rng)));
      }
    }
    if (src.points.empty() && src.cells.empty()) continue;
    TravelTimeOptions o;
    if (!desk) o.max_time_s = 1e300;  // passable sources: bounded, so heap-ordered
    const TravelTimeField field(sm, src, o);
    // The reference: first-order update from the 4-neighbours' current times, cells frozen in
    // (time, row-major index) order; occupied cells never updated.
    const double slow = g.resolution / so.nominal_speed_mps;
    const double two_h2 = 2.0 * slow * slow;
    std::vector<double> t(g.size(), kInfiniteTime);
    std::set<std::pair<double, std::size_t>> band;
    const auto lower = [&](std::size_t i, double v) {
      if (!(v < t[i])) return;
      band.erase({t[i], i});
      t[i] = v;
      band.insert({v, i});
    };
    for (const Cell& c : src.cells) lower(g.index(c), 0.0);
    for (const Eigen::Vector2d& p : src.points) {
      const Cell c = g.cell_of(p);
      lower(g.index(c), (p - g.center_of(c)).norm() / g.resolution * slow);
    }
    const auto at = [&](int x, int y) {
      return g.contains({x, y}) ? t[g.index({x, y})] : kInfiniteTime;
    };
    while (!band.empty()) {
      const auto [ti, i] = *band.begin();
      band.erase(band.begin());
      const Cell c = g.cell_at(i);
      for (const Cell& d : {Cell{1, 0}, Cell{-1, 0}, Cell{0, 1}, Cell{0, -1}}) {
        const Cell n{c.x + d.x, c.y + d.y};
        if (!sm.passable(n) || t[g.index(n)] <= ti) continue;
        const double ax = std::min(at(n.x - 1, n.y), at(n.x + 1, n.y));
        const double ay = std::min(at(n.x, n.y - 1), at(n.x, n.y + 1));
        const double a = std::min(ax, ay), b = std::max(ax, ay);
        const double dd = b - a;
        const double two_sided = 0.5 * (a + b + std::sqrt(std::max(two_h2 - dd * dd, 0.0)));
        lower(g.index(n), dd < slow ? two_sided : a + slow);
      }
    }
    const std::vector<double> got = field.times();
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(got[i], t[i]) << "seed " << seed << " cell " << i;
    }
  }
}

TEST(TravelTimeField, CellSourcesAndSpeedScale) {
  const Grid2 g = make_grid(50, 20, 0.1);
  SpeedOptions so;
  so.nominal_speed_mps = 0.5;
  const SpeedMap sm = SpeedMap::all_free(g, so);
  FieldSources src;
  for (int y = 0; y < g.height; ++y) src.cells.push_back({0, y});  // a line source
  const TravelTimeField f(sm, src);
  for (int x = 0; x < g.width; ++x) EXPECT_NEAR(f.time_at(Cell{x, 7}), x * 0.1 / 0.5, 1e-9);
}

TEST(TravelTimeField, UnknownCellsImpassableOrSlow) {
  const Grid2 g = make_grid(30, 5, 0.1);
  std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
  for (int y = 0; y < 5; ++y) occ[g.index({15, y})] = Occupancy::kUnknown;
  const TravelTimeField blocked(SpeedMap(g, occ), FieldSources{{}, {{0, 2}}});
  EXPECT_FALSE(std::isfinite(blocked.time_at(Cell{20, 2})));
  SpeedOptions so;
  so.unknown_passable = true;
  so.unknown_speed_mps = 0.25;
  const TravelTimeField slow(SpeedMap(g, occ, so), FieldSources{{}, {{0, 2}}});
  EXPECT_NEAR(slow.time_at(Cell{20, 2}), 19 * 0.1 + 0.1 / 0.25, 1e-9);
}

TEST(TravelTimeField, InflationBlocksNarrowGap) {
  const Grid2 g = make_grid(40, 41, 0.05);
  std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
  for (int y = 0; y < 41; ++y) {
    if (y < 18 || y > 22) occ[g.index({20, y})] = Occupancy::kOccupied;  // 5-cell (0.25 m) gap
  }
  const TravelTimeField open(SpeedMap(g, occ), FieldSources{{}, {{2, 20}}});
  EXPECT_TRUE(std::isfinite(open.time_at(Cell{38, 20})));
  SpeedOptions so;
  so.inflation_radius_m = 0.15;  // closes the 0.25 m gap
  const TravelTimeField closed(SpeedMap(g, occ, so), FieldSources{{}, {{2, 20}}});
  EXPECT_FALSE(std::isfinite(closed.time_at(Cell{38, 20})));
  EXPECT_FALSE(SpeedMap(g, occ, so).passable({22, 10}));  // within 0.15 m of the wall
  EXPECT_TRUE(SpeedMap(g, occ, so).passable({24, 10}));
}

// The inflated speeds against the definition: a cell is blocked when an occupied cell's centre
// lies within the radius of its centre, obstacles on the border included.
TEST(SpeedMap, InflationMatchesBruteForceUpToTheBorder) {
  for (int seq = 0; seq < 6; ++seq) {
    Rng rng(derive_seed(11, "speed-map-inflation", static_cast<std::uint64_t>(seq)));
    const int w = 12 + seq * 5, h = 30 - seq * 3;
    const Grid2 g = make_grid(w, h, 0.05);
    std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
    for (std::size_t i = 0; i < occ.size(); ++i) {
      const double u = uniform01(rng);
      occ[i] = u < 0.06 ? Occupancy::kOccupied : (u < 0.2 ? Occupancy::kUnknown : occ[i]);
    }
    for (int x = 0; x < w; x += 3) occ[g.index({x, 0})] = Occupancy::kOccupied;
    occ[g.index({w - 1, h - 1})] = Occupancy::kOccupied;
    SpeedOptions so;
    so.inflation_radius_m = 0.05 * (seq % 3 == 0 ? 0.0 : 1.5 + seq);
    so.nominal_speed_mps = 0.7;
    const SpeedMap sm(g, occ, so);
    const double r2 = std::pow(so.inflation_radius_m / g.resolution, 2) + 1e-9;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        bool blocked = false;
        for (int v = 0; v < h && !blocked; ++v)
          for (int u = 0; u < w && !blocked; ++u)
            blocked = occ[g.index({u, v})] == Occupancy::kOccupied &&
                      (u - x) * (u - x) + (v - y) * (v - y) <= r2;
        const bool unknown = occ[g.index({x, y})] == Occupancy::kUnknown;
        ASSERT_EQ(sm.speed_mps(Cell{x, y}), blocked || unknown ? 0.0 : 0.7)
            << "seq " << seq << " cell " << x << "," << y;
      }
    }
  }
}

// One obstacle at every cell in turn: its inflation disk, clipped at the border, is exactly the
// blocked set (no cell of another row gets it).
TEST(SpeedMap, InflationOfASingleObstacleAnywhere) {
  const int w = 17, h = 13;
  const Grid2 g = make_grid(w, h, 0.05);
  SpeedOptions so;
  so.inflation_radius_m = 0.16;  // 3.2 cells
  for (int oy = 0; oy < h; ++oy) {
    for (int ox = 0; ox < w; ++ox) {
      std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
      occ[g.index({ox, oy})] = Occupancy::kOccupied;
      const SpeedMap sm(g, occ, so);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const bool blocked = (x - ox) * (x - ox) + (y - oy) * (y - oy) <= 3.2 * 3.2;
          ASSERT_EQ(sm.passable({x, y}), !blocked)
              << "obstacle " << ox << "," << oy << " cell " << x << "," << y;
        }
      }
    }
  }
}

TEST(TravelTimeField, EarlyStopAtTimeBoundAndTargets) {
  const Grid2 g = make_grid(60, 60, 0.1);
  const SpeedMap sm = SpeedMap::all_free(g);
  const Eigen::Vector2d src = g.center_of({30, 30});
  const TravelTimeField full(sm, FieldSources{{src}, {}});
  TravelTimeOptions ob;
  ob.max_time_s = 1.0;
  TravelTimeField bounded(sm, FieldSources{{src}, {}}, ob);
  EXPECT_LT(bounded.reachable_cells(), full.reachable_cells());
  EXPECT_GT(bounded.narrow_band_size(), 0u);
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double tf = full.times()[i];
    const double tb = bounded.times()[i];
    if (tf <= 1.0) {
      EXPECT_EQ(tb, tf);
    } else {
      EXPECT_FALSE(std::isfinite(tb));
    }
  }
  bounded.extend_to(kInfiniteTime);  // resume from the stored band
  for (std::size_t i = 0; i < g.size(); ++i)
    EXPECT_NEAR(bounded.times()[i], full.times()[i], 1e-12);
  TravelTimeOptions ot;
  ot.stop_at_cells = {{35, 30}};
  const TravelTimeField targeted(sm, FieldSources{{src}, {}}, ot);
  EXPECT_NEAR(targeted.time_at(Cell{35, 30}), 0.5, 1e-12);
  EXPECT_LT(targeted.reachable_cells(), 200u);
}

TEST(TravelTimeField, BilinearQuery) {
  const Grid2 g = make_grid(20, 20, 0.1);
  FieldSources src;
  for (int y = 0; y < 20; ++y) src.cells.push_back({0, y});
  const TravelTimeField f(SpeedMap::all_free(g), src);
  // T = x-index * 0.1 is linear in x: bilinear is exact between centres.
  EXPECT_NEAR(f.time_at(Eigen::Vector2d(0.83, 0.51)), (0.83 - 0.05), 1e-12);
  EXPECT_FALSE(std::isfinite(f.time_at(Eigen::Vector2d(5.0, 0.5))));
}

TEST(TravelTimeField, PathEndsAtSourceAndAvoidsObstacles) {
  const Grid2 g = make_grid(60, 60, 0.1);
  std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
  for (int y = 0; y < 50; ++y)
    occ[g.index({30, y})] = Occupancy::kOccupied;  // wall with a gap on top
  const SpeedMap sm(g, occ);
  const Eigen::Vector2d src(1.03, 1.07);
  const TravelTimeField f(sm, FieldSources{{src}, {}});
  const Eigen::Vector2d start(5.04, 0.52);
  const auto path = f.path_from(start);
  ASSERT_TRUE(path.has_value());
  ASSERT_GE(path->size(), 3u);  // must bend around the wall end
  EXPECT_EQ((path->front() - start).norm(), 0.0);
  EXPECT_EQ((path->back() - src).norm(), 0.0);
  double length = 0.0;
  for (std::size_t k = 0; k + 1 < path->size(); ++k) {
    length += ((*path)[k + 1] - (*path)[k]).norm();
    for (const Cell& c : cells_on_segment(g, (*path)[k], (*path)[k + 1])) {
      ASSERT_TRUE(sm.passable(c)) << "segment " << k << " crosses an obstacle at " << c.x << ","
                                  << c.y;
    }
  }
  // The path is a geodesic: its length lies between the straight line and the field's time.
  const double t = f.time_at(start);
  EXPECT_GE(length, (start - src).norm());
  EXPECT_LE(length, t * 1.0 + 1e-9);
  EXPECT_GE(length, 0.9 * t);
  EXPECT_FALSE(f.path_from(Eigen::Vector2d(100.0, 0.0)).has_value());
}

// ---- Incremental update == fresh solve ----

struct Scenario {
  Grid2 grid;
  std::vector<Occupancy> occ;
};

void random_rect(Rng& rng, const Grid2& g, int max_size, int* x0, int* y0, int* w, int* h) {
  *w = 1 + static_cast<int>(uniform01(rng) * max_size);
  *h = 1 + static_cast<int>(uniform01(rng) * max_size);
  *x0 = static_cast<int>(uniform01(rng) * g.width);
  *y0 = static_cast<int>(uniform01(rng) * g.height);
}

void expect_equal_fields(const TravelTimeField& inc, const TravelTimeField& fresh,
                         const std::string& where) {
  const std::vector<double> a = inc.times(), b = fresh.times();
  double max_err = 0.0;
  std::size_t mismatched_reach = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isfinite(a[i]) != std::isfinite(b[i])) {
      ++mismatched_reach;
      continue;
    }
    if (std::isfinite(a[i])) max_err = std::max(max_err, std::abs(a[i] - b[i]));
  }
  ASSERT_EQ(mismatched_reach, 0u) << where;
  ASSERT_LE(max_err, 1e-6) << where;
}

TEST(TravelTimeField, IncrementalEqualsFreshOn500RandomSequences) {
  std::size_t invalidated = 0, reopened = 0;
  for (int seq = 0; seq < 500; ++seq) {
    Rng rng(derive_seed(7, "fmm-incremental", static_cast<std::uint64_t>(seq)));
    const int w = 40 + static_cast<int>(uniform01(rng) * 30);
    const int h = 40 + static_cast<int>(uniform01(rng) * 30);
    const Grid2 g = make_grid(w, h, 0.1);
    SpeedOptions so;
    so.inflation_radius_m = seq % 5 == 0 ? 0.15 : 0.0;
    so.unknown_passable = seq % 7 == 3;
    // Start: mostly unknown with a free room around the source, a few walls.
    std::vector<Occupancy> occ(g.size(), Occupancy::kUnknown);
    for (int y = h / 3; y < 2 * h / 3; ++y) {
      for (int x = w / 3; x < 2 * w / 3; ++x) occ[g.index({x, y})] = Occupancy::kFree;
    }
    SpeedMap sm(g, occ, so);
    FieldSources src;
    src.points.push_back(g.center_of({w / 2, h / 2}) + Eigen::Vector2d(0.013, -0.021));
    if (seq % 3 == 1) src.cells.push_back({w / 3, h / 3});
    TravelTimeOptions to;
    if (seq % 4 == 2) to.max_time_s = 1.0 + 3.0 * uniform01(rng);
    TravelTimeField field(sm, src, to);
    const int steps = 6;
    for (int step = 0; step < steps; ++step) {
      std::vector<SpeedMap::Change> changes;
      const double kind = uniform01(rng);
      int x0, y0, rw, rh;
      if (kind < 0.4) {  // growth: reveal free space (possibly opening shortcuts)
        random_rect(rng, g, 20, &x0, &y0, &rw, &rh);
        for (int y = y0; y < y0 + rh; ++y)
          for (int x = x0; x < x0 + rw; ++x) changes.push_back({{x, y}, Occupancy::kFree});
      } else if (kind < 0.75) {  // new wall (raises times)
        random_rect(rng, g, 1, &x0, &y0, &rw, &rh);
        const int len = 5 + static_cast<int>(uniform01(rng) * 25);
        const bool horiz = uniform01(rng) < 0.5;
        for (int k = 0; k < len; ++k)
          changes.push_back({horiz ? Cell{x0 + k, y0} : Cell{x0, y0 + k}, Occupancy::kOccupied});
      } else {  // mixed: carve a hole in something and block elsewhere
        random_rect(rng, g, 6, &x0, &y0, &rw, &rh);
        for (int y = y0; y < y0 + rh; ++y)
          for (int x = x0; x < x0 + rw; ++x) changes.push_back({{x, y}, Occupancy::kFree});
        random_rect(rng, g, 4, &x0, &y0, &rw, &rh);
        for (int y = y0; y < y0 + rh; ++y)
          for (int x = x0; x < x0 + rw; ++x)
            changes.push_back(
                {{x, y}, uniform01(rng) < 0.5 ? Occupancy::kOccupied : Occupancy::kUnknown});
      }
      std::vector<SpeedMap::Change> inside;
      for (const auto& c : changes) {
        if (g.contains(c.cell)) inside.push_back(c);
      }
      const std::vector<std::size_t> changed = sm.apply(inside);
      const bool affected = field.affected_by(changed);
      const std::vector<double> before = field.times();
      const FieldUpdateStats st = field.update(sm, changed);
      invalidated += st.invalidated_cells;
      reopened += st.reopened_cells;
      const TravelTimeField fresh(sm, src, to);
      expect_equal_fields(field, fresh,
                          "sequence " + std::to_string(seq) + " step " + std::to_string(step));
      if (!affected) {
        ASSERT_EQ(field.times(), before) << "affected_by() said no";
      }
    }
  }
  // Both kinds of repair were exercised.
  EXPECT_GT(invalidated, 1000u);
  EXPECT_GT(reopened, 100u);
}

TEST(TravelTimeField, ShortcutLowersFrozenTimesAndWallRaisesThem) {
  const Grid2 g = make_grid(50, 50, 0.1);
  std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
  for (int y = 0; y < 45; ++y) occ[g.index({25, y})] = Occupancy::kOccupied;
  SpeedMap sm(g, occ);
  const FieldSources src{{g.center_of({5, 5})}, {}};
  TravelTimeField f(sm, src);
  const double before = f.time_at(Cell{45, 5});
  // Open a door low in the wall: a shortcut.
  std::vector<SpeedMap::Change> door;
  for (int y = 3; y < 8; ++y) door.push_back({{25, y}, Occupancy::kFree});
  FieldUpdateStats st = f.update(sm, sm.apply(door));
  EXPECT_GT(st.reopened_cells, 0u);
  const double after = f.time_at(Cell{45, 5});
  EXPECT_LT(after, before - 2.0);
  EXPECT_NEAR(after, TravelTimeField(sm, src).time_at(Cell{45, 5}), 1e-9);
  // Close it again: times rise back.
  std::vector<SpeedMap::Change> close;
  for (int y = 3; y < 8; ++y) close.push_back({{25, y}, Occupancy::kOccupied});
  st = f.update(sm, sm.apply(close));
  EXPECT_GT(st.invalidated_cells, 0u);
  EXPECT_NEAR(f.time_at(Cell{45, 5}), before, 1e-9);
}

}  // namespace
}  // namespace coseek::geometry
