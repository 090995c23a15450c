#include "coseek/mapping/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coseek/geometry/error.hpp"
#include "coseek/mapping/ray_traversal.hpp"

namespace coseek::mapping {
namespace {

float logit(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

constexpr std::uint8_t kBeamIgnored = 0, kBeamHit = 1, kBeamClear = 2;
constexpr std::uint8_t kUnknownByte = static_cast<std::uint8_t>(CellState::kUnknown);
constexpr std::uint8_t kFreeByte = static_cast<std::uint8_t>(CellState::kFree);
constexpr std::uint8_t kOccupiedByte = static_cast<std::uint8_t>(CellState::kOccupied);

}  // namespace

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& options) : options_(options) {
  if (!(options.resolution_m > 0.0)) throw Error("occupancy grid: resolution must be positive");
  grid_.resolution = options.resolution_m;
  grid_.width = 0;
  grid_.height = 0;
  hit_ = logit(options.prob_hit);
  miss_ = logit(options.prob_miss);
  min_ = logit(options.clamp_min);
  max_ = logit(options.clamp_max);
  occupied_ = logit(options.occupied_prob);
}

OccupancyGrid::OccupancyGrid(const geometry::Grid2& grid, const OccupancyGridOptions& options)
    : OccupancyGrid(options) {
  grid_ = grid;
  options_.resolution_m = grid.resolution;
  log_odds_.assign(grid_.size(), 0.f);
  visit_.assign(grid_.size(), 0);
  states_.assign(grid_.size(), static_cast<std::uint8_t>(CellState::kUnknown));
}

double OccupancyGrid::probability(const geometry::Cell& c) const {
  const std::size_t i = grid_.index(c);
  if (states_[i] == static_cast<std::uint8_t>(CellState::kUnknown)) return 0.5;
  return 1.0 / (1.0 + std::exp(-static_cast<double>(log_odds_[i])));
}

void OccupancyGrid::set_state(const geometry::Cell& c, CellState s) {
  const std::size_t i = grid_.index(c);
  states_[i] = static_cast<std::uint8_t>(s);
  log_odds_[i] = s == CellState::kOccupied ? max_ : (s == CellState::kFree ? min_ : 0.f);
  visit_[i] = static_cast<std::uint8_t>((visit_[i] & 0xfe) | (s == CellState::kFree ? 1 : 0));
}

bool OccupancyGrid::grow_to_cover(const Eigen::Vector2d& min, const Eigen::Vector2d& max,
                                  double margin_m) {
  const double res = grid_.resolution;
  if (grid_.width == 0 || grid_.height == 0) {
    grid_ = geometry::Grid2::covering(min - Eigen::Vector2d::Constant(margin_m),
                                      max + Eigen::Vector2d::Constant(margin_m), res);
    log_odds_.assign(grid_.size(), 0.f);
    visit_.assign(grid_.size(), 0);
    states_.assign(grid_.size(), static_cast<std::uint8_t>(CellState::kUnknown));
    return true;
  }
  const Eigen::Vector2d lo = grid_.min_corner(), hi = grid_.max_corner();
  // Whole cells added on each side (0 when already covered).
  auto cells_below = [&](double want, double have) {
    return want >= have ? 0 : static_cast<int>(std::ceil((have - want + margin_m) / res));
  };
  auto cells_above = [&](double want, double have) {
    return want < have ? 0 : static_cast<int>(std::ceil((want - have + margin_m) / res)) + 1;
  };
  const int add_left = cells_below(min.x(), lo.x()), add_bottom = cells_below(min.y(), lo.y());
  const int add_right = cells_above(max.x(), hi.x()), add_top = cells_above(max.y(), hi.y());
  if (add_left == 0 && add_bottom == 0 && add_right == 0 && add_top == 0) return false;
  geometry::Grid2 g = grid_;
  g.origin_x -= add_left * res;
  g.origin_y -= add_bottom * res;
  g.width += add_left + add_right;
  g.height += add_bottom + add_top;
  std::vector<float> lo_odds(g.size(), 0.f);
  std::vector<std::uint8_t> sp(g.size(), 0);
  std::vector<std::uint8_t> st(g.size(), static_cast<std::uint8_t>(CellState::kUnknown));
  for (int y = 0; y < grid_.height; ++y) {
    const std::size_t src = static_cast<std::size_t>(y) * grid_.width;
    const std::size_t dst = static_cast<std::size_t>(y + add_bottom) * g.width + add_left;
    std::copy_n(log_odds_.begin() + src, grid_.width, lo_odds.begin() + dst);
    std::copy_n(visit_.begin() + src, grid_.width, sp.begin() + dst);
    std::copy_n(states_.begin() + src, grid_.width, st.begin() + dst);
  }
  grid_ = g;
  log_odds_.swap(lo_odds);
  visit_.swap(sp);
  states_.swap(st);
  return true;
}

void OccupancyGrid::ensure_direction_table(const LaserScan& scan) {
  if (cos_.size() == scan.ranges_m.size() && table_angle_min_ == scan.angle_min_rad &&
      table_increment_ == scan.angle_increment_rad) {
    return;
  }
  const std::size_t n = scan.ranges_m.size();
  cos_.resize(n);
  sin_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cos_[i] = std::cos(scan.bearing(i));
    sin_[i] = std::sin(scan.bearing(i));
  }
  table_angle_min_ = scan.angle_min_rad;
  table_increment_ = scan.angle_increment_rad;
}

