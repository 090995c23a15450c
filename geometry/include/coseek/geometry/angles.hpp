#pragma once
// Directions in the plane and angular intervals with wrap-around at +-pi. Radians throughout.

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/pose.hpp"

namespace coseek::geometry {

// Signed smallest rotation from b to a, in (-pi, pi].
[[nodiscard]] inline double angle_difference(double a, double b) { return wrap_angle(a - b); }

// Direction of the vector from `from` to `to`.
[[nodiscard]] inline double bearing(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  return std::atan2(to.y() - from.y(), to.x() - from.x());
}

// The directions swept counter-clockwise from start_rad through width_rad (0 <= width <= 2 pi).
struct AngularInterval {
  double start_rad = 0.0;
  double width_rad = 0.0;

  // Counter-clockwise from `from_rad` to `to_rad` (crossing the seam if needed).
  [[nodiscard]] static AngularInterval from_bounds(double from_rad, double to_rad) {
    double w = std::fmod(to_rad - from_rad, 2.0 * kPi);
    if (w < 0.0) w += 2.0 * kPi;
    return {wrap_angle(from_rad), w};
  }
  [[nodiscard]] static AngularInterval centered(double center_rad, double half_width_rad) {
    const double hw = std::clamp(half_width_rad, 0.0, kPi);
    return {wrap_angle(center_rad - hw), 2.0 * hw};
  }
  [[nodiscard]] double end_rad() const { return wrap_angle(start_rad + width_rad); }
  [[nodiscard]] double center_rad() const { return wrap_angle(start_rad + 0.5 * width_rad); }
  // True when direction a lies in the interval (bounds included, up to tolerance_rad).
  [[nodiscard]] bool contains(double a, double tolerance_rad = 1e-12) const {
    if (width_rad >= 2.0 * kPi - tolerance_rad) return true;
    double d = std::fmod(a - start_rad, 2.0 * kPi);
    if (d < 0.0) d += 2.0 * kPi;
    // d in [0, 2pi): inside when d <= width, or just below the start (d close to 2 pi).
    return d <= width_rad + tolerance_rad || d >= 2.0 * kPi - tolerance_rad;
  }
};

// The smallest interval containing all directions (the complement of the largest gap between
// them). Empty input gives a zero-width interval at 0.
[[nodiscard]] inline AngularInterval smallest_covering_interval(std::vector<double> angles) {
  if (angles.empty()) return {};
  for (double& a : angles) a = wrap_angle(a);
  std::sort(angles.begin(), angles.end());
  std::size_t gap_after = angles.size() - 1;  // the gap from the last angle to the first
  double best_gap = angles.front() + 2.0 * kPi - angles.back();
  for (std::size_t k = 0; k + 1 < angles.size(); ++k) {
    const double gap = angles[k + 1] - angles[k];
    if (gap > best_gap) {
      best_gap = gap;
      gap_after = k;
    }
  }
  const double start = angles[(gap_after + 1) % angles.size()];
  return {start, 2.0 * kPi - best_gap};
}

}  // namespace coseek::geometry
