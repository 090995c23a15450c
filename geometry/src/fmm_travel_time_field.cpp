// The Fast Marching Method (thesis 3.2) with incremental resume. Layout: flat padded arrays
// (kPad blocked cells around the grid, so neighbour offsets need no bounds checks), a binary
// heap of (time, cell) with stored positions for decrease-key. t_ holds frozen times only
// (inf elsewhere), so the upwind solve reads neighbours without looking at their state.
//
// Incremental update (docs/fmm.md): cells that became slower invalidate every cell reachable
// from them along strictly increasing old times (a superset of their upwind dependents); those
// are reset to Unknown and re-marched from the still-valid region. Cells that became faster are
// re-solved and, with every cell whose re-solve would lower its frozen time, re-opened into the
// band; the march then runs with re-opening enabled until it is a fixed point of the upwind
// equations, which is unique and therefore equal to a fresh solve.

#include <algorithm>
#include <cmath>
#include <utility>

#include "coseek/geometry/error.hpp"
#include "coseek/geometry/grid_ray.hpp"
#include "coseek/geometry/travel_time_field.hpp"

namespace coseek::geometry {
namespace {
constexpr double kInf = kInfiniteTime;
// Relative margin below which a re-solve is not a lowering (floating-point noise).
constexpr double kReopenTolerance = 1e-12;
}  // namespace

TravelTimeField::TravelTimeField(const SpeedMap& speeds, FieldSources sources,
                                 TravelTimeOptions options)
    : grid_(speeds.grid()), options_(std::move(options)), sources_(std::move(sources)) {
  if (options_.order != 1 && options_.order != 2) {
    throw Error("travel time field: order must be 1 or 2, got " + std::to_string(options_.order));
  }
  if (std::isnan(options_.max_time_s)) throw Error("travel time field: max_time_s is NaN");
  stride_ = grid_.width + 2 * kPad;
  const std::size_t n = static_cast<std::size_t>(stride_) * (grid_.height + 2 * kPad);
  t_.assign(n, kInf);
  slowness_.assign(n, kInf);
  source_t_.assign(n, -1.0);
  state_.assign(n, kBlocked);
  heap_pos_.assign(n, -1);
  heap_.reserve(4096);
  const std::vector<double>& sp = speeds.speeds();
  for (int y = 0; y < grid_.height; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * grid_.width;
    std::int32_t pi = padded({0, y});
    for (int x = 0; x < grid_.width; ++x, ++pi) {
      const double s = sp[row + x];
      if (s > 0.0) {
        slowness_[pi] = grid_.resolution / s;
        state_[pi] = kUnknown;
      }
    }
  }
  initialise();
}

void TravelTimeField::initialise() {
  seed_sources();
  for (const Cell& c : options_.stop_at_cells) {
    if (!grid_.contains(c)) continue;
    if (target_flag_.empty()) target_flag_.assign(t_.size(), 0);
    if (!target_flag_[padded(c)]) targets_.push_back(padded(c));
    target_flag_[padded(c)] = 1;
  }
  march(false, -kInf);
}

void TravelTimeField::seed_sources() {
  const double nominal_slowness = [&] {
    double best = kInf;
    for (double s : slowness_) best = std::min(best, s);
    return std::isfinite(best) ? best : grid_.resolution;
  }();
  auto seed = [&](const Cell& c, double t) {
    if (!grid_.contains(c)) return;
    const std::int32_t i = padded(c);
    if (source_t_[i] < 0.0 || t < source_t_[i]) source_t_[i] = t;
  };
  for (const Eigen::Vector2d& p : sources_.points) {
    const Cell c = grid_.cell_of(p);
    if (!grid_.contains(c)) continue;
    const std::int32_t i = padded(c);
    const double slow = std::isfinite(slowness_[i]) ? slowness_[i] : nominal_slowness;
    seed(c, (p - grid_.center_of(c)).norm() / grid_.resolution * slow);
  }
  for (const Cell& c : sources_.cells) seed(c, 0.0);
  // Sources are frozen from the start and never change; their neighbours enter the band.
  std::vector<std::int32_t> srcs;
  for (int y = 0; y < grid_.height; ++y) {
    for (int x = 0; x < grid_.width; ++x) {
      const std::int32_t i = padded({x, y});
      if (source_t_[i] >= 0.0) srcs.push_back(i);
    }
  }
  for (std::int32_t i : srcs) {
    t_[i] = source_t_[i];
    state_[i] = kFrozen;
    frozen_max_s_ = std::max(frozen_max_s_, t_[i]);
  }
  const std::int32_t off[4] = {1, -1, stride_, -stride_};
  for (std::int32_t i : srcs) {
    for (std::int32_t o : off) {
      const std::int32_t n = i + o;
      if (state_[n] == kUnknown || state_[n] == kBand) push_or_decrease(n, solve_cell(n));
    }
  }
}

// Upwind solve of eq. 3.1 (first order) or its second-order variant at padded cell i from the
// frozen neighbours. Returns kInf when no neighbour is frozen.
double TravelTimeField::solve_cell(std::int32_t i) const {
  const double h = slowness_[i];  // s per cell
  const double* t = t_.data();
  const double ax = std::min(t[i - 1], t[i + 1]);
  const double ay = std::min(t[i - stride_], t[i + stride_]);
  double first;
  {
    const double a = std::min(ax, ay), b = std::max(ax, ay);
    if (!(b - a < h)) {  // also when b is inf: one-sided (eq. 3.3 / 3.4)
      first = a + h;
    } else {  // both axes upwind (eq. 3.2 with dx = dy)
      first = 0.5 * (a + b + std::sqrt(2.0 * h * h - (b - a) * (b - a)));
    }
  }
  if (options_.order == 1) return first;
  // Second order: per axis, the upwind side; (3T - 4T1 + T2) / 2 when T2 is frozen and <= T1.
  double qa = 0.0, qb = 0.0, qc = -h * h;
  double max_c = -kInf;
  auto add_axis = [&](std::int32_t step) {
    const double tm = t[i - step], tp = t[i + step];
    double t1, t2;
    if (tm <= tp) {
      t1 = tm;
      t2 = t[i - 2 * step];
    } else {
      t1 = tp;
      t2 = t[i + 2 * step];
    }
    if (!std::isfinite(t1) || !(t1 < first)) return;  // axis not upwind
    if (std::isfinite(t2) && t2 <= t1) {
      const double c = (4.0 * t1 - t2) / 3.0;
      constexpr double w = 9.0 / 4.0;
      qa += w;
      qb += -2.0 * w * c;
      qc += w * c * c;
      max_c = std::max(max_c, c);
    } else {
      qa += 1.0;
      qb += -2.0 * t1;
      qc += t1 * t1;
      max_c = std::max(max_c, t1);
    }
  };
  add_axis(1);
  add_axis(stride_);
  if (qa == 0.0) return first;
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc < 0.0) return first;
  const double root = (-qb + std::sqrt(disc)) / (2.0 * qa);
  if (!(root >= max_c) || !(root <= first)) return first;
  return root;
}

