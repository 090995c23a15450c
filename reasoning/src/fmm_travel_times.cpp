#include "coseek/reasoning/fmm_travel_times.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coseek/core/error.hpp"
#include "coseek/geometry/grid_ray.hpp"

namespace coseek::reasoning {

using geometry::Cell;
using geometry::Occupancy;
using geometry::SourceKey;
using geometry::SourceKind;
using geometry::TravelTimeField;

struct FmmTravelTimes::Impl {
  geometry::Grid2 grid;
  std::vector<Occupancy> occupancy;
  geometry::TravelTimeOptions fmm;
  double walking_speed_mps = 1.0;
  double unknown_speed_mps = 1.0;
  geometry::TravelTimeCache known;
  std::optional<geometry::TravelTimeCache> unknown;  // rebuilt when the map or frontiers change
  // The same fields marched up to a time bound (thesis 3.3.1 minimum stays compared with an
  // elapsed time), with the labels of the unknown's 4-connected passable parts (-1: blocked).
  std::optional<geometry::TravelTimeCache> unknown_bounded;
  double unknown_bound_s = 0.0;
  std::vector<std::int32_t> unknown_parts;
  std::map<int, std::vector<Cell>> desks;
  std::map<int, std::vector<Cell>> frontiers;

  Impl(const geometry::Grid2& g, std::vector<Occupancy> occ, const FmmTravelTimeOptions& o)
      : grid(g),
        occupancy(std::move(occ)),
        fmm(make_fmm(o)),
        walking_speed_mps(o.walking_speed_mps),
        unknown_speed_mps(o.unknown_speed_mps),
        known(geometry::SpeedMap(g, occupancy, known_speed_options(o)), fmm) {}

  static geometry::TravelTimeOptions make_fmm(const FmmTravelTimeOptions& o) {
    geometry::TravelTimeOptions t;
    t.order = o.fmm_order;
    // Fields are solved afresh after map changes (reset()); apply() re-lays a field whose box
    // the change leaves.
    t.crop_to_passable = true;
    return t;
  }
  static geometry::SpeedOptions known_speed_options(const FmmTravelTimeOptions& o) {
    geometry::SpeedOptions s;
    s.nominal_speed_mps = o.walking_speed_mps;
    s.unknown_passable = false;
    return s;
  }

  [[nodiscard]] const std::vector<Cell>* cells_of(const Place& p) const {
    const auto& m = p.kind == Place::Kind::kDesk       ? desks
                    : p.kind == Place::Kind::kFrontier ? frontiers
                                                       : desks;
    if (p.kind == Place::Kind::kPoint) return nullptr;
    auto it = m.find(p.id);
    return it == m.end() || it->second.empty() ? nullptr : &it->second;
  }

  // The field whose sources are place p (registering point sources as needed).
  const TravelTimeField* field_of(const Place& p) {
    if (cells_of(p) != nullptr) {
      return known.field(
          {p.kind == Place::Kind::kDesk ? SourceKind::kDesk : SourceKind::kFrontier, p.id});
    }
    SourceKey key;
    if (p.kind == Place::Kind::kPoint) {
      key = {SourceKind::kAgent, p.id};
    } else {
      key = {SourceKind::kOther, 2 * p.id + (p.kind == Place::Kind::kFrontier ? 1 : 0)};
    }
    geometry::FieldSources s;
    s.points.push_back(p.position_m);
    known.set_source(key, s);  // unchanged sources keep the field
    return known.field(key);
  }

  // Least time of the field to a cell set: a reached cell's time, or for an unreached (blocked)
  // cell its cheapest reached 4-neighbour plus one cell at `speed`.
  [[nodiscard]] double time_to_cells(const TravelTimeField& f, const std::vector<Cell>& cells,
                                     double speed_mps, Cell* best_cell = nullptr) const {
    double best = kUnreachable;
    const double step_s = grid.resolution / speed_mps;
    for (const Cell& c : cells) {
      const double t = f.time_at(c);
      if (t < best) {
        best = t;
        if (best_cell) *best_cell = c;
      }
      if (t < kUnreachable) continue;
      for (const Cell& d : {Cell{1, 0}, Cell{-1, 0}, Cell{0, 1}, Cell{0, -1}}) {
        const Cell n{c.x + d.x, c.y + d.y};
        const double tn = f.time_at(n) + step_s;
        if (tn < best) {
          best = tn;
          if (best_cell) *best_cell = n;
        }
      }
    }
    return best;
  }

  // The unknown's speed map: unknown and frontier cells free, everything else occupied.
  [[nodiscard]] geometry::SpeedMap unknown_speeds() const {
    std::vector<Occupancy> occ(occupancy.size(), Occupancy::kOccupied);
    for (std::size_t i = 0; i < occ.size(); ++i) {
      if (occupancy[i] == Occupancy::kUnknown) occ[i] = Occupancy::kFree;
    }
    for (const auto& [id, cells] : frontiers) {
      for (const Cell& c : cells) {
        if (grid.contains(c)) occ[grid.index(c)] = Occupancy::kFree;
      }
    }
    geometry::SpeedOptions s;
    s.nominal_speed_mps = unknown_speed_mps;
    return geometry::SpeedMap(grid, std::move(occ), s);
  }

