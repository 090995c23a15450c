// With crop_to_passable a field's arrays cover only the box of passable cells, sources and
// targets: the times, the paths and the incremental update are bit for bit those of arrays
// covering the whole grid.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "coseek/core/random.hpp"
#include "coseek/geometry/travel_time_field.hpp"

namespace coseek::geometry {
namespace {

Grid2 make_grid(int w, int h) {
  Grid2 g;
  g.resolution = 0.05;
  g.width = w;
  g.height = h;
  return g;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// A cluttered region (rows and columns [x0, x1) x [y0, y1)) in an otherwise blocked grid
// (unknown, or occupied with unknown cells in the region when unknown cells are passable), and
// the same map with a free cell in each corner of the grid, walled off: its passable box is the
// whole grid, the region's travel times are the same.
struct Maps {
  Grid2 grid;
  std::vector<Occupancy> region;
  std::vector<Occupancy> corners;
};

Maps random_maps(Rng& rng, int w, int h, double clutter, bool unknown_passable = false) {
  Maps m;
  m.grid = make_grid(w, h);
  m.region.assign(m.grid.size(), unknown_passable ? Occupancy::kOccupied : Occupancy::kUnknown);
  const int x0 = 5 + static_cast<int>(uniform01(rng) * 10),
            y0 = 5 + static_cast<int>(uniform01(rng) * 10);
  const int x1 = w - 5 - static_cast<int>(uniform01(rng) * 10);
  const int y1 = h - 5 - static_cast<int>(uniform01(rng) * 10);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const double u = uniform01(rng);
      m.region[m.grid.index({x, y})] = u < clutter ? Occupancy::kOccupied
                                       : unknown_passable && u < clutter + 0.2 ? Occupancy::kUnknown
                                                                               : Occupancy::kFree;
    }
  }
  m.corners = m.region;
  for (const Cell& c : {Cell{0, 0}, Cell{w - 1, 0}, Cell{0, h - 1}, Cell{w - 1, h - 1}}) {
    m.corners[m.grid.index(c)] = Occupancy::kFree;
  }
  return m;
}

void expect_same_field(const TravelTimeField& a, const TravelTimeField& b, const Grid2& g) {
  const std::vector<double> ta = a.times(), tb = b.times();
  ASSERT_EQ(ta.size(), tb.size());
  std::size_t different = 0;
  for (std::size_t i = 0; i < ta.size(); ++i) {
    const Cell c = g.cell_at(i);
    const bool corner = (c.x == 0 || c.x == g.width - 1) && (c.y == 0 || c.y == g.height - 1);
    if (!corner && !same_bits(ta[i], tb[i])) ++different;
  }
  EXPECT_EQ(different, 0u);
  EXPECT_EQ(a.reachable_cells(), b.reachable_cells());
}

TEST(TravelTimeFieldBox, PassableBoundsFollowChanges) {
  Rng rng(derive_seed(7, "passable-bounds"));
  const Grid2 g = make_grid(40, 30);
  std::vector<Occupancy> occ(g.size(), Occupancy::kUnknown);
  SpeedOptions so;
  so.inflation_radius_m = 0.06;  // one cell: occupied cells block their neighbours too
  SpeedMap sm(g, occ, so);
  Cell lo, hi;
  EXPECT_FALSE(sm.passable_bounds(&lo, &hi));
  for (int step = 0; step < 200; ++step) {
    std::vector<SpeedMap::Change> changes;
    for (int k = 0; k < 5; ++k) {
      const Cell c{static_cast<int>(uniform01(rng) * g.width),
                   static_cast<int>(uniform01(rng) * g.height)};
      const double u = uniform01(rng);
      changes.push_back({c, u < 0.5   ? Occupancy::kFree
                            : u < 0.8 ? Occupancy::kUnknown
                                      : Occupancy::kOccupied});
    }
    (void)sm.apply(changes);
    bool any = false;
    Cell want_lo{g.width, g.height}, want_hi{-1, -1};
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        if (!sm.passable({x, y})) continue;
        any = true;
        want_lo = {std::min(want_lo.x, x), std::min(want_lo.y, y)};
        want_hi = {std::max(want_hi.x, x), std::max(want_hi.y, y)};
      }
    }
    ASSERT_EQ(sm.passable_bounds(&lo, &hi), any) << "step " << step;
    if (any) {
      EXPECT_EQ(lo, want_lo) << "step " << step;
      EXPECT_EQ(hi, want_hi) << "step " << step;
    }
  }
}

