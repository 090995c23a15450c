// The robot's reasoning about the person: sightings, route estimation when the person reappears
// (thesis 3.3.1), prediction from the last sighting (3.3.2), the robot's questions and the answers
// it hears (4.1, 4.3.2), its replies to the person's questions (4.3.3, 4.4) and the oracle feed.

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include "coseek/core/stopwatch.hpp"
#include "coseek/geometry/pointing.hpp"
#include "coseek/mapping/cell_occupancy.hpp"
#include "coseek/reasoning/from_mapping.hpp"
#include "coseek/reasoning/label_map_update.hpp"
#include "coseek/reasoning/route_estimation.hpp"
#include "coseek/reasoning/route_prediction.hpp"
#include "robot_agent_impl.hpp"
#include "robot_json.hpp"

namespace coseek::robot {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

json stops_json(const std::vector<reasoning::Place>& stops) {
  json a = json::array();
  for (const auto& p : stops) a.push_back(reasoning::to_string(p));
  return a;
}

json estimation_json(const std::vector<reasoning::RouteCandidate>& c) {
  json a = json::array();
  for (const auto& r : c)
    a.push_back({{"stops", stops_json(r.stops())},
                 {"travel_time_s", r.travel_time_s},
                 {"stay_time_s", r.stay_time_s},
                 {"deviation_s", r.deviation_s}});
  return a;
}

json prediction_json(const std::vector<reasoning::PredictionCandidate>& c) {
  json a = json::array();
  for (const auto& r : c)
    a.push_back({{"stops", stops_json(r.stops)}, {"total_time_s", r.total_time_s}});
  return a;
}

json question_json(const RobotQuestion& q) {
  json j = {{"text", reasoning::text_of(q.question)},
            {"about_from_s", q.about_from_s},
            {"about_to_s", q.about_to_s}};
  if (const auto* h = std::get_if<reasoning::DidYouSearchHere>(&q.question)) {
    j["candidate"] = h->candidate;
    j["point_m"] = {h->point_m.x(), h->point_m.y()};
  }
  return j;
}

json answer_json(const reasoning::Answer& a) {
  json j = {{"text", reasoning::text_of(a)}};
  if (const auto* p = std::get_if<reasoning::PointedDirection>(&a)) j["yaw_rad"] = p->yaw_rad;
  return j;
}

Eigen::Vector2d polygon_centre(const std::vector<Eigen::Vector2d>& poly) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : poly) c += p;
  return poly.empty() ? c : Eigen::Vector2d(c / static_cast<double>(poly.size()));
}

// Marks the cells whose centre lies inside a polygon (either orientation, 5 cm margin).
void mark_polygon(mapping::LabelMap& map, const std::vector<Eigen::Vector2d>& poly,
                  std::uint8_t flag) {
  if (poly.size() < 3 || map.grid().size() == 0) return;
  const geometry::Grid2& g = map.grid();
  Eigen::Vector2d lo = poly.front(), hi = poly.front();
  for (const auto& p : poly) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const geometry::Cell c0 = g.cell_of(lo), c1 = g.cell_of(hi);
  for (int y = std::max(0, c0.y); y <= std::min(g.height - 1, c1.y); ++y) {
    for (int x = std::max(0, c0.x); x <= std::min(g.width - 1, c1.x); ++x) {
      const Eigen::Vector2d p = g.center_of({x, y});
      if (geometry::point_in_polygon(poly, p)) map.add_coverage({x, y}, flag);
    }
  }
}

// Desks on every candidate route, ascending ids.
std::vector<int> desks_on_every_route(const std::vector<reasoning::RouteCandidate>& candidates) {
  std::vector<int> common;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    std::vector<int> ids;
    for (const reasoning::Place& p : candidates[k].stops())
      if (p.kind == reasoning::Place::Kind::kDesk) ids.push_back(p.id);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    if (k == 0) {
      common = std::move(ids);
    } else {
      std::vector<int> both;
      std::set_intersection(common.begin(), common.end(), ids.begin(), ids.end(),
                            std::back_inserter(both));
      common = std::move(both);
    }
  }
  return common;
}

std::size_t cells_signature(const std::vector<geometry::Cell>& cells) {
  std::size_t h = 1469598103934665603ULL;  // FNV-1a over the cell coordinates
  for (const geometry::Cell& c : cells) {
    for (const int v : {c.x, c.y}) {
      h ^= static_cast<std::size_t>(static_cast<std::uint32_t>(v));
      h *= 1099511628211ULL;
    }
  }
  return h ^ cells.size();
}

// thesis 3.3.2 from the last sighting: the FMM's times, remembered in `kept` with the places'
// cells. A kept time is used again while both places keep their cells; map changes drop the
// times they could alter (RobotAgent::Impl::forget_kept_travel).
class KeptTravelTimes final : public reasoning::TravelTimeOracle {
 public:
  using Kept = std::map<std::tuple<int, int, int, int>, KeptTravelTime>;
  KeptTravelTimes(const reasoning::FmmTravelTimes& fmm,
                  const std::map<int, std::vector<geometry::Cell>>& desk_cells,
                  const std::vector<mapping::Frontier>& frontiers, Kept& kept)
      : fmm_(fmm), desk_cells_(desk_cells), kept_(kept) {
    for (const mapping::Frontier& f : frontiers) frontier_cells_[f.id] = &f.cells;
  }

