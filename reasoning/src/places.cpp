#include "coseek/reasoning/places.hpp"

#include <algorithm>

#include "coseek/core/error.hpp"

namespace coseek::reasoning {

const char* kind_name(Place::Kind k) {
  switch (k) {
    case Place::Kind::kDesk:
      return "desk";
    case Place::Kind::kFrontier:
      return "frontier";
    case Place::Kind::kPoint:
      return "point";
  }
  return "?";
}

std::string to_string(const Place& p) {
  return std::string(kind_name(p.kind)) + " " + std::to_string(p.id);
}

StraightLineTravelTimes::StraightLineTravelTimes(double speed_mps, double same_frontier_min_stay_s)
    : speed_mps_(speed_mps), same_frontier_min_stay_s_(same_frontier_min_stay_s) {
  if (!(speed_mps > 0.0)) throw Error("walking speed must be positive");
}

double StraightLineTravelTimes::time_s(const Place& from, const Place& to) const {
  return (to.position_m - from.position_m).norm() / speed_mps_;
}

double StraightLineTravelTimes::min_stay_s(const Place& a, const Place& b) const {
  // thesis 3.3.1: 5 s when leaving and re-entering at the same frontier.
  if (a.same_as(b)) return same_frontier_min_stay_s_;
  return (b.position_m - a.position_m).norm() / speed_mps_;
}

TableTravelTimes::Key TableTravelTimes::key_of(const Place& a, const Place& b) {
  auto ka = a.key();
  auto kb = b.key();
  if (kb < ka) std::swap(ka, kb);
  return {std::get<0>(ka), std::get<1>(ka), std::get<0>(kb), std::get<1>(kb)};
}

void TableTravelTimes::set_time(const Place& a, const Place& b, double seconds) {
  times_[key_of(a, b)] = seconds;
}

void TableTravelTimes::set_min_stay(const Place& a, const Place& b, double seconds) {
  stays_[key_of(a, b)] = seconds;
}

double TableTravelTimes::time_s(const Place& from, const Place& to) const {
  if (auto it = times_.find(key_of(from, to)); it != times_.end()) return it->second;
  if (fallback_ != nullptr) return fallback_->time_s(from, to);
  return from.same_as(to) ? 0.0 : kUnreachable;
}

double TableTravelTimes::min_stay_s(const Place& a, const Place& b) const {
  if (auto it = stays_.find(key_of(a, b)); it != stays_.end()) return it->second;
  if (fallback_ != nullptr) return fallback_->min_stay_s(a, b);
  return a.same_as(b) ? same_frontier_min_stay_s_ : kUnreachable;
}

}  // namespace coseek::reasoning
