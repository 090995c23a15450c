#pragma once
// A desk found in the map (thesis 3.1.2): its top outline in the plane, its height and area.

#include <vector>

#include <Eigen/Core>

namespace coseek::perception {

struct Desk {
  int id = 0;                            // stable across map updates, >= 1
  std::vector<Eigen::Vector2d> polygon;  // top outline, counter-clockwise, world metres
  double top_height_m = 0.0;             // height of the upper surface above the floor (z = 0)
  double area_m2 = 0.0;                  // observed top surface (occupied slice cells)
  double confidence = 0.0;               // in [0, 1]: how well the polygon is filled and supported

  friend bool operator==(const Desk& a, const Desk& b) {
    return a.id == b.id && a.polygon == b.polygon && a.top_height_m == b.top_height_m &&
           a.area_m2 == b.area_m2 && a.confidence == b.confidence;
  }
  friend bool operator!=(const Desk& a, const Desk& b) { return !(a == b); }
};

}  // namespace coseek::perception