  [[nodiscard]] double time_s(const reasoning::Place& from,
                              const reasoning::Place& to) const override {
    const auto key =
        std::make_tuple(static_cast<int>(from.kind), from.id, static_cast<int>(to.kind), to.id);
    const Shape a = shape(from);
    const Shape b = shape(to);
    const auto it = kept_.find(key);
    if (it != kept_.end() && it->second.from_sig == a.sig && it->second.to_sig == b.sig)
      return it->second.time_s;
    KeptTravelTime k;
    k.time_s = fmm_.time_s(from, to);
    k.from_m = from.position_m;
    k.to_m = to.position_m;
    // Two cells: the FMM's sources and targets are cells, not the points themselves.
    k.reach_m = a.radius_m + b.radius_m + 2.0 * fmm_.grid().resolution;
    k.from_sig = a.sig;
    k.to_sig = b.sig;
    kept_[key] = k;
    return k.time_s;
  }
  [[nodiscard]] double min_stay_s(const reasoning::Place& a,
                                  const reasoning::Place& b) const override {
    return fmm_.min_stay_s(a, b);
  }

 private:
  struct Shape {
    std::size_t sig = 0;
    double radius_m = 0.0;  // farthest cell centre from the place's position
  };
  [[nodiscard]] Shape shape(const reasoning::Place& p) const {
    const std::vector<geometry::Cell>* cells = nullptr;
    if (p.kind == reasoning::Place::Kind::kDesk) {
      const auto it = desk_cells_.find(p.id);
      if (it != desk_cells_.end()) cells = &it->second;
    } else if (p.kind == reasoning::Place::Kind::kFrontier) {
      const auto it = frontier_cells_.find(p.id);
      if (it != frontier_cells_.end()) cells = it->second;
    }
    Shape s;
    if (cells == nullptr) {
      const std::vector<geometry::Cell> at{fmm_.grid().cell_of(p.position_m)};
      s.sig = cells_signature(at);
      return s;
    }
    s.sig = cells_signature(*cells);
    for (const geometry::Cell& c : *cells)
      s.radius_m = std::max(s.radius_m, (fmm_.grid().center_of(c) - p.position_m).norm());
    return s;
  }

  const reasoning::FmmTravelTimes& fmm_;
  const std::map<int, std::vector<geometry::Cell>>& desk_cells_;
  std::map<int, const std::vector<geometry::Cell>*> frontier_cells_;
  Kept& kept_;
};

}  // namespace

std::vector<reasoning::DeskInfo> RobotAgent::Impl::desk_infos() const {
  std::vector<reasoning::DeskInfo> out;
  // Cells flagged searched-by-person per desk id.
  std::map<int, std::pair<std::size_t, std::size_t>> person;  // id -> (flagged, cells)
  const auto& ids = labels.desk_ids();
  const auto& cov = labels.coverage_layer();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] == 0) continue;
    auto& pc = person[ids[i]];
    ++pc.second;
    if (cov[i] & mapping::kSearchedByPerson) ++pc.first;
  }
  for (const perception::Desk& d : desks) {
    reasoning::DeskInfo info;
    info.id = d.id;
    info.centre_m = polygon_centre(d.polygon);
    const auto rec = desk_records.find(d.id);
    const auto pc = person.find(d.id);
    info.searched =
        (rec != desk_records.end() && rec->second.searched) || person_desks.count(d.id) > 0 ||
        (pc != person.end() && 2 * pc->second.first >= pc->second.second && pc->second.second > 0);
    out.push_back(info);
  }
  return out;
}

void RobotAgent::Impl::ensure_person_travel() {
  if (grid.size() == 0) return;
  // A map change rebuilds the fields: the exploring robot changes cells (mostly unknown to free)
  // on every scan, and the incremental update reopens so much of each field through its heap
  // that fresh uniform marches are 2-3x cheaper (measured on the office run); the times are the
  // same (an update equals a fresh solve). On the same grid the speed map follows the changed
  // cells instead of being built again (reset() equals a new FmmTravelTimes).
  if (rebuild_travel || !person_travel || !pending_person_changes.empty()) forget_kept_travel();
  if (rebuild_travel || !person_travel) {
    person_travel = std::make_unique<reasoning::FmmTravelTimes>(
        grid, mapping::occupancy_of(nav_states), options.travel);
  } else if (!pending_person_changes.empty()) {
    person_travel->reset(mapping::occupancy_of(nav_states));
  }
  rebuild_travel = false;
  pending_person_changes.clear();
  // Unchanged outlines and frontier cells keep their fields (geometry::TravelTimeCache).
  for (const perception::Desk& d : desks)
    person_travel->set_desk(d.id, reasoning::outline_cells(grid, d.polygon));
  frontiers = pipeline.frontiers().frontiers();
  for (const mapping::Frontier& f : frontiers) person_travel->set_frontier(f.id, f.cells);
  frontier_infos = reasoning::frontier_infos(frontiers);
}

void RobotAgent::Impl::forget_kept_travel() {
  if (kept_travel.empty()) return;
  if (rebuild_travel || !person_travel) {
    kept_travel.clear();
    return;
  }
  const double speed_mps = person_travel->options().walking_speed_mps;
  // A cell x can lie on a path of time T from a to b only if |x - a| + |x - b| <= speed * T
  // (plus the places' radii): a change outside that ellipse alters neither the path nor a
  // shorter one through x.
  for (auto it = kept_travel.begin(); it != kept_travel.end();) {
    const KeptTravelTime& k = it->second;
    const double bound_m = k.time_s < reasoning::kUnreachable
                               ? speed_mps * k.time_s + k.reach_m
                               : std::numeric_limits<double>::infinity();
    bool hit = false;
    for (const auto& c : pending_person_changes) {
      const Eigen::Vector2d x = grid.center_of(c.cell);
      if ((x - k.from_m).norm() + (x - k.to_m).norm() <= bound_m) {
        hit = true;
        break;
      }
    }
    it = hit ? kept_travel.erase(it) : std::next(it);
  }
}