TEST(TravelTimeFieldBox, SameTimesAndPathsAsOverTheWholeGrid) {
  Rng rng(derive_seed(11, "box-fields"));
  for (int trial = 0; trial < 24; ++trial) {
    const Maps m =
        random_maps(rng, 70 + trial, 60 + 2 * trial, 0.05 + 0.01 * trial, trial % 3 == 2);
    SpeedOptions so;
    if (trial % 3 == 1) so.inflation_radius_m = 0.06;
    if (trial % 3 == 2) {
      so.unknown_passable = true;  // two speeds: the palette path
      so.unknown_speed_mps = 0.4;
    }
    const SpeedMap region(m.grid, m.region, so), whole(m.grid, m.corners, so);
    // Sources: a point, a blocked outline (a desk's) or free cells; bounded and targeted solves.
    FieldSources src;
    TravelTimeOptions to;
    const Cell c{m.grid.width / 2, m.grid.height / 2};
    if (trial % 4 == 0) src.points.push_back(m.grid.center_of(c));
    if (trial % 4 == 1) {
      for (int d = -3; d <= 3; ++d) src.cells.push_back({c.x + d, c.y - 3});
    }
    if (trial % 4 == 2) src.cells = {{c.x - 6, c.y}, {c.x + 6, c.y + 2}};
    if (trial % 4 == 3) {
      src.points.push_back(m.grid.center_of({c.x - 8, c.y}));
      to.stop_at_cells = {{c.x + 10, c.y + 5}};
    }
    if (trial % 5 == 4) to.max_time_s = 1.0;
    if (trial % 6 == 5) to.order = 2;
    TravelTimeOptions cropped = to;
    cropped.crop_to_passable = true;
    const TravelTimeField a(region, src, cropped), b(whole, src, to);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expect_same_field(a, b, m.grid);
    for (int k = 0; k < 10; ++k) {
      const Eigen::Vector2d p{uniform01(rng) * m.grid.width * m.grid.resolution,
                              uniform01(rng) * m.grid.height * m.grid.resolution};
      EXPECT_TRUE(same_bits(a.time_at(p), b.time_at(p)));
      const auto pa = a.path_from(p), pb = b.path_from(p);
      ASSERT_EQ(pa.has_value(), pb.has_value());
      if (pa) EXPECT_EQ(*pa, *pb);
    }
  }
}

TEST(TravelTimeFieldBox, UpdateBeyondTheBoxEqualsUpdateOverTheWholeGrid) {
  Rng rng(derive_seed(13, "box-update"));
  for (int trial = 0; trial < 12; ++trial) {
    const Maps m = random_maps(rng, 60, 50, 0.1);
    SpeedMap region(m.grid, m.region), whole(m.grid, m.corners);
    const FieldSources src{{m.grid.center_of({m.grid.width / 2, m.grid.height / 2})}, {}};
    TravelTimeOptions cropped;
    cropped.crop_to_passable = true;
    TravelTimeField a(region, src, cropped), b(whole, src);
    // Free space revealed across the region's edge (outside a's box), then a wall inside it.
    std::vector<SpeedMap::Change> reveal;
    const int y = 10 + static_cast<int>(uniform01(rng) * 30);
    for (int x = 0; x < m.grid.width - 1; ++x) reveal.push_back({{x, y}, Occupancy::kFree});
    std::vector<SpeedMap::Change> wall;
    for (int x = 20; x < 40; ++x) wall.push_back({{x, y + 3}, Occupancy::kOccupied});
    for (const auto* changes : {&reveal, &wall}) {
      const FieldUpdateStats sa = a.update(region, region.apply(*changes));
      const FieldUpdateStats sb = b.update(whole, whole.apply(*changes));
      EXPECT_EQ(sa.changed_cells, sb.changed_cells);
      EXPECT_EQ(sa.invalidated_cells, sb.invalidated_cells);
      SCOPED_TRACE("trial " + std::to_string(trial));
      expect_same_field(a, b, m.grid);
      // And, as every update, a fresh solve up to rounding.
      const TravelTimeField fresh(region, src);
      const std::vector<double> ta = a.times(), tf = fresh.times();
      for (std::size_t i = 0; i < ta.size(); ++i) {
        if (std::isinf(tf[i])) {
          EXPECT_TRUE(std::isinf(ta[i]));
        } else {
          EXPECT_NEAR(ta[i], tf[i], 1e-6);
        }
      }
    }
  }
}

// A bounded solve that matches the unbounded one: every time up to the bound bit for bit, none
// beyond; extending it reaches every cell (up to rounding, as the heap-ordered continuation).
TEST(TravelTimeFieldBox, BoundedSolveMatchesTheUnboundedOne) {
  Rng rng(derive_seed(17, "bounded-uniform"));
  for (int trial = 0; trial < 12; ++trial) {
    const Maps m = random_maps(rng, 80, 70, 0.15);
    const SpeedMap sm(m.grid, m.region);
    FieldSources src;
    const Cell c{m.grid.width / 2, m.grid.height / 2};
    if (trial % 2 == 0) {
      src.points.push_back(m.grid.center_of(c) + Eigen::Vector2d(0.01, -0.02));
    } else {
      for (int d = -4; d <= 4; ++d) {
        if (sm.passable({c.x + d, c.y})) src.cells.push_back({c.x + d, c.y});
      }
    }
    if (!sm.passable(c) && src.cells.empty()) continue;
    TravelTimeOptions to;
    to.max_time_s = 0.3 + 0.1 * trial;
    to.match_unbounded = true;
    to.crop_to_passable = trial % 2 == 1;
    const TravelTimeField full(sm, src);
    TravelTimeField bounded(sm, src, to);
    const std::vector<double> tf = full.times(), tb = bounded.times();
    std::size_t within = 0;
    for (std::size_t i = 0; i < tf.size(); ++i) {
      if (tf[i] <= to.max_time_s) {
        ++within;
        EXPECT_TRUE(same_bits(tb[i], tf[i])) << "trial " << trial << " cell " << i;
      } else {
        EXPECT_FALSE(std::isfinite(tb[i])) << "trial " << trial << " cell " << i;
      }
    }
    EXPECT_GT(within, 0u);
    EXPECT_LT(bounded.reachable_cells(), full.reachable_cells());
    bounded.extend_to(kInfiniteTime);
    const std::vector<double> te = bounded.times();
    for (std::size_t i = 0; i < tf.size(); ++i) {
      ASSERT_EQ(std::isfinite(te[i]), std::isfinite(tf[i])) << "trial " << trial << " cell " << i;
      if (std::isfinite(tf[i])) EXPECT_NEAR(te[i], tf[i], 1e-9 * (1.0 + tf[i]));
    }
  }
}

}  // namespace
}  // namespace coseek::geometry