void TravelTimeField::heap_up(std::size_t k) {
  const HeapEntry e = heap_[k];
  while (k > 0) {
    const std::size_t parent = (k - 1) / 2;
    if (!(e.t < heap_[parent].t)) break;
    heap_[k] = heap_[parent];
    heap_pos_[heap_[k].i] = static_cast<std::int32_t>(k);
    k = parent;
  }
  heap_[k] = e;
  heap_pos_[e.i] = static_cast<std::int32_t>(k);
}

void TravelTimeField::heap_down(std::size_t k) {
  const std::size_t n = heap_.size();
  const HeapEntry e = heap_[k];
  for (;;) {
    std::size_t child = 2 * k + 1;
    if (child >= n) break;
    if (child + 1 < n && heap_[child + 1].t < heap_[child].t) ++child;
    if (!(heap_[child].t < e.t)) break;
    heap_[k] = heap_[child];
    heap_pos_[heap_[k].i] = static_cast<std::int32_t>(k);
    k = child;
  }
  heap_[k] = e;
  heap_pos_[e.i] = static_cast<std::int32_t>(k);
}

void TravelTimeField::push_or_decrease(std::int32_t i, double t) {
  if (!(t < kInf)) return;
  const std::int32_t pos = heap_pos_[i];
  if (pos < 0) {
    heap_.push_back({t, i});
    state_[i] = kBand;
    heap_up(heap_.size() - 1);
  } else if (t < heap_[pos].t) {
    heap_[pos].t = t;
    heap_up(static_cast<std::size_t>(pos));
  }
}