void RobotAgent::Impl::person_detected(double t, const Eigen::Vector2d& p) {
  ++counters.person_sightings;
  // A person waiting for the robot it called stands still to talk, not to search.
  const std::optional<PersonSighting> before = person_track.add(t, p, talking || call.has_value());
  if (!before) {
    event(t, "person-seen", {{"position_m", {p.x(), p.y()}}, {"first", true}});
    observe_person_searching(t, p);
    return;
  }
  const double unseen_s = t - before->time_s;
  if (unseen_s <= options.person_unseen_after_s) {
    if (labels.grid().size() > 0) labels.mark_path({before->position_m, p}, mapping::kPersonPath);
    observe_person_searching(t, p);
    return;
  }
  event(t, "person-seen",
        {{"position_m", {p.x(), p.y()}}, {"unseen_s", unseen_s}, {"first", false}});
  decide_now = true;
  decide_reason = DecisionTrigger::kPersonSeenAgain;
  observe_person_searching(t, p);
  // The oracle knows the person's searches for free; the other conditions estimate them.
  if (condition == Condition::kOracle) return;
  const auto t0 = Clock::now();
  estimate_route(t, *before, *person_track.last());
  timing.reasoning_s += seconds_since(t0);
}

void RobotAgent::Impl::hold_desk_stops(const std::vector<reasoning::Place>& stops) {
  for (const reasoning::Place& p : stops)
    if (p.kind == reasoning::Place::Kind::kDesk) hold_person_desk(p.id);
  mark_person_desks();
}

void RobotAgent::Impl::hold_person_desk(int desk_id) {
  person_desks.insert(desk_id);
  person_desk_marked.erase(desk_id);  // marked afresh by mark_person_desks
}

// The outlines of the desks held searched by the person, as the robot sees them now: an outline
// marked when the desk was half seen (the person searching at it, an answer) would cover only
// that half once the rest is seen, and a desk under half covered counts as open (desk_infos) and
// as the robot's search when its camera covers it.
void RobotAgent::Impl::mark_person_desks() {
  bool refreshed = false;
  for (const perception::Desk& d : desks) {
    if (!person_desks.count(d.id)) continue;
    const auto it = person_desk_marked.find(d.id);
    if (it != person_desk_marked.end() && it->second == d.polygon) continue;
    if (!refreshed) refresh_labels(), refreshed = true;
    mark_polygon(labels, d.polygon, mapping::kSearchedByPerson);
    person_desk_marked[d.id] = d.polygon;
  }
}

// The person stands where the robot's map has its body as an obstacle (the laser sees it) or
// next to a desk edge: travel times are taken from the nearest free cell within 0.75 m.
Eigen::Vector2d RobotAgent::Impl::snap_to_free(const Eigen::Vector2d& p) const {
  if (grid.size() == 0 || nav_states.size() != grid.size()) return p;
  const auto free_at = [&](const geometry::Cell& c) {
    return grid.contains(c) &&
           static_cast<mapping::CellState>(nav_states[grid.index(c)]) == mapping::CellState::kFree;
  };
  const geometry::Cell c0 = grid.cell_of(p);
  if (free_at(c0)) return p;
  const int max_r = static_cast<int>(std::ceil(0.75 / grid.resolution));
  std::optional<geometry::Cell> best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int r = 1; r <= max_r && !best; ++r) {
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != r) continue;  // the ring of radius r
        const geometry::Cell c{c0.x + dx, c0.y + dy};
        if (!free_at(c)) continue;
        const double d2 = (grid.center_of(c) - p).squaredNorm();
        if (d2 < best_d2) best_d2 = d2, best = c;
      }
    }
  }
  return best ? grid.center_of(*best) : p;
}

// Seen stays (thesis 3.1.1 person path layer; the desk counts as searched by the person): a run
// of sightings within observed_search_distance_m of a desk's outline, no gap over
// person_unseen_after_s, lasting observed_search_min_s (PersonTracker::find_stays). A stay seen
// before its desk was detected (the person searches the desks near the start while the robot has
// seen only their neighbours) counts once the desk is.
void RobotAgent::Impl::observe_person_searching(double t, const Eigen::Vector2d& p) {
  const StayRule rule{options.observed_search_distance_m, options.person_unseen_after_s,
                      options.observed_search_min_s};
  for (const PersonStay& stay : person_track.find_stays(desks, rule)) {
    hold_person_desk(stay.desk);
    // The person searched (its told desk or another): the plan it told is done.
    if (dialogue.told_next && stay.to_s >= dialogue.told_next->time_s) dialogue.told_next.reset();
    event(t, "person-seen-searching",
          {{"desk", stay.desk},
           {"position_m", {p.x(), p.y()}},
           {"stay_s", stay.to_s - stay.from_s},
           {"stay_from_s", stay.from_s},
           {"stay_to_s", stay.to_s}});
    decide_now = true;
    decide_reason = DecisionTrigger::kPersonSeenSearching;
  }
  mark_person_desks();
}