  void forget_unknown() {  // the map or the frontiers changed
    unknown.reset();
    unknown_bounded.reset();
    unknown_parts.clear();
  }

  geometry::TravelTimeCache& bounded_unknown_cache(double bound_s) {
    if (!unknown_bounded || unknown_bound_s != bound_s) {
      geometry::TravelTimeOptions o = fmm;
      o.max_time_s = bound_s;
      o.match_unbounded = true;
      unknown_bounded.emplace(
          unknown_bounded ? geometry::SpeedMap(unknown_bounded->speeds()) : unknown_speeds(), o);
      unknown_bound_s = bound_s;
      for (const auto& [id, cells] : frontiers) {
        geometry::FieldSources src;
        src.cells = cells;
        unknown_bounded->set_source({SourceKind::kFrontier, id}, src);
      }
    }
    return *unknown_bounded;
  }

  // Labels of the 4-connected passable parts of the unknown's speed map.
  const std::vector<std::int32_t>& parts(const geometry::SpeedMap& speeds) {
    if (!unknown_parts.empty()) return unknown_parts;
    unknown_parts.assign(grid.size(), -1);
    std::vector<std::size_t> stack;
    std::int32_t label = 0;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      if (unknown_parts[i] >= 0 || !(speeds.speed_mps(i) > 0.0)) continue;
      unknown_parts[i] = label;
      stack.assign(1, i);
      while (!stack.empty()) {
        const Cell c = grid.cell_at(stack.back());
        stack.pop_back();
        for (const Cell& d : {Cell{1, 0}, Cell{-1, 0}, Cell{0, 1}, Cell{0, -1}}) {
          const Cell n{c.x + d.x, c.y + d.y};
          if (!speeds.passable(n)) continue;
          const std::size_t k = grid.index(n);
          if (unknown_parts[k] >= 0) continue;
          unknown_parts[k] = label;
          stack.push_back(k);
        }
      }
      ++label;
    }
    return unknown_parts;
  }

  geometry::TravelTimeCache& unknown_cache() {
    if (!unknown) {
      unknown.emplace(
          unknown_bounded ? geometry::SpeedMap(unknown_bounded->speeds()) : unknown_speeds(), fmm);
      for (const auto& [id, cells] : frontiers) {
        geometry::FieldSources src;
        src.cells = cells;
        unknown->set_source({SourceKind::kFrontier, id}, src);
      }
    }
    return *unknown;
  }
};

FmmTravelTimes::FmmTravelTimes(const geometry::Grid2& grid,
                               std::vector<geometry::Occupancy> occupancy,
                               const FmmTravelTimeOptions& options)
    : grid_(grid), options_(options) {
  if (occupancy.size() != grid.size()) {
    throw Error("FMM travel times: occupancy has " + std::to_string(occupancy.size()) +
                " cells, the grid " + std::to_string(grid.size()));
  }
  if (!(options.walking_speed_mps > 0.0) || !(options.unknown_speed_mps > 0.0)) {
    throw Error("FMM travel times: speeds must be positive");
  }
  impl_ = std::make_unique<Impl>(grid, std::move(occupancy), options);
}

FmmTravelTimes::~FmmTravelTimes() = default;
FmmTravelTimes::FmmTravelTimes(FmmTravelTimes&&) noexcept = default;
FmmTravelTimes& FmmTravelTimes::operator=(FmmTravelTimes&&) noexcept = default;

void FmmTravelTimes::set_desk(int id, const std::vector<geometry::Cell>& outline_cells) {
  impl_->desks[id] = outline_cells;
  geometry::FieldSources s;
  s.cells = outline_cells;
  impl_->known.set_source({SourceKind::kDesk, id}, s);
}

void FmmTravelTimes::set_frontier(int id, const std::vector<geometry::Cell>& cells) {
  impl_->frontiers[id] = cells;
  geometry::FieldSources s;
  s.cells = cells;
  impl_->known.set_source({SourceKind::kFrontier, id}, s);
  impl_->forget_unknown();
}

void FmmTravelTimes::apply(const std::vector<geometry::SpeedMap::Change>& changes) {
  impl_->known.apply(changes);
  for (const auto& c : changes) {
    if (grid_.contains(c.cell)) impl_->occupancy[grid_.index(c.cell)] = c.occupancy;
  }
  impl_->forget_unknown();
}

void FmmTravelTimes::reset(std::vector<geometry::Occupancy> occupancy) {
  if (occupancy.size() != grid_.size()) {
    throw Error("FMM travel times: occupancy has " + std::to_string(occupancy.size()) +
                " cells, the grid " + std::to_string(grid_.size()));
  }
  impl_->known.reset(occupancy);
  impl_->occupancy = std::move(occupancy);
  impl_->forget_unknown();
  impl_->desks.clear();
  impl_->frontiers.clear();
}