void TravelTimeField::heap_remove(std::int32_t i) {
  const std::int32_t pos = heap_pos_[i];
  if (pos < 0) return;
  heap_pos_[i] = -1;
  const HeapEntry last = heap_.back();
  heap_.pop_back();
  if (static_cast<std::size_t>(pos) == heap_.size()) return;
  heap_[pos] = last;
  heap_pos_[last.i] = pos;
  heap_up(static_cast<std::size_t>(pos));
  heap_down(static_cast<std::size_t>(heap_pos_[last.i]));
}

TravelTimeField::HeapEntry TravelTimeField::heap_pop() {
  const HeapEntry top = heap_[0];
  heap_pos_[top.i] = -1;
  const HeapEntry last = heap_.back();
  heap_.pop_back();
  if (!heap_.empty()) {
    heap_[0] = last;
    heap_down(0);
  }
  return top;
}

bool TravelTimeField::stop_now(double top_t, double floor_s) const {
  if (top_t > options_.max_time_s) return true;
  return !targets_.empty() && targets_left_ == 0 && top_t > floor_s;
}

void TravelTimeField::march(bool reopen, double floor_s) {
  targets_left_ = 0;
  for (std::int32_t i : targets_) {
    if (state_[i] == kUnknown || state_[i] == kBand) ++targets_left_;
  }
  const std::int32_t off[4] = {1, -1, stride_, -stride_};
  while (!heap_.empty()) {
    if (stop_now(heap_[0].t, floor_s)) break;
    const HeapEntry top = heap_pop();
    const std::int32_t i = top.i;
    t_[i] = top.t;
    state_[i] = kFrozen;
    if (top.t > frozen_max_s_) frozen_max_s_ = top.t;
    if (!target_flag_.empty() && target_flag_[i] && targets_left_ > 0) --targets_left_;
    for (std::int32_t o : off) {
      const std::int32_t n = i + o;
      const std::uint8_t st = state_[n];
      if (st == kBlocked) continue;
      if (st == kFrozen) {
        if (!reopen || is_source(n)) continue;
        const double cand = solve_cell(n);
        if (cand < t_[n] - kReopenTolerance * (1.0 + t_[n])) {
          t_[n] = kInf;
          state_[n] = kUnknown;
          push_or_decrease(n, cand);
          ++reopened_count_;
          if (!target_flag_.empty() && target_flag_[n]) ++targets_left_;
        }
        continue;
      }
      push_or_decrease(n, solve_cell(n));
    }
  }
}

void TravelTimeField::extend_to(double max_time_s) {
  if (std::isnan(max_time_s)) throw Error("travel time field: max_time_s is NaN");
  options_.max_time_s = max_time_s;
  march(false, frozen_max_s_);
}

bool TravelTimeField::affected_by(const std::vector<std::size_t>& changed) const {
  const int reach = options_.order == 2 ? 2 : 1;
  for (std::size_t idx : changed) {
    const Cell c = grid_.cell_at(idx);
    const std::int32_t i = padded(c);
    for (int d = -reach; d <= reach; ++d) {
      const std::int32_t a = i + d, b = i + d * stride_;
      if (state_[a] == kFrozen || state_[a] == kBand) return true;
      if (state_[b] == kFrozen || state_[b] == kBand) return true;
    }
  }
  return false;
}

FieldUpdateStats TravelTimeField::update(const SpeedMap& speeds) {
  if (!(speeds.grid() == grid_)) throw Error("travel time field: update with a different grid");
  std::vector<std::size_t> changed;
  const std::vector<double>& sp = speeds.speeds();
  for (int y = 0; y < grid_.height; ++y) {
    for (int x = 0; x < grid_.width; ++x) {
      const std::size_t idx = static_cast<std::size_t>(y) * grid_.width + x;
      const double s = sp[idx] > 0.0 ? grid_.resolution / sp[idx] : kInf;
      if (s != slowness_[padded({x, y})]) changed.push_back(idx);
    }
  }
  return update(speeds, changed);
}