void RobotAgent::Impl::estimate_route(double t, const PersonSighting& from,
                                      const PersonSighting& to) {
  refresh_labels();
  ensure_person_travel();
  if (!person_travel) return;
  ++counters.estimations;
  reasoning::EstimationProblem problem;
  problem.origin = reasoning::Place::point(0, snap_to_free(from.position_m));
  problem.destination = reasoning::Place::point(1, snap_to_free(to.position_m));
  problem.elapsed_s = to.time_s - from.time_s;
  problem.desks = desk_infos();
  problem.frontiers = frontier_infos;
  const reasoning::EstimationResult r =
      reasoning::estimate_routes(problem, *person_travel, options.estimation);
  json fields = {{"from_s", from.time_s},          {"to_s", to.time_s},
                 {"elapsed_s", problem.elapsed_s}, {"candidates", estimation_json(r.candidates)},
                 {"nodes", r.nodes_visited},       {"reason", reason_json(r.reason)}};
  settle_estimation(t, "estimation", problem.origin, problem.destination, from.time_s, to.time_s,
                    r.candidates, std::move(fields));
}

// The outcome of an estimation (thesis 3.3.1, 4.1.1), logged as `type`: a unique candidate is
// written into the map and its desks held searched by the person (and kept when it passes
// through the unknown, for a vanished frontier); with several, the desks on all of them are held
// and the question policy may ask.
void RobotAgent::Impl::settle_estimation(double t, const char* type, const reasoning::Place& origin,
                                         const reasoning::Place& destination, double from_s,
                                         double to_s,
                                         const std::vector<reasoning::RouteCandidate>& candidates,
                                         json fields) {
  if (candidates.size() == 1) {
    const auto u =
        reasoning::reflect_estimation(labels, origin, destination, candidates, *person_travel);
    fields["written"] = u.written;
    fields["reflect"] = reason_json(u.reason);
    event(t, type, fields);
    hold_desk_stops(candidates[0].stops());
    store_estimation({candidates[0], origin, destination, from_s, to_s, {}});
    return;
  }
  if (candidates.empty()) {
    event(t, type, fields);
    return;
  }
  // Every candidate fits the elapsed time (thesis 3.3.1): a desk on all of them was searched
  // whichever is true. Only those are marked; the rest stays open (4.1.1: writing every candidate
  // would take too much from the robot) until an answer selects one.
  const std::vector<int> common = desks_on_every_route(candidates);
  fields["common_desks"] = common;
  for (const int id : common) hold_person_desk(id);
  mark_person_desks();
  const reasoning::QuestionDecision q = policy->on_estimation(candidates);
  fields["question_decision"] = reason_json(q.reason);
  event(t, type, fields);
  if (!q.question) return;
  PendingQuestion pq;
  pq.question = {*q.question, from_s, to_s};
  pq.about = QuestionTopic::kEstimation;
  pq.estimation = candidates;
  pq.origin = origin;
  pq.destination = destination;
  pq.reason = reason_json(q.reason);
  offer_question(t, std::move(pq));
}

// Keeps a written route that passes through the unknown, with the desks known now (those found
// later lie in the area that was unknown then).
void RobotAgent::Impl::store_estimation(const StoredEstimation& stored) {
  if (!stored.candidate.through_unknown() || stored.candidate.stay_time_s <= 0.0) return;
  StoredEstimation s = stored;
  for (const perception::Desk& d : desks) s.desks_then.insert(d.id);
  stored_estimations.push_back(std::move(s));
}

std::optional<Reestimation> reestimate_stored(const StoredEstimation& stored,
                                              const std::vector<reasoning::DeskInfo>& desks,
                                              const std::vector<reasoning::FrontierInfo>& frontiers,
                                              const reasoning::TravelTimeOracle& travel,
                                              const reasoning::RouteEstimationOptions& options) {
  std::set<int> live;
  for (const reasoning::FrontierInfo& f : frontiers)
    if (f.exists) live.insert(f.id);
  std::optional<int> vanished;
  for (const reasoning::RouteStep& step : stored.candidate.steps) {
    if (!step.is_passage()) continue;
    if (!live.count(step.at.id)) {
      vanished = step.at.id;
    } else if (!live.count(step.exit->id)) {
      vanished = step.exit->id;
    }
    if (vanished) break;
  }
  if (!vanished) return std::nullopt;
  Reestimation r;
  r.vanished_frontier = *vanished;
  for (const reasoning::DeskInfo& d : desks)
    if (!stored.desks_then.count(d.id)) r.area_desks.push_back(d);
  r.problem = reasoning::reestimation_problem(stored.candidate, *vanished, r.area_desks, frontiers);
  r.sub = reasoning::reestimate_after_vanished(stored.candidate, *vanished, r.area_desks, frontiers,
                                               travel, options);
  if (r.problem && r.sub)
    r.spliced = reasoning::splice_reestimation(stored.candidate, *r.problem, *r.sub, travel);
  return r;
}

// thesis 3.3.1 (end): a frontier a stored route passed through vanished (the map grew over it):
// the passage is estimated again within the newly known area, with its stay time as the elapsed
// time and the vanished frontier as the destination, and the route with the passage replaced is
// settled as an estimation is. Runs before a prediction, on the frontiers ensure_person_travel()
// has just taken.
void RobotAgent::Impl::reestimate_vanished(double t) {
  if (stored_estimations.empty() || !person_travel) return;
  for (std::size_t i = 0; i < stored_estimations.size();) {
    const auto t0 = Clock::now();
    const std::optional<Reestimation> r = reestimate_stored(
        stored_estimations[i], desk_infos(), frontier_infos, *person_travel, options.estimation);
    if (!r) {
      ++i;
      continue;
    }
    const StoredEstimation st = std::move(stored_estimations[i]);
    stored_estimations.erase(stored_estimations.begin() + static_cast<std::ptrdiff_t>(i));
    ++counters.estimations;
    json area_ids = json::array();
    for (const reasoning::DeskInfo& d : r->area_desks) area_ids.push_back(d.id);
    json fields = {{"from_s", st.from_s},
                   {"to_s", st.to_s},
                   {"vanished_frontier", r->vanished_frontier},
                   {"stored", estimation_json({st.candidate})},
                   {"area_desks", area_ids},
                   {"candidates", estimation_json(r->spliced)}};
    if (r->problem) {
      fields["elapsed_s"] = r->problem->problem.elapsed_s;
      fields["sub_origin"] = reasoning::to_string(r->problem->problem.origin);
      fields["sub_destination"] = reasoning::to_string(r->problem->problem.destination);
    }
    if (!r->sub) {
      event(t, "re-estimation", fields);
      timing.reasoning_s += seconds_since(t0);
      continue;
    }
    fields["sub_candidates"] = estimation_json(r->sub->candidates);
    fields["nodes"] = r->sub->nodes_visited;
    fields["reason"] = reason_json(r->sub->reason);
    refresh_labels();
    settle_estimation(t, "re-estimation", st.origin, st.destination, st.from_s, st.to_s, r->spliced,
                      std::move(fields));
    timing.reasoning_s += seconds_since(t0);
  }
}

