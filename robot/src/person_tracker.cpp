#include "person_tracker.hpp"

#include "coseek/geometry/pointing.hpp"

namespace coseek::robot {

std::optional<PersonSighting> PersonTracker::add(double time_s, const Eigen::Vector2d& position_m,
                                                 bool talking) {
  std::optional<PersonSighting> before;
  if (!sightings_.empty()) before = sightings_.back();
  sightings_.push_back(PersonSighting{time_s, position_m, talking});
  return before;
}

std::optional<PersonStay> PersonTracker::scan_for_stay(StayScan& scan, int desk,
                                                       const StayRule& rule) const {
  for (; scan.next < sightings_.size(); ++scan.next) {
    const PersonSighting& s = sightings_[scan.next];
    const bool near = !s.talking && geometry::point_polygon_distance(scan.polygon, s.position_m) <=
                                        rule.distance_m;
    if (!near) {
      scan.run_start_s.reset();
      continue;
    }
    if (!scan.run_start_s || s.time_s - scan.last_s > rule.max_gap_s) scan.run_start_s = s.time_s;
    scan.last_s = s.time_s;
    if (s.time_s - *scan.run_start_s >= rule.min_s - 1e-9) {
      ++scan.next;
      return PersonStay{desk, *scan.run_start_s, s.time_s};
    }
  }
  return std::nullopt;
}

std::vector<PersonStay> PersonTracker::find_stays(const std::vector<perception::Desk>& desks,
                                                  const StayRule& rule) {
  std::vector<PersonStay> found;
  for (const perception::Desk& d : desks) {
    if (seen_searching_.count(d.id) || d.polygon.size() < 3) continue;
    StayScan& scan = stay_scans_[d.id];
    if (scan.polygon != d.polygon) scan = StayScan{d.polygon, 0, std::nullopt, 0.0};
    if (const std::optional<PersonStay> stay = scan_for_stay(scan, d.id, rule)) {
      seen_searching_.insert(d.id);
      found.push_back(*stay);
    }
  }
  return found;
}

}  // namespace coseek::robot