FieldUpdateStats TravelTimeField::update(const SpeedMap& speeds,
                                         const std::vector<std::size_t>& changed) {
  if (!(speeds.grid() == grid_)) throw Error("travel time field: update with a different grid");
  FieldUpdateStats stats;
  if (options_.order == 2) {
    // The second-order stencil is not monotone, so the fixed-point argument behind the
    // incremental update does not hold: solve afresh.
    *this = TravelTimeField(speeds, std::move(sources_), std::move(options_));
    stats.changed_cells = changed.size();
    stats.fresh_solve = true;
    return stats;
  }
  auto old_value = [&](std::int32_t i) {
    if (state_[i] == kFrozen) return t_[i];
    if (state_[i] == kBand) return heap_[heap_pos_[i]].t;
    return kInf;
  };
  std::vector<std::int32_t> slower, faster;
  for (std::size_t idx : changed) {
    const std::int32_t i = padded(grid_.cell_at(idx));
    const double sp = speeds.speed_mps(idx);
    const double s = sp > 0.0 ? grid_.resolution / sp : kInf;
    if (s == slowness_[i]) continue;
    ++stats.changed_cells;
    if (!is_source(i)) (s > slowness_[i] ? slower : faster).push_back(i);
  }
  const double floor_s = frozen_max_s_;
  const std::int32_t off[4] = {1, -1, stride_, -stride_};
  // 1. Invalidate: cells reachable from slower cells along strictly increasing old times (a
  // superset of the cells whose upwind solve used them, transitively). Band cells among them
  // leave the heap.
  std::vector<std::int32_t> invalid;
  std::vector<double> invalid_t;
  auto is_marked = [&](std::int32_t i) { return state_[i] == kMarked; };
  for (std::int32_t i : slower) {
    const double v = old_value(i);
    if (!(v < kInf) || is_marked(i)) continue;
    if (state_[i] == kBand) heap_remove(i);
    state_[i] = kMarked;
    invalid.push_back(i);
    invalid_t.push_back(v);
  }
  for (std::size_t k = 0; k < invalid.size(); ++k) {
    const std::int32_t u = invalid[k];
    const double tu = invalid_t[k];
    for (std::int32_t o : off) {
      const std::int32_t n = u + o;
      const std::uint8_t st = state_[n];
      if (st != kFrozen && st != kBand) continue;
      if (is_source(n)) continue;
      const double tn = old_value(n);
      if (!(tn > tu)) continue;
      if (st == kBand) heap_remove(n);
      state_[n] = kMarked;
      invalid.push_back(n);
      invalid_t.push_back(tn);
    }
  }
  stats.invalidated_cells = invalid.size();
  // 2. New speeds; invalid cells back to Unknown (or Blocked).
  for (std::size_t idx : changed) {
    const std::int32_t i = padded(grid_.cell_at(idx));
    const double sp = speeds.speed_mps(idx);
    slowness_[i] = sp > 0.0 ? grid_.resolution / sp : kInf;
    if (is_source(i)) continue;
    if (!std::isfinite(slowness_[i])) {
      if (state_[i] == kBand) heap_remove(i);
      if (state_[i] != kMarked) {  // reached blocked cells are marked (invalid) already
        state_[i] = kBlocked;
        t_[i] = kInf;
      }
    } else if (state_[i] == kBlocked) {
      state_[i] = kUnknown;
    }
  }
  for (std::int32_t i : invalid) {
    t_[i] = kInf;
    state_[i] = std::isfinite(slowness_[i]) ? kUnknown : kBlocked;
  }
  // 3. Seeds: the invalidated region's border with the valid region, and the faster cells
  // (re-opened if their frozen time would drop).
  auto reseed = [&](std::int32_t i) {
    const std::uint8_t st = state_[i];
    if (st == kBlocked || is_source(i)) return;
    const double cand = solve_cell(i);
    if (st == kFrozen) {
      if (cand < t_[i] - kReopenTolerance * (1.0 + t_[i])) {
        t_[i] = kInf;
        state_[i] = kUnknown;
        push_or_decrease(i, cand);
        ++stats.reopened_cells;
      }
      return;
    }
    push_or_decrease(i, cand);
  };
  for (std::int32_t i : invalid) reseed(i);
  for (std::int32_t i : faster) reseed(i);
  // 4. March with re-opening until the band passes the level reached before the change.
  const std::size_t reopened_before = reopened_count_;
  march(true, floor_s);
  stats.reopened_cells += reopened_count_ - reopened_before;
  return stats;
}

double TravelTimeField::time_at(const Cell& c) const {
  if (!grid_.contains(c)) return kInf;
  const std::int32_t i = padded(c);
  return state_[i] == kFrozen ? t_[i] : kInf;
}

