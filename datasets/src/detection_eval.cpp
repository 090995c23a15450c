#include "coseek/datasets/detection_eval.hpp"
#include "coseek/geometry/pointing.hpp"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <tuple>

namespace coseek::datasets {
namespace {

using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Polygon = CGAL::Polygon_2<K>;
using PolygonWithHoles = CGAL::Polygon_with_holes_2<K>;

// Counter-clockwise CGAL polygon; nullopt when degenerate or not simple.
bool to_cgal(const std::vector<Eigen::Vector2d>& pts, Polygon& out) {
  out.clear();
  for (const Eigen::Vector2d& p : pts) {
    if (!p.allFinite()) return false;
    const K::Point_2 q(p.x(), p.y());
    if (out.size() > 0 && (q == *(out.vertices_end() - 1) || q == *out.vertices_begin())) continue;
    out.push_back(q);
  }
  if (out.size() < 3 || !out.is_simple()) return false;
  if (out.orientation() == CGAL::ZERO) return false;
  if (out.is_clockwise_oriented()) out.reverse_orientation();
  return true;
}

double mean_of(const std::vector<DeskMatch>& m, double DeskMatch::*field) {
  if (m.empty()) return 0.0;
  double s = 0.0;
  for (const DeskMatch& x : m) s += x.*field;
  return s / static_cast<double>(m.size());
}

}  // namespace

double polygon_iou(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  Polygon pa, pb;
  if (!to_cgal(a, pa) || !to_cgal(b, pb)) return 0.0;
  std::vector<PolygonWithHoles> parts;
  CGAL::intersection(pa, pb, std::back_inserter(parts));
  K::FT inter = 0;
  for (const PolygonWithHoles& p : parts) {
    inter += p.outer_boundary().area();
    for (auto h = p.holes_begin(); h != p.holes_end(); ++h) inter -= CGAL::abs(h->area());
  }
  const K::FT uni = pa.area() + pb.area() - inter;
  if (!(uni > 0)) return 0.0;
  return CGAL::to_double(inter / uni);
}

double DeskEvaluation::precision() const {
  return detected_desks == 0
             ? 1.0
             : static_cast<double>(matches.size()) / static_cast<double>(detected_desks);
}
double DeskEvaluation::recall() const {
  return truth_desks == 0 ? 1.0
                          : static_cast<double>(matches.size()) / static_cast<double>(truth_desks);
}
double DeskEvaluation::mean_iou() const { return mean_of(matches, &DeskMatch::iou); }
double DeskEvaluation::mean_centroid_error_m() const {
  return mean_of(matches, &DeskMatch::centroid_error_m);
}
double DeskEvaluation::mean_height_error_m() const {
  return mean_of(matches, &DeskMatch::height_error_m);
}

DeskEvaluation evaluate_desks(const std::vector<perception::Desk>& detected,
                              const SceneTruth& truth, double min_iou) {
  DeskEvaluation ev;
  ev.truth_desks = truth.desks.size();
  ev.detected_desks = detected.size();
  struct Pair {
    double iou;
    std::size_t t, d;
  };
  std::vector<Pair> pairs;
  for (std::size_t t = 0; t < truth.desks.size(); ++t) {
    for (std::size_t d = 0; d < detected.size(); ++d) {
      const double v = polygon_iou(truth.desks[t].polygon, detected[d].polygon);
      if (v >= min_iou) pairs.push_back({v, t, d});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [&](const Pair& x, const Pair& y) {
    if (x.iou != y.iou) return x.iou > y.iou;
    return std::make_tuple(truth.desks[x.t].id, detected[x.d].id) <
           std::make_tuple(truth.desks[y.t].id, detected[y.d].id);
  });
  std::vector<bool> t_used(truth.desks.size()), d_used(detected.size());
  for (const Pair& p : pairs) {
    if (t_used[p.t] || d_used[p.d]) continue;
    t_used[p.t] = d_used[p.d] = true;
    const DeskTruth& t = truth.desks[p.t];
    const perception::Desk& d = detected[p.d];
    DeskMatch m;
    m.truth_id = t.id;
    m.detected_id = d.id;
    m.iou = p.iou;
    m.centroid_error_m =
        (geometry::polygon_centroid(t.polygon) - geometry::polygon_centroid(d.polygon)).norm();
    m.height_error_m = std::abs(d.top_height_m - t.top_height_m);
    ev.matches.push_back(m);
  }
  std::sort(ev.matches.begin(), ev.matches.end(),
            [](const DeskMatch& a, const DeskMatch& b) { return a.truth_id < b.truth_id; });
  return ev;
}

DeskIdSwitchCounter::DeskIdSwitchCounter(const SceneTruth& truth, double min_share)
    : truth_(truth), min_share_(min_share), current_(truth.desks.size(), 0) {}

void DeskIdSwitchCounter::rebuild(const geometry::Grid2& grid) {
  grid_ = grid;
  cells_.assign(truth_.desks.size(), {});
  for (std::size_t t = 0; t < truth_.desks.size(); ++t) {
    const auto& poly = truth_.desks[t].polygon;
    if (poly.size() < 3) continue;
    Eigen::Vector2d lo = poly.front(), hi = poly.front();
    for (const Eigen::Vector2d& p : poly) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const geometry::Cell c0 = grid.cell_of(lo), c1 = grid.cell_of(hi);
    for (int y = std::max(0, c0.y); y <= std::min(grid.height - 1, c1.y); ++y)
      for (int x = std::max(0, c0.x); x <= std::min(grid.width - 1, c1.x); ++x)
        if (geometry::point_in_polygon(poly, grid.center_of({x, y})))
          cells_[t].push_back(static_cast<std::uint32_t>(grid.index({x, y})));
  }
}

void DeskIdSwitchCounter::observe(const perception::DeskTracker& tracker) {
  const geometry::Grid2& grid = tracker.grid();
  const std::vector<std::uint16_t>& layer = tracker.desk_id_layer();
  const std::size_t update = updates_++;
  if (layer.size() != grid.size() || grid.size() == 0) return;
  if (!(grid == grid_) || cells_.size() != truth_.desks.size()) rebuild(grid);
  merges_seen_ = tracker.merges().size();
  merges_ = tracker.merges();
  std::map<int, std::size_t> total;  // cells per detected id
  for (std::uint16_t id : layer)
    if (id != 0) ++total[id];
  // from -> into, following chains to the surviving id.
  std::map<int, int> merged_into;
  for (const perception::DeskMerge& m : tracker.merges()) merged_into[m.from_id] = m.into_id;
  auto survivor = [&](int id) {
    for (int guard = 0; guard < 1000; ++guard) {
      const auto it = merged_into.find(id);
      if (it == merged_into.end()) break;
      id = it->second;
    }
    return id;
  };
  for (std::size_t t = 0; t < truth_.desks.size(); ++t) {
    std::map<int, std::size_t> here;
    for (std::uint32_t i : cells_[t])
      if (layer[i] != 0) ++here[layer[i]];
    int best = 0;
    std::size_t best_n = 0;
    for (const auto& [id, n] : here)  // ascending id: ties go to the smaller id
      if (n > best_n) {
        best = id;
        best_n = n;
      }
    if (best == 0 || static_cast<double>(best_n) < min_share_ * static_cast<double>(total[best]))
      continue;  // not (mostly) seen as one desk now: no evidence
    const int prev = current_[t];
    if (prev != 0 && prev != best && survivor(prev) != best) {
      ++switches_;
      events_.push_back({update, truth_.desks[t].id, prev, best});
    }
    current_[t] = best;
  }
}

namespace {

// The id that `id` lives on as after the merges (following chains).
int survivor_of(int id, const std::vector<perception::DeskMerge>& merges) {
  for (std::size_t guard = 0; guard <= merges.size(); ++guard) {
    bool moved = false;
    for (const perception::DeskMerge& m : merges)
      if (m.from_id == id) {
        id = m.into_id;
        moved = true;
        break;
      }
    if (!moved) break;
  }
  return id;
}

}  // namespace

bool DeskIdSwitchCounter::merged_later(const DeskIdSwitch& e) const {
  return survivor_of(e.from_id, merges_) == survivor_of(e.to_id, merges_);
}

std::size_t DeskIdSwitchCounter::switches_not_merged_later() const {
  std::size_t n = 0;
  for (const DeskIdSwitch& e : events_) n += !merged_later(e);
  return n;
}

double FrontierEvaluation::precision() const {
  return detected_cells == 0
             ? 1.0
             : static_cast<double>(detected_near_reference) / static_cast<double>(detected_cells);
}
double FrontierEvaluation::recall() const {
  return reference_cells == 0
             ? 1.0
             : static_cast<double>(reference_near_detected) / static_cast<double>(reference_cells);
}

namespace {

// Bitmap of the frontier cells on a grid.
std::vector<std::uint8_t> frontier_mask(const geometry::Grid2& grid,
                                        const std::vector<mapping::Frontier>& frontiers,
                                        std::size_t& count) {
  std::vector<std::uint8_t> mask(grid.size(), 0);
  count = 0;
  for (const mapping::Frontier& f : frontiers)
    for (const geometry::Cell& c : f.cells)
      if (grid.contains(c) && !mask[grid.index(c)]) {
        mask[grid.index(c)] = 1;
        ++count;
      }
  return mask;
}

// Cells of `from` with a set cell of `to_mask` (on `to`) within tol of their centre.
std::size_t near_count(const geometry::Grid2& from, const std::vector<std::uint8_t>& from_mask,
                       const geometry::Grid2& to, const std::vector<std::uint8_t>& to_mask,
                       double tol) {
  std::size_t n = 0;
  const double slack = 1e-9;
  for (std::size_t i = 0; i < from.size(); ++i) {
    if (!from_mask[i]) continue;
    const Eigen::Vector2d p = from.center_of(from.cell_at(i));
    const Eigen::Vector2d d = Eigen::Vector2d::Constant(tol + slack);
    const geometry::Cell c0 = to.cell_of(p - d - Eigen::Vector2d::Constant(0.5 * to.resolution));
    const geometry::Cell c1 = to.cell_of(p + d + Eigen::Vector2d::Constant(0.5 * to.resolution));
    bool found = false;
    for (int y = std::max(0, c0.y); y <= std::min(to.height - 1, c1.y) && !found; ++y)
      for (int x = std::max(0, c0.x); x <= std::min(to.width - 1, c1.x) && !found; ++x) {
        if (!to_mask[to.index({x, y})]) continue;
        const Eigen::Vector2d q = to.center_of({x, y});
        found = (q - p).cwiseAbs().maxCoeff() <= tol + slack;
      }
    n += found;
  }
  return n;
}

}  // namespace

FrontierEvaluation evaluate_frontiers(const geometry::Grid2& grid,
                                      const std::vector<mapping::Frontier>& detected,
                                      const geometry::Grid2& reference_grid,
                                      const std::vector<mapping::Frontier>& reference,
                                      double tolerance_m) {
  FrontierEvaluation ev;
  const std::vector<std::uint8_t> dm = frontier_mask(grid, detected, ev.detected_cells);
  const std::vector<std::uint8_t> rm = frontier_mask(reference_grid, reference, ev.reference_cells);
  ev.detected_near_reference = near_count(grid, dm, reference_grid, rm, tolerance_m);
  ev.reference_near_detected = near_count(reference_grid, rm, grid, dm, tolerance_m);
  return ev;
}

}  // namespace coseek::datasets
