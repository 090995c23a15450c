#include "coseek/mapping/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>

#include "coseek/geometry/error.hpp"
#include "coseek/mapping/ray_traversal.hpp"

namespace coseek::mapping {
namespace {

float logit(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

constexpr std::uint8_t kBeamIgnored = 0, kBeamHit = 1, kBeamClear = 2;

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
  states_.assign(grid_.size(), static_cast<std::uint8_t>(CellState::kUnknown));
  stamp_.assign(grid_.size(), 0);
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
}

bool OccupancyGrid::grow_to_cover(const Eigen::Vector2d& min, const Eigen::Vector2d& max,
                                  double margin_m) {
  const double res = grid_.resolution;
  if (grid_.width == 0 || grid_.height == 0) {
    grid_ = geometry::Grid2::covering(min - Eigen::Vector2d::Constant(margin_m),
                                      max + Eigen::Vector2d::Constant(margin_m), res);
    log_odds_.assign(grid_.size(), 0.f);
    states_.assign(grid_.size(), static_cast<std::uint8_t>(CellState::kUnknown));
    stamp_.assign(grid_.size(), 0);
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
  std::vector<std::uint8_t> st(g.size(), static_cast<std::uint8_t>(CellState::kUnknown));
  std::vector<std::uint32_t> sp(g.size(), 0);
  for (int y = 0; y < grid_.height; ++y) {
    const std::size_t src = static_cast<std::size_t>(y) * grid_.width;
    const std::size_t dst = static_cast<std::size_t>(y + add_bottom) * g.width + add_left;
    std::copy_n(log_odds_.begin() + src, grid_.width, lo_odds.begin() + dst);
    std::copy_n(states_.begin() + src, grid_.width, st.begin() + dst);
    std::copy_n(stamp_.begin() + src, grid_.width, sp.begin() + dst);
  }
  grid_ = g;
  log_odds_.swap(lo_odds);
  states_.swap(st);
  stamp_.swap(sp);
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
  float l =
      old == static_cast<std::uint8_t>(CellState::kUnknown) ? delta : log_odds_[index] + delta;
  l = std::min(std::max(l, min_), max_);
  log_odds_[index] = l;
  const std::uint8_t now =
      static_cast<std::uint8_t>(l >= occupied_ ? CellState::kOccupied : CellState::kFree);
  states_[index] = now;
  if (now != old) {
    changed_.push_back(index);
    const int w = grid_.width;
    changed_box_.add(geometry::Cell{static_cast<int>(index % w), static_cast<int>(index / w)});
  }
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

  ++scan_counter_;
  if (scan_counter_ == 0) {  // wrapped: restart the stamps
    std::fill(stamp_.begin(), stamp_.end(), 0);
    scan_counter_ = 1;
  }
  const std::uint32_t stamp = scan_counter_;
  const unsigned w = static_cast<unsigned>(grid_.width), h = static_cast<unsigned>(grid_.height);
  std::size_t updated = 0;
  // Hits first: they take precedence over misses of the same scan.
  for (std::size_t i = 0; i < n; ++i) {
    if (kind_scratch_[i] != kBeamHit) continue;
    const geometry::Cell c = grid_.cell_of(end_scratch_[i]);
    if (static_cast<unsigned>(c.x) >= w || static_cast<unsigned>(c.y) >= h) continue;
    const std::uint32_t idx = static_cast<std::uint32_t>(c.y) * w + static_cast<unsigned>(c.x);
    if (stamp_[idx] == stamp) continue;
    stamp_[idx] = stamp;
    update_cell(idx, hit_);
    ++updated;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (kind_scratch_[i] == kBeamIgnored) continue;
    const geometry::Cell end = grid_.cell_of(end_scratch_[i]);
    traverse_ray(grid_, origin, end_scratch_[i], [&](const geometry::Cell& c) {
      if (c == end) return false;  // the end cell: a hit (done above) or the range limit
      if (static_cast<unsigned>(c.x) >= w || static_cast<unsigned>(c.y) >= h) return true;
      const std::uint32_t idx = static_cast<std::uint32_t>(c.y) * w + static_cast<unsigned>(c.x);
      if (stamp_[idx] != stamp) {
        stamp_[idx] = stamp;
        update_cell(idx, miss_);
        ++updated;
      }
      return true;
    });
  }
  result.changed = changed_box_;
  result.cells_updated = updated;
  return result;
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