double TravelTimeField::time_at(const Eigen::Vector2d& p) const {
  const Cell own = grid_.cell_of(p);
  const double t_own = time_at(own);
  if (!(t_own < kInf)) return kInf;
  const double u = (p.x() - grid_.origin_x) / grid_.resolution - 0.5;
  const double v = (p.y() - grid_.origin_y) / grid_.resolution - 0.5;
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const double fx = u - x0, fy = v - y0;
  double sum = 0.0, wsum = 0.0;
  for (int dy = 0; dy <= 1; ++dy) {
    for (int dx = 0; dx <= 1; ++dx) {
      const double w = (dx ? fx : 1.0 - fx) * (dy ? fy : 1.0 - fy);
      const double t = time_at(Cell{x0 + dx, y0 + dy});
      if (w > 0.0 && t < kInf) {
        sum += w * t;
        wsum += w;
      }
    }
  }
  return wsum > 0.0 ? sum / wsum : t_own;
}

std::vector<double> TravelTimeField::times() const {
  std::vector<double> out(grid_.size(), kInf);
  for (int y = 0; y < grid_.height; ++y) {
    std::int32_t pi = padded({0, y});
    double* row = out.data() + static_cast<std::size_t>(y) * grid_.width;
    for (int x = 0; x < grid_.width; ++x, ++pi) {
      if (state_[pi] == kFrozen) row[x] = t_[pi];
    }
  }
  return out;
}

std::size_t TravelTimeField::reachable_cells() const {
  std::size_t n = 0;
  for (int y = 0; y < grid_.height; ++y) {
    std::int32_t pi = padded({0, y});
    for (int x = 0; x < grid_.width; ++x, ++pi) n += state_[pi] == kFrozen ? 1 : 0;
  }
  return n;
}

std::optional<std::vector<Eigen::Vector2d>> TravelTimeField::path_from(
    const Eigen::Vector2d& p) const {
  const Cell start = grid_.cell_of(p);
  if (!(time_at(start) < kInf)) return std::nullopt;
  // Discrete steepest descent: every reached non-source cell has a 4-neighbour with a smaller
  // time (the one its upwind solve used), so this ends at a source.
  std::vector<Cell> cells{start};
  std::int32_t i = padded(start);
  const double kDiag = std::sqrt(2.0);
  while (!is_source(i)) {
    std::int32_t best = -1;
    double best_slope = 0.0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const std::int32_t n = i + dx + dy * stride_;
        if (state_[n] != kFrozen) continue;
        if (dx != 0 && dy != 0) {
          // No corner cutting: both orthogonal cells must be passable (or sources).
          const std::int32_t a = i + dx, b = i + dy * stride_;
          if (state_[a] == kBlocked || state_[b] == kBlocked) continue;
          if (!std::isfinite(slowness_[a]) && !is_source(a)) continue;
          if (!std::isfinite(slowness_[b]) && !is_source(b)) continue;
        }
        const double slope = (t_[n] - t_[i]) / ((dx != 0 && dy != 0) ? kDiag : 1.0);
        if (slope < best_slope) {
          best_slope = slope;
          best = n;
        }
      }
    }
    if (best < 0) break;  // a local minimum can only be a source; guard anyway
    i = best;
    cells.push_back(unpadded(i));
  }
  // End point: the source point in the last cell, else that cell's centre.
  Eigen::Vector2d end = grid_.center_of(cells.back());
  for (const Eigen::Vector2d& sp : sources_.points) {
    if (grid_.cell_of(sp) == cells.back()) end = sp;
  }
  std::vector<Eigen::Vector2d> raw;
  raw.push_back(p);
  for (std::size_t k = 1; k + 1 < cells.size(); ++k) raw.push_back(grid_.center_of(cells[k]));
  raw.push_back(end);
  // Shorten: keep the farthest point reachable by a straight segment through passable cells
  // (sources allowed at the end of the path).
  auto clear = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    for (const Cell& c : cells_on_segment(grid_, a, b)) {
      if (!grid_.contains(c)) return false;
      const std::int32_t k = padded(c);
      if (!std::isfinite(slowness_[k]) && !is_source(k)) return false;
    }
    return true;
  };
  std::vector<Eigen::Vector2d> out{raw.front()};
  std::size_t k = 0;
  while (k + 1 < raw.size()) {
    std::size_t next = k + 1;
    while (next + 1 < raw.size() && clear(raw[k], raw[next + 1])) ++next;
    out.push_back(raw[next]);
    k = next;
  }
  return out;
}

}  // namespace coseek::geometry