// thesis 3.3.2 (end): while the person is unseen, a written prediction whose first stop was a
// frontier that vanished restarts at the desk or frontier nearest to that frontier, reached from
// the last sighting (reasoning::restart_after_vanished); the restarted route is written instead.
// False when there is nothing to restart (the normal prediction runs).
bool RobotAgent::Impl::restart_vanished_prediction(double t, const reasoning::Place& person,
                                                   const reasoning::TravelTimeOracle& travel) {
  if (!reflected_prediction || reflected_prediction->stops.empty()) return false;
  const reasoning::Place& first = reflected_prediction->stops.front();
  if (first.kind != reasoning::Place::Kind::kFrontier) return false;
  for (const mapping::Frontier& f : frontiers)
    if (f.id == first.id) return false;
  const double unseen_s = t - person_track.last()->time_s;
  const reasoning::PredictionResult r =
      reasoning::restart_after_vanished(*reflected_prediction, person, unseen_s, desk_infos(),
                                        frontier_infos, travel, options.prediction);
  json fields = {
      {"person_m", {person_track.last()->position_m.x(), person_track.last()->position_m.y()}},
      {"unseen_s", unseen_s},
      {"vanished_frontier", first.id},
      {"stored", prediction_json({*reflected_prediction})},
      {"horizon_s", r.horizon_s},
      {"candidates", prediction_json(r.candidates)},
      {"reason", reason_json(r.reason)}};
  reflected_prediction.reset();
  if (r.candidates.empty()) {
    event(t, "prediction-restart", fields);
    return false;
  }
  labels.clear_coverage(mapping::kPredictedForPerson);
  const auto u = reasoning::reflect_prediction(labels, person, r.candidates, *person_travel);
  fields["written"] = u.written;
  event(t, "prediction-restart", fields);
  reflected_prediction = r.candidates[0];
  reflected_stops = r.candidates[0].stops;
  reflected_from_s = person_track.last()->time_s;
  return true;
}

void RobotAgent::Impl::predict_route(double t) {
  if (!person_track.last() || condition == Condition::kOracle) return;
  const auto t0 = Clock::now();
  mark_person_desks();
  refresh_labels();
  ensure_person_travel();
  if (!person_travel) return;
  ++counters.predictions;
  last_prediction_s = t;
  // thesis 3.3.2: while unseen, from the last sighting with the elapsed time added.
  const bool in_view = person_track.seen_within(t, 1.0 / options.camera_rate_hz);
  if (kept_travel_from_s != person_track.last()->time_s) {
    kept_travel.clear();
    kept_travel_from_s = person_track.last()->time_s;
  }
  std::map<int, std::vector<geometry::Cell>> desk_cells;
  for (const perception::Desk& d : desks)
    desk_cells[d.id] = reasoning::outline_cells(grid, d.polygon);
  const KeptTravelTimes travel(*person_travel, desk_cells, frontiers, kept_travel);
  const reasoning::Place person =
      reasoning::Place::point(2, snap_to_free(person_track.last()->position_m));
  timing.reasoning_s += seconds_since(t0);
  reestimate_vanished(t);  // times itself
  const auto t1 = Clock::now();
  if (!in_view && restart_vanished_prediction(t, person, travel)) {
    timing.reasoning_s += seconds_since(t1);
    return;
  }
  const reasoning::PredictionResult r =
      reasoning::predict_routes(person, t - person_track.last()->time_s, desk_infos(),
                                frontier_infos, travel, options.prediction);
  json fields = {
      {"person_m", {person_track.last()->position_m.x(), person_track.last()->position_m.y()}},
      {"unseen_s", t - person_track.last()->time_s},
      {"candidates", prediction_json(r.candidates)},
      {"reason", reason_json(r.reason)}};
  if (r.candidates.size() == 1) {
    const std::vector<reasoning::Place>& stops = r.candidates[0].stops;
    const bool same =
        reflected_from_s == person_track.last()->time_s &&
        std::equal(stops.begin(), stops.end(), reflected_stops.begin(), reflected_stops.end(),
                   [](const auto& a, const auto& b) { return a.same_as(b); });
    if (!in_view && same) {
      // The route written from this sighting still holds: its paths are not marched again.
      fields["written"] = "kept";
    } else {
      labels.clear_coverage(mapping::kPredictedForPerson);
      const auto u = reasoning::reflect_prediction(labels, person, r.candidates, *person_travel);
      fields["written"] = u.written;
      reflected_stops = stops;
      reflected_from_s = person_track.last()->time_s;
      reflected_prediction = r.candidates[0];
    }
    event(t, "prediction", fields);
  } else if (r.candidates.size() > 1 && !in_view) {
    // A question would send the robot to where the person was last seen.
    fields["question_decision"] = {
        {"rule", "person-unseen"},
        {"thesis", "3.3.2"},
        {"detail",
         "the person is out of sight: the prediction runs from its last sighting and "
         "no question is asked"}};
    event(t, "prediction", fields);
  } else if (r.candidates.size() > 1) {
    reasoning::QuestionDecision q = policy->on_prediction(r.candidates);
    if (q.question && intention_known(t)) {
      // The person said where it goes next: asking again cannot change the plan.
      q.question.reset();
      q.reason = {"intention-known",
                  "4.1.1",
                  "the person said it searches desk " + std::to_string(dialogue.told_next->desk) +
                      " next; that answer still holds",
                  q.reason.candidates,
                  t - dialogue.told_next->time_s,
                  options.told_intention_max_s};
    }
    fields["question_decision"] = reason_json(q.reason);
    event(t, "prediction", fields);
    if (q.question && !dialogue.pending) {
      PendingQuestion pq;
      pq.question = {*q.question, t, t};
      pq.about = QuestionTopic::kPrediction;
      pq.prediction = r.candidates;
      pq.origin = person;
      pq.reason = reason_json(q.reason);
      offer_question(t, std::move(pq));
    }
  } else {
    event(t, "prediction", fields);
  }
  timing.reasoning_s += seconds_since(t1);
}

