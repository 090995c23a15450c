#pragma once
// The scene as solid primitives (boxes with yaw about z, spheres, vertical cylinders), each with a
// colour and a ground-truth label. The renderer, the footprint rasteriser and the top-down picture
// all work from this one description.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/sim/scene.hpp"

namespace coseek::sim {

// Ground-truth label of a scene element: kind in the high 4 bits, index (desk id, box index, ...)
// in the low 12 bits. 0 means "nothing" (no hit). Stored as 16-bit label images.
enum class ElementKind : std::uint8_t {
  kNone = 0,
  kFloor = 1,
  kWall = 2,
  kDeskTop = 3,
  kDeskLeg = 4,
  kBox = 5,
  kChair = 6,
  kTarget = 7,
  kPerson = 8,
};
using Label = std::uint16_t;
[[nodiscard]] constexpr Label make_label(ElementKind kind, int index) {
  return static_cast<Label>((static_cast<unsigned>(kind) << 12) |
                            (static_cast<unsigned>(index) & 0xfffu));
}
[[nodiscard]] constexpr ElementKind label_kind(Label label) {
  return static_cast<ElementKind>(label >> 12);
}
[[nodiscard]] constexpr int label_index(Label label) { return label & 0xfff; }

// A box: centre (m), half extents along its own axes, rotated by yaw_rad about +z.
struct BoxPrimitive {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  Rgb color{128, 128, 128};
  Label label = 0;

  [[nodiscard]] double z_min() const { return center.z() - half_extents.z(); }
  [[nodiscard]] double z_max() const { return center.z() + half_extents.z(); }
};

struct SpherePrimitive {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius_m = 0.04;
  Rgb color{200, 20, 20};
  Label label = 0;
};

// A vertical cylinder standing on z_min.
struct CylinderPrimitive {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius_m = 0.2;
  double z_min = 0.0;
  double z_max = 1.5;
  Rgb color{30, 90, 200};
  Label label = 0;
};

struct ScenePrimitives {
  std::vector<BoxPrimitive> boxes;
  std::vector<SpherePrimitive> spheres;
  std::vector<CylinderPrimitive> cylinders;
};

// Static geometry of the scene and its targets. The floor is one thin box under z = 0 labelled
// kFloor, slightly larger than the scene bounds.
[[nodiscard]] ScenePrimitives build_primitives(const Scene& scene,
                                               const std::vector<Target>& targets);

// The simulated person: a cylinder body and a sphere head (label kPerson).
struct PersonShape {
  double body_radius_m = 0.22;
  double body_height_m = 1.45;
  double head_radius_m = 0.12;
  Rgb clothing{20, 160, 60};
  Rgb skin{230, 190, 160};
};
void append_person(ScenePrimitives& out, const Eigen::Vector2d& position,
                   const PersonShape& shape = {});

// Obstacle mask on `grid` (1 = blocked): every primitive whose vertical extent intersects
// [z_min_m, z_max_m], inflated by inflate_m (a disc robot of that radius cannot have its centre
// there). Cells outside all walls are not special: callers restrict to reachable space.
[[nodiscard]] std::vector<std::uint8_t> rasterize_obstacles(const ScenePrimitives& primitives,
                                                            const geometry::Grid2& grid,
                                                            double z_min_m, double z_max_m,
                                                            double inflate_m);

}  // namespace coseek::sim