double FmmTravelTimes::time_s(const Place& from, const Place& to) const {
  if (from.same_as(to)) return 0.0;
  // The field is `from`'s, except for an unregistered desk or frontier (no cells) toward a
  // registered place: then `to`'s (FMM times are symmetric up to discretisation). A point (the
  // person) asking about every desk thus marches one field from the point, not one per desk.
  const bool swap = impl_->cells_of(from) == nullptr && impl_->cells_of(to) != nullptr &&
                    from.kind != Place::Kind::kPoint;
  const Place& src = swap ? to : from;
  const Place& dst = swap ? from : to;
  const TravelTimeField* f = impl_->field_of(src);
  if (f == nullptr) return kUnreachable;
  if (const auto* cells = impl_->cells_of(dst)) {
    return impl_->time_to_cells(*f, *cells, options_.walking_speed_mps);
  }
  return f->time_at(dst.position_m);
}

double FmmTravelTimes::min_stay_s(const Place& a, const Place& b) const {
  // thesis 3.3.1: 5 s for leaving and re-entering at the same frontier.
  if (a.same_as(b)) return options_.same_frontier_min_stay_s;
  const auto* ca = impl_->cells_of(a);
  const auto* cb = impl_->cells_of(b);
  if (ca == nullptr || cb == nullptr || a.kind != Place::Kind::kFrontier ||
      b.kind != Place::Kind::kFrontier) {
    // No cells to march from: the straight line through the unknown.
    return (b.position_m - a.position_m).norm() / options_.unknown_speed_mps;
  }
  // thesis 3.3.1: the least travel time through open unknown space between the two frontiers.
  const TravelTimeField* f = impl_->unknown_cache().field({SourceKind::kFrontier, a.id});
  if (f == nullptr) return kUnreachable;
  return impl_->time_to_cells(*f, *cb, options_.unknown_speed_mps);
}

double FmmTravelTimes::min_stay_within_s(const Place& a, const Place& b, double limit_s) const {
  const auto* ca = impl_->cells_of(a);
  const auto* cb = impl_->cells_of(b);
  if (a.same_as(b) || ca == nullptr || cb == nullptr || a.kind != Place::Kind::kFrontier ||
      b.kind != Place::Kind::kFrontier || !(limit_s < kUnreachable)) {
    return min_stay_s(a, b);
  }
  // Times up to the bound are the full field's; a result within it is exact (a cell beyond the
  // bound contributes no less than its own time, so nothing below the bound is missed).
  constexpr double kMarginS = 1.0;
  const double bound_s = limit_s + kMarginS;
  geometry::TravelTimeCache& cache = impl_->bounded_unknown_cache(bound_s);
  const TravelTimeField* f = cache.field({SourceKind::kFrontier, a.id});
  if (f == nullptr) return kUnreachable;
  const double t = impl_->time_to_cells(*f, *cb, options_.unknown_speed_mps);
  if (t <= bound_s - 1e-6) return t;
  // Beyond the bound: reachable when a cell of b, or a neighbour of one, shares a part with a.
  const std::vector<std::int32_t>& part = impl_->parts(cache.speeds());
  std::vector<std::int32_t> from;
  for (const Cell& c : *ca) {
    if (grid_.contains(c) && part[grid_.index(c)] >= 0) from.push_back(part[grid_.index(c)]);
  }
  const auto shares = [&](const Cell& c) {
    return grid_.contains(c) && part[grid_.index(c)] >= 0 &&
           std::find(from.begin(), from.end(), part[grid_.index(c)]) != from.end();
  };
  for (const Cell& c : *cb) {
    if (shares(c)) return bound_s;
    for (const Cell& d : {Cell{1, 0}, Cell{-1, 0}, Cell{0, 1}, Cell{0, -1}}) {
      if (shares({c.x + d.x, c.y + d.y})) return bound_s;
    }
  }
  return kUnreachable;
}

std::optional<std::vector<Eigen::Vector2d>> FmmTravelTimes::path(const Place& from,
                                                                 const Place& to) const {
  const TravelTimeField* f = impl_->field_of(to);
  if (f == nullptr) return std::nullopt;
  Eigen::Vector2d start = from.position_m;
  if (const auto* cells = impl_->cells_of(from)) {
    Cell best{};
    if (!(impl_->time_to_cells(*f, *cells, options_.walking_speed_mps, &best) < kUnreachable)) {
      return std::nullopt;
    }
    start = grid_.center_of(best);
  }
  return f->path_from(start);
}

std::vector<geometry::Cell> outline_cells(const geometry::Grid2& grid,
                                          const std::vector<Eigen::Vector2d>& polygon) {
  std::vector<Cell> out;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (const Cell& c : geometry::cells_on_segment(grid, polygon[i], polygon[(i + 1) % n])) {
      if (grid.contains(c)) out.push_back(c);
    }
  }
  std::sort(out.begin(), out.end(),
            [&](const Cell& a, const Cell& b) { return grid.index(a) < grid.index(b); });
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace coseek::reasoning
