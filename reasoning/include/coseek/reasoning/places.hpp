#pragma once
// What the reasoning layer knows of the world: desks, frontiers and points, and the travel times
// between them. Everything here is a plain value; travel times come from an abstract oracle so that
// route estimation and prediction run on tables in tests and on FMM fields on a robot.

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Core>

namespace coseek::reasoning {

inline constexpr double kUnreachable = std::numeric_limits<double>::infinity();

// A detected desk as the reasoning layer needs it (maps 1:1 onto perception::Desk by id; the
// centre is the polygon's centroid in the map frame).
struct DeskInfo {
  int id = 0;
  Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();
  // Searched by the robot or the person already; prediction skips such desks (thesis 3.3.2).
  bool searched = false;
};

// A frontier (maps 1:1 onto mapping::Frontier by id; centre = centroid, length in metres).
struct FrontierInfo {
  int id = 0;
  Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();
  double length_m = 0.0;
  // False once the map grew over it; stored candidates through it are then re-estimated.
  bool exists = true;
};

// A place a route can start at, stop at or end at.
struct Place {
  enum class Kind : std::uint8_t { kDesk, kFrontier, kPoint };
  Kind kind = Kind::kPoint;
  // Desk or frontier id; for points an id chosen by the caller (e.g. the observation index), so
  // that tables can name them.
  int id = 0;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();

  [[nodiscard]] static Place desk(const DeskInfo& d) { return {Kind::kDesk, d.id, d.centre_m}; }
  [[nodiscard]] static Place frontier(const FrontierInfo& f) {
    return {Kind::kFrontier, f.id, f.centre_m};
  }
  [[nodiscard]] static Place point(int id, const Eigen::Vector2d& p) {
    return {Kind::kPoint, id, p};
  }
  [[nodiscard]] std::tuple<Kind, int> key() const { return {kind, id}; }
  [[nodiscard]] bool same_as(const Place& o) const { return key() == o.key(); }
};

[[nodiscard]] std::string to_string(const Place& p);  // "desk 3", "frontier 1", "point 0"
[[nodiscard]] const char* kind_name(Place::Kind k);   // "desk", "frontier", "point"

// Travel times for the person (seconds). Implementations: a table (tests, scenarios), straight
// lines at walking speed, and later an adapter over the FMM field cache.
class TravelTimeOracle {
 public:
  virtual ~TravelTimeOracle() = default;
  // Least travel time through known free space; kUnreachable when there is no path.
  [[nodiscard]] virtual double time_s(const Place& from, const Place& to) const = 0;
  // thesis 3.3.1: least travel time through open unknown space between two frontiers, the minimum
  // time a person passing a ~ b in the unknown must have stayed there (5 s when a == b).
  [[nodiscard]] virtual double min_stay_s(const Place& frontier_a,
                                          const Place& frontier_b) const = 0;
  // min_stay_s(a, b) where it is at most limit_s; beyond, any finite value above limit_s when b
  // can be reached that way, kUnreachable when not. A route estimation only compares minimum
  // stays with its elapsed time, so this answers it the same; an oracle may answer it faster.
  [[nodiscard]] virtual double min_stay_within_s(const Place& frontier_a, const Place& frontier_b,
                                                 double limit_s) const {
    static_cast<void>(limit_s);
    return min_stay_s(frontier_a, frontier_b);
  }
};

// thesis 3.3.1: leaving and re-entering the unknown at the same frontier takes at least 5 s.
inline constexpr double kSameFrontierMinStayS = 5.0;

// Straight-line travel at a constant walking speed; the minimum stay between two frontiers is the
// straight-line distance at the same speed (never below same_frontier_min_stay_s when a == b).
class StraightLineTravelTimes final : public TravelTimeOracle {
 public:
  explicit StraightLineTravelTimes(double speed_mps,
                                   double same_frontier_min_stay_s = kSameFrontierMinStayS);
  [[nodiscard]] double time_s(const Place& from, const Place& to) const override;
  [[nodiscard]] double min_stay_s(const Place& a, const Place& b) const override;

 private:
  double speed_mps_;
  double same_frontier_min_stay_s_;
};

// Explicit symmetric tables of travel times and minimum stays, keyed by (kind, id). A pair not in
// the table goes to the fallback oracle when there is one; otherwise a place to itself takes 0 s,
// a frontier to itself stays the 5 s minimum, and anything else is kUnreachable.
class TableTravelTimes final : public TravelTimeOracle {
 public:
  explicit TableTravelTimes(const TravelTimeOracle* fallback = nullptr,
                            double same_frontier_min_stay_s = kSameFrontierMinStayS)
      : fallback_(fallback), same_frontier_min_stay_s_(same_frontier_min_stay_s) {}

  // Sets the time both ways.
  void set_time(const Place& a, const Place& b, double seconds);
  void set_min_stay(const Place& frontier_a, const Place& frontier_b, double seconds);

  [[nodiscard]] double time_s(const Place& from, const Place& to) const override;
  [[nodiscard]] double min_stay_s(const Place& a, const Place& b) const override;

 private:
  using Key = std::tuple<Place::Kind, int, Place::Kind, int>;
  [[nodiscard]] static Key key_of(const Place& a, const Place& b);
  std::map<Key, double> times_;
  std::map<Key, double> stays_;
  const TravelTimeOracle* fallback_;
  double same_frontier_min_stay_s_;
};

}  // namespace coseek::reasoning