void RobotAgent::Impl::offer_question(double t, PendingQuestion q) {
  if (!robot_may_ask(condition)) return;
  // The cooldown counts from the end of the last dialogue either way: while talking the person
  // neither searches nor walks, so nothing new about it can be learnt then.
  const double since_s = dialogue.since_last_s(t);
  if (since_s < options.ask_cooldown_s && q.about == QuestionTopic::kEstimation) {
    // thesis 4.1.1: the candidates stay until the person's answer selects one; the robot does
    // not see that stretch again, so the question waits out the cooldown (want_to_ask) rather
    // than being lost. A later estimation question replaces it.
    event(t, "question-deferred",
          {{"question", question_json(q.question)},
           {"about", to_string(q.about)},
           {"reason",
            {{"rule", "ask-cooldown"},
             {"thesis", "4.1.1"},
             {"detail", "a dialogue ended too recently: asked once the cooldown has passed"},
             {"value", since_s},
             {"threshold", options.ask_cooldown_s}}}});
    dialogue.deferred = std::move(q);
    return;
  }
  if (since_s < options.ask_cooldown_s) {
    event(t, "question-skipped",
          {{"text", reasoning::text_of(q.question.question)},
           {"about", to_string(q.about)},
           {"reason",
            {{"rule", "ask-cooldown"},
             {"detail", "a dialogue ended too recently"},
             {"value", since_s},
             {"threshold", options.ask_cooldown_s}}}});
    return;
  }
  // An estimation question replaces a waiting prediction question (the past is not seen again).
  if (dialogue.pending && dialogue.pending->about == QuestionTopic::kEstimation &&
      q.about == QuestionTopic::kPrediction)
    return;
  q.created_s = t;
  if (q.about == QuestionTopic::kEstimation)
    dialogue.deferred.reset();  // the newer stretch replaces a waiting one
  event(t, "question-planned",
        {{"question", question_json(q.question)},
         {"about", to_string(q.about)},
         {"reason", q.reason}});
  dialogue.pending = std::move(q);
  decide_now = true;
  decide_reason = DecisionTrigger::kQuestionPlanned;
}

// thesis 4.3.2 / 4.4.1: the detected desk whose centre's bearing from the person lies closest to
// the pointing direction, within the 20 degree margin.
std::optional<int> RobotAgent::Impl::pointed_desk(const Eigen::Vector2d& from,
                                                  double yaw_rad) const {
  std::vector<geometry::Viewpoint> centres;
  for (const perception::Desk& d : desks) {
    if (d.polygon.size() < 3 || geometry::point_polygon_distance(d.polygon, from) <= 0.0) continue;
    centres.push_back({polygon_centre(d.polygon), geometry::ViewpointKind::kDesk, d.id});
  }
  const auto match = geometry::match_pointing(from, yaw_rad, centres);
  if (!match) return std::nullopt;
  return centres[match->viewpoint].id;
}

// The person told where it searches next. It walks at about 1 m/s against the robot's 0.3 m/s:
// the desk is searched before the robot could get there, so it is left to the person (marked
// searched by the person, thesis 3.4: areas "estimated to be searched by humans" are not the
// robot's).
void RobotAgent::Impl::person_intends(double t, int desk_id, const char* source) {
  const auto it = std::find_if(desks.begin(), desks.end(),
                               [&](const perception::Desk& d) { return d.id == desk_id; });
  if (it == desks.end()) return;
  dialogue.told_next = ToldIntention{desk_id, t};
  hold_person_desk(desk_id);
  mark_person_desks();
  event(t, "person-intention",
        {{"desk", desk_id},
         {"source", source},
         {"reason",
          {{"rule", "told-intention"},
           {"thesis", "4.3.2"},
           {"detail", "the person searches this desk next: left to the person"}}}});
  decide_now = true;
  decide_reason = DecisionTrigger::kPersonIntention;
}

bool RobotAgent::Impl::intention_known(double t) const {
  return dialogue.told_next && t - dialogue.told_next->time_s < options.told_intention_max_s &&
         !person_track.seen_searching(dialogue.told_next->desk);
}

void RobotAgent::dialogue_ended(double time_s) { impl_->dialogue.last_dialogue_end_s = time_s; }