inline void OccupancyGrid::update_cell(std::uint32_t index, float delta) {
  const std::uint8_t old = states_[index];
  float l = old == kUnknownByte ? delta : log_odds_[index] + delta;
  l = std::min(std::max(l, min_), max_);
  log_odds_[index] = l;
  visit_[index] = static_cast<std::uint8_t>((visit_[index] & 0xfe) | (l == min_ ? 1 : 0));
  const std::uint8_t now = l >= occupied_ ? kOccupiedByte : kFreeByte;
  if (now != old) {
    states_[index] = now;
    record_change(index);
  }
}

void OccupancyGrid::record_change(std::uint32_t index) {
  changed_.push_back(index);
  const unsigned w = static_cast<unsigned>(grid_.width);
  changed_box_.add(geometry::Cell{static_cast<int>(index % w), static_cast<int>(index / w)});
}

ScanUpdate OccupancyGrid::integrate(const LaserScan& scan) {
  ScanUpdate result;
  changed_.clear();
  changed_box_ = CellBox{};
  ensure_direction_table(scan);
  const std::size_t n = scan.ranges_m.size();
  const geometry::Pose2& pose = scan.world_T_laser;
  const Eigen::Vector2d origin = pose.position();
  const double cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
  end_scratch_.resize(n);
  kind_scratch_.resize(n);
  Eigen::Vector2d lo = origin, hi = origin;
  for (std::size_t i = 0; i < n; ++i) {
    const float r = scan.ranges_m[i];
    double range = 0.0;
    if (std::isnan(r) || r < scan.range_min_m) {
      kind_scratch_[i] = kBeamIgnored;
      ++result.beams_ignored;
      continue;
    }
    if (r <= scan.range_max_m) {
      kind_scratch_[i] = kBeamHit;
      range = r;
    } else {
      kind_scratch_[i] = kBeamClear;
      range = scan.range_max_m;
    }
    ++result.beams_used;
    const double dx = cy * cos_[i] - sy * sin_[i], dy = sy * cos_[i] + cy * sin_[i];
    const Eigen::Vector2d end(origin.x() + range * dx, origin.y() + range * dy);
    end_scratch_[i] = end;
    lo = lo.cwiseMin(end);
    hi = hi.cwiseMax(end);
  }
  if (options_.grow_on_demand) {
    result.grew = grow_to_cover(lo, hi, options_.grow_margin_m);
  } else if (grid_.width == 0) {
    throw Error("occupancy grid: no bounds and grow_on_demand is off");
  }

  if (scan_counter_ == 127) {  // wrap: restart the counters
    for (std::uint8_t& v : visit_) v &= 1;
    scan_counter_ = 0;
  }
  const std::uint8_t stamp = static_cast<std::uint8_t>(++scan_counter_ << 1);
  const unsigned w = static_cast<unsigned>(grid_.width), h = static_cast<unsigned>(grid_.height);
  std::size_t updated = 0;
  auto inside = [&](const geometry::Cell& c) {
    return static_cast<unsigned>(c.x) < w && static_cast<unsigned>(c.y) < h;
  };
  // Hits first: they take precedence over misses of the same scan.
  for (std::size_t i = 0; i < n; ++i) {
    if (kind_scratch_[i] != kBeamHit) continue;
    const geometry::Cell c = grid_.cell_of(end_scratch_[i]);
    if (!inside(c)) continue;
    const std::uint32_t idx = static_cast<std::uint32_t>(c.y) * w + static_cast<unsigned>(c.x);
    if ((visit_[idx] & 0xfe) == stamp) continue;
    visit_[idx] = static_cast<std::uint8_t>(stamp | (visit_[idx] & 1));
    update_cell(idx, hit_);
    ++updated;
  }
  std::uint8_t* const visits = visit_.data();
  walks_.clear();
  long start_idx = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (kind_scratch_[i] == kBeamIgnored) continue;
    const geometry::Cell end = grid_.cell_of(end_scratch_[i]);
    RayWalk rw;
    if (!make_ray_walk(grid_, origin, end_scratch_[i], rw) || !inside(rw.start) ||
        !inside(rw.end) || !(rw.end == end)) {
      // Partly outside the grid: the general traversal with a bounds check per cell.
      traverse_ray(grid_, origin, end_scratch_[i], [&](const geometry::Cell& c) {
        if (c == end) return false;  // the end cell: a hit (done above) or the range limit
        if (!inside(c)) return true;
        const std::uint32_t idx = static_cast<std::uint32_t>(c.y) * w + static_cast<unsigned>(c.x);
        if ((visits[idx] & 0xfe) != stamp) {
          visits[idx] = static_cast<std::uint8_t>(stamp | (visits[idx] & 1));
          update_cell(idx, miss_);
          ++updated;
        }
        return true;
      });
      continue;
    }
    // Both end cells inside: so is every cell between them. The end cell is excluded.
    if (rw.left_x + rw.left_y == 0) continue;
    start_idx = static_cast<long>(rw.start.y) * static_cast<long>(w) + rw.start.x;
    BeamWalk bw;
    bw.step_x = rw.step_x;
    bw.step_y = static_cast<long>(rw.step_y) * static_cast<long>(w);
    bw.left_x = rw.left_x;
    bw.left_y = rw.left_y;
    bw.e = rw.e;
    bw.de_x = rw.de_x;
    bw.de_y = rw.de_y;
    walks_.push_back(bw);
  }
  if (!walks_.empty()) updated += walk_misses(start_idx, stamp);
  result.changed = changed_box_;
  result.cells_updated = updated;
  return result;
}

