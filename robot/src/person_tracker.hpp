#pragma once
// What the robot has seen of the person (private header): its sightings in time order, the last
// one, and the stays near desks that show it searching them (thesis 3.1.1: the person path layer;
// a desk the person was seen searching counts as searched by the person).

#include <map>
#include <optional>
#include <set>
#include <vector>

#include <Eigen/Core>

#include "coseek/perception/desk.hpp"

namespace coseek::robot {

struct PersonSighting {
  double time_s = 0.0;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  bool talking = false;  // seen during a dialogue: standing still then is no search
};

// A run of sightings near a desk outline long enough to be a search.
struct PersonStay {
  int desk = 0;
  double from_s = 0.0;
  double to_s = 0.0;
};

struct StayRule {
  double distance_m = 1.3;  // within this of the outline
  double max_gap_s = 2.0;   // a longer gap between sightings ends the run
  double min_s = 3.0;       // lasting at least this
};

class PersonTracker {
 public:
  // Adds a sighting; returns the one before (none for the first).
  std::optional<PersonSighting> add(double time_s, const Eigen::Vector2d& position_m, bool talking);
  // The last sighting; null before the first.
  [[nodiscard]] const PersonSighting* last() const {
    return sightings_.empty() ? nullptr : &sightings_.back();
  }
  // The last sighting is at most `period_s` old (the person is in view at that camera rate).
  [[nodiscard]] bool seen_within(double time_s, double period_s) const {
    return !sightings_.empty() && time_s - sightings_.back().time_s <= period_s + 1e-6;
  }

  // The stays the sightings show at `desks` not yet seen searched, in the desks' order; those
  // desks count as seen searched from now on. The sightings are checked against the outlines as
  // they are now, so a stay seen before its desk was detected counts once the desk is; a changed
  // outline is checked again from the first sighting. Sightings during a dialogue do not count
  // (the person stands still to talk, not to search).
  std::vector<PersonStay> find_stays(const std::vector<perception::Desk>& desks,
                                     const StayRule& rule);
  [[nodiscard]] bool seen_searching(int desk) const { return seen_searching_.count(desk) > 0; }

  // Whether the last camera frame showed the person.
  void set_in_last_frame(bool seen) { in_last_frame_ = seen; }
  [[nodiscard]] bool in_last_frame() const { return in_last_frame_; }

 private:
  // Per desk id: how far the sightings have been checked for a stay near its outline.
  struct StayScan {
    std::vector<Eigen::Vector2d> polygon;  // the outline the scan is for (a new one rescans)
    std::size_t next = 0;                  // first sighting not yet checked
    std::optional<double> run_start_s;     // start of the current run of sightings near it
    double last_s = 0.0;                   // the run's last sighting
  };
  [[nodiscard]] std::optional<PersonStay> scan_for_stay(StayScan& scan, int desk,
                                                        const StayRule& rule) const;

  std::vector<PersonSighting> sightings_;
  std::map<int, StayScan> stay_scans_;
  std::set<int> seen_searching_;  // desks the robot saw the person search
  bool in_last_frame_ = false;
};

}  // namespace coseek::robot