std::optional<RobotQuestion> RobotAgent::want_to_ask(double time_s) {
  Impl& m = *impl_;
  if (!m.dialogue.pending && m.dialogue.deferred && !m.talking &&
      m.dialogue.since_last_s(time_s) >= m.options.ask_cooldown_s) {
    PendingQuestion q = std::move(*m.dialogue.deferred);
    m.dialogue.deferred.reset();
    q.created_s = time_s;
    m.event(time_s, "question-planned",
            {{"question", question_json(q.question)},
             {"about", to_string(q.about)},
             {"deferred", true},
             {"reason", q.reason}});
    m.dialogue.pending = std::move(q);
    m.decide_now = true;
    m.decide_reason = DecisionTrigger::kQuestionPlanned;
  }
  // While the person's call is on, the person asks first.
  if (!m.dialogue.pending || !robot_may_ask(m.condition) || m.talking || m.call)
    return std::nullopt;
  if (time_s - m.dialogue.pending->created_s > m.options.approach_timeout_s) {
    m.event(time_s, "question-dropped",
            {{"question", question_json(m.dialogue.pending->question)},
             {"reason",
              {{"rule", "approach-timeout"},
               {"detail", "the robot did not get near the person in time"},
               {"value", time_s - m.dialogue.pending->created_s},
               {"threshold", m.options.approach_timeout_s}}}});
    m.dialogue.pending.reset();
    m.decide_now = true;
    m.decide_reason = DecisionTrigger::kQuestionDropped;
    return std::nullopt;
  }
  if (!m.person_track.in_last_frame() || !m.person_track.last()) return std::nullopt;
  if (!m.person_track.seen_within(time_s, 1.0 / m.options.camera_rate_hz)) return std::nullopt;
  if ((m.person_track.last()->position_m - m.pose.position()).norm() > m.options.ask_distance_m)
    return std::nullopt;
  m.dialogue.asked = std::move(m.dialogue.pending);
  m.dialogue.pending.reset();
  m.dialogue.last_question_s = time_s;
  m.event(
      time_s, "question",
      {{"question", question_json(m.dialogue.asked->question)},
       {"about", to_string(m.dialogue.asked->about)},
       {"candidates", m.dialogue.asked->about == QuestionTopic::kEstimation
                          ? estimation_json(m.dialogue.asked->estimation)
                          : prediction_json(m.dialogue.asked->prediction)},
       {"person_m", {m.person_track.last()->position_m.x(), m.person_track.last()->position_m.y()}},
       {"reason", m.dialogue.asked->reason}});
  return m.dialogue.asked->question;
}

void RobotAgent::hear(const RobotQuestion& question, const reasoning::Answer& answer,
                      double time_s) {
  Impl& m = *impl_;
  const auto t0 = Clock::now();
  m.decide_now = true;
  m.decide_reason = DecisionTrigger::kAnswerHeard;
  if (!m.dialogue.asked) {
    m.event(time_s, "answer", {{"answer", answer_json(answer)}, {"ignored", true}});
    return;
  }
  PendingQuestion q = std::move(*m.dialogue.asked);
  m.dialogue.asked.reset();
  const Eigen::Vector2d person =
      m.person_track.last() ? m.person_track.last()->position_m : m.pose.position();
  const bool est = q.about == QuestionTopic::kEstimation;
  const auto stops = est ? reasoning::stops_of(q.estimation) : reasoning::stops_of(q.prediction);
  const reasoning::Selection sel =
      reasoning::apply_answer(question.question, answer, stops, person, q.remaining);
  json fields = {{"question", question_json(question)},
                 {"answer", answer_json(answer)},
                 {"remaining", sel.remaining},
                 {"reason", reason_json(sel.reason)}};
  if (sel.selected) {
    fields["selected"] = *sel.selected;
    fields["selected_stops"] = stops_json(stops[*sel.selected]);
    m.refresh_labels();
    m.ensure_person_travel();
    if (m.person_travel) {
      if (est) {
        const auto u = reasoning::reflect_estimation(
            m.labels, q.origin, q.destination, {q.estimation[*sel.selected]}, *m.person_travel);
        fields["written"] = u.written;
        m.hold_desk_stops(q.estimation[*sel.selected].stops());
        m.store_estimation({q.estimation[*sel.selected],
                            q.origin,
                            q.destination,
                            question.about_from_s,
                            question.about_to_s,
                            {}});
      } else {
        m.labels.clear_coverage(mapping::kPredictedForPerson);
        const auto u = reasoning::reflect_prediction(
            m.labels, q.origin, {q.prediction[*sel.selected]}, *m.person_travel);
        fields["written"] = u.written;
        // The selected route is what the map shows now (thesis 3.3.2: a restart keeps it).
        m.reflected_prediction = q.prediction[*sel.selected];
        m.reflected_stops = q.prediction[*sel.selected].stops;
        if (m.person_track.last()) m.reflected_from_s = m.person_track.last()->time_s;
      }
    }
  }
  m.event(time_s, "answer", fields);
  // "Where will you search next?" answered by pointing: the pointed desk is the person's plan.
  if (!est) {
    if (const auto* p = std::get_if<reasoning::PointedDirection>(&answer)) {
      if (const auto desk = m.pointed_desk(person, p->yaw_rad)) {
        m.person_intends(time_s, *desk, "answer");
      }
    }
  }
  m.timing.reasoning_s += seconds_since(t0);
}