// Misses along the prepared walks (traverse_ray's integer stepping on cell indices). Beams are
// traversed kLanes at a time, interleaved: one step of a beam depends on its previous step, so
// independent beams side by side keep the core busy. A cell is updated by whichever beam reaches it
// first; every update is the same miss, so the result does not depend on that order.
std::size_t OccupancyGrid::walk_misses(long start_idx, std::uint8_t stamp) {
  constexpr int kLanes = 4;
  std::uint8_t* const visits = visit_.data();
  std::uint8_t* const states = states_.data();
  float* const log_odds = log_odds_.data();
  // Locals only in the loops: byte stores may alias members, locals they cannot.
  const float miss = miss_, lo_min = min_, occ = occupied_;
  const std::uint8_t sat_stamp = static_cast<std::uint8_t>(stamp | 1);
  std::size_t updated = 0;
  auto visit = [&](long idx) {
    const std::uint8_t v = visits[idx];
    if ((v & 0xfe) == stamp) return;
    ++updated;
    if (v & 1) {  // at the lower clamp: the miss changes nothing
      visits[idx] = sat_stamp;
      return;
    }
    const std::uint8_t old = states[idx];
    float l = (old == kUnknownByte ? 0.f : log_odds[idx]) + miss;
    l = l < lo_min ? lo_min : l;  // a miss only lowers the log-odds
    log_odds[idx] = l;
    visits[idx] = l == lo_min ? sat_stamp : stamp;
    const std::uint8_t now = l >= occ ? kOccupiedByte : kFreeByte;
    if (now != old) {
      states[idx] = now;
      record_change(static_cast<std::uint32_t>(idx));
    }
  };
  struct Lane {
    long idx, step_x, step_y;
    int left_x, left_y;
    std::int64_t e, de_x, de_y;
  };
  auto load = [&](Lane& lane, const BeamWalk& b) {
    lane = Lane{start_idx, b.step_x, b.step_y, b.left_x, b.left_y, b.e, b.de_x, b.de_y};
  };
  // Branch-free step (the axis choice is unpredictable); an exhausted axis is never chosen.
  auto step = [](Lane& l) {
    const bool sx = (l.left_y == 0) | ((l.left_x != 0) & (l.e >= 0));
    const long mask = -static_cast<long>(sx);
    l.idx += (l.step_x & mask) | (l.step_y & ~mask);
    l.left_x -= sx;
    l.left_y -= !sx;
    l.e += sx ? -l.de_x : l.de_y;
  };
  const std::size_t count = walks_.size();
  std::size_t next = 0;
  Lane lanes[kLanes];
  if (count >= static_cast<std::size_t>(kLanes)) {
    for (int j = 0; j < kLanes; ++j) load(lanes[j], walks_[next++]);
    for (;;) {
      int m = lanes[0].left_x + lanes[0].left_y;
      for (int j = 1; j < kLanes; ++j) m = std::min(m, lanes[j].left_x + lanes[j].left_y);
      for (int s = 0; s < m; ++s) {
        for (int j = 0; j < kLanes; ++j) {
          visit(lanes[j].idx);
          step(lanes[j]);
        }
      }
      // Refill the lanes whose beam ended; stop when a lane finds no beam left.
      bool refilled = true;
      for (int j = 0; j < kLanes && refilled; ++j) {
        if (lanes[j].left_x + lanes[j].left_y > 0) continue;
        refilled = next < count;
        if (refilled) load(lanes[j], walks_[next++]);
      }
      if (!refilled) break;
    }
    // Finish the lanes still walking, one at a time.
    for (int j = 0; j < kLanes; ++j) {
      for (int k = lanes[j].left_x + lanes[j].left_y; k > 0; --k) {
        visit(lanes[j].idx);
        step(lanes[j]);
      }
    }
  }
  for (; next < count; ++next) {
    Lane lane;
    load(lane, walks_[next]);
    for (int k = lane.left_x + lane.left_y; k > 0; --k) {
      visit(lane.idx);
      step(lane);
    }
  }
  return updated;
}

MapFile OccupancyGrid::to_map_file(const MapFileOptions& options) const {
  std::vector<CellState> st(grid_.size());
  std::vector<float> occ(grid_.size());
  for (std::size_t i = 0; i < grid_.size(); ++i) {
    st[i] = static_cast<CellState>(states_[i]);
    occ[i] = st[i] == CellState::kUnknown
                 ? 0.5f
                 : static_cast<float>(1.0 / (1.0 + std::exp(-static_cast<double>(log_odds_[i]))));
  }
  MapFileOptions o = options;
  return make_map_file(grid_, std::move(st), std::move(occ), o);
}

}  // namespace coseek::mapping