void RobotAgent::called(const Eigen::Vector2d& person_m, double time_s) {
  Impl& m = *impl_;
  if (!person_may_ask(m.condition) || m.call || m.talking) return;
  const auto t0 = Clock::now();
  // thesis 4.2, 4.3.1: the robot answers and stops what it does to come to the person.
  m.call = PersonCall{person_m, time_s, CallState::kComing, time_s};
  m.route.clear();
  m.face_yaw_rad.reset();
  m.at_goal = false;
  m.activity = RobotActivity::kApproachingPerson;
  m.event(time_s, "call-answered",
          {{"text", "Is there anything I can help?"},
           {"person_m", {person_m.x(), person_m.y()}},
           {"distance_m", (person_m - m.pose.position()).norm()},
           {"reason",
            {{"rule", "person-called"},
             {"thesis", "4.3.1"},
             {"detail", "the person called the robot's attention: it comes to face the person"},
             {"threshold", m.options.ask_distance_m}}}});
  // thesis 4.3.3: the robot turns to the voice: the person is seen where it called (a sighting,
  // which starts a route estimation when it had been out of sight).
  m.person_detected(time_s, person_m);
  m.timing.reasoning_s += seconds_since(t0);
}

CallState RobotAgent::call_state() const {
  return impl_->call ? impl_->call->state : CallState::kNone;
}

RobotReply RobotAgent::answer(const reasoning::PersonQuestion& question,
                              const Eigen::Vector2d& person_m, double time_s) {
  Impl& m = *impl_;
  const auto t0 = Clock::now();
  if (m.action && m.action->kind != reasoning::ActionKind::kNone)
    m.history.next_viewpoint = m.action->position_m;
  else
    m.history.next_viewpoint.reset();
  if (m.call) {
    // The person waited for the robot it called (seen at the call, standing since): a sighting
    // that starts no estimation. The call is over; the robot decides anew after the dialogue.
    m.call.reset();
    m.person_track.add(time_s, person_m, /*talking=*/true);
    m.decide_now = true;
    m.decide_reason = DecisionTrigger::kPersonCalled;
  } else {
    // thesis 4.3.3: the robot turns to the person who asks: the person is seen there (a
    // sighting, which starts a route estimation when it had been out of sight).
    m.person_detected(time_s, person_m);
  }
  RobotReply reply;
  reply.answer =
      reasoning::answer_person(m.pose.position(), person_m, question, m.history, m.options.answers);
  if (reply.answer.target) reply.indicated_points_m.push_back(*reply.answer.target);
  for (int id : reply.answer.cluster_desk_ids) {
    for (std::size_t i = 0; i < m.history.searched_desk_ids.size(); ++i)
      if (m.history.searched_desk_ids[i] == id)
        reply.indicated_points_m.push_back(polygon_centre(m.history.searched_desks[i]));
  }
  const char* text = reasoning::text_of(question);
  json pts = json::array();
  for (const auto& p : reply.indicated_points_m) pts.push_back({p.x(), p.y()});
  json fields = {{"question", text},
                 {"kind", reasoning::to_string(reply.answer.kind)},
                 {"person_m", {person_m.x(), person_m.y()}},
                 {"indicated_points_m", pts},
                 {"cluster_desks", reply.answer.cluster_desk_ids},
                 {"reason", reason_json(reply.answer.reason)}};
  if (const auto* h = std::get_if<reasoning::HaveYouSearchedThere>(&question))
    fields["pointing_yaw_rad"] = h->pointing_yaw_rad;
  m.event(time_s, "reply", fields);
  // The person points at the desk it means to search: after a No it goes there (thesis 5.4:
  // people asked about their next target and avoided the robot's); after a Yes it chooses anew.
  if (const auto* h = std::get_if<reasoning::HaveYouSearchedThere>(&question)) {
    if (reply.answer.kind == reasoning::RobotAnswer::Kind::kNo) {
      if (const auto desk = m.pointed_desk(person_m, h->pointing_yaw_rad)) {
        m.person_intends(time_s, *desk, "person-question");
      }
    } else {
      m.dialogue.told_next.reset();
    }
  }
  m.timing.reasoning_s += seconds_since(t0);
  return reply;
}

void RobotAgent::oracle(const OracleFeed& feed, double time_s) {
  Impl& m = *impl_;
  if (m.grid.size() == 0) return;
  const std::vector<Eigen::Vector2d> next_outline =
      feed.next_desk_outline ? *feed.next_desk_outline : std::vector<Eigen::Vector2d>{};
  // Most steps bring nothing new: the maps are refreshed only when something is to be marked.
  if (m.oracle_marked >= feed.searched_desk_outlines.size() && next_outline == m.oracle_next)
    return;
  m.refresh_labels();
  bool changed = false;
  // Outlines arrive cumulatively; only new ones are marked.
  while (m.oracle_marked < feed.searched_desk_outlines.size()) {
    mark_polygon(m.labels, feed.searched_desk_outlines[m.oracle_marked],
                 mapping::kSearchedByPerson);
    ++m.oracle_marked;
    changed = true;
  }
  const std::vector<Eigen::Vector2d> next =
      feed.next_desk_outline ? *feed.next_desk_outline : std::vector<Eigen::Vector2d>{};
  if (next != m.oracle_next) {
    m.labels.clear_coverage(mapping::kPredictedForPerson);
    mark_polygon(m.labels, next, mapping::kPredictedForPerson);
    m.oracle_next = next;
    changed = true;
  }
  if (changed) {
    json n = json::array();
    for (const auto& p : next) n.push_back({p.x(), p.y()});
    m.event(time_s, "oracle",
            {{"person_m", {feed.person_m.x(), feed.person_m.y()}},
             {"searched_desks", feed.searched_desk_outlines.size()},
             {"next_desk_outline", n}});
  }
}

}  // namespace coseek::robot
