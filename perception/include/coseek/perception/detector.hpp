#pragma once
// Object detection in one RGB-D frame: the search targets (apples) and the person. The thesis used
// YOLO on the camera image; `Detector` is the interface any image detector implements (the colour
// segmentation in color_detector.hpp, later a learned one). Eigen and std only.

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "coseek/perception/rgbd_frame.hpp"

namespace coseek::perception {

enum class DetectionKind : std::uint8_t {
  kTarget = 0,  // a search target (an apple)
  kPerson = 1,
};
[[nodiscard]] std::string_view to_string(DetectionKind kind);

// Pixel rectangle, inclusive bounds (column u, row v).
struct PixelBox {
  int u_min = 0;
  int v_min = 0;
  int u_max = -1;
  int v_max = -1;
  [[nodiscard]] int width() const { return u_max - u_min + 1; }
  [[nodiscard]] int height() const { return v_max - v_min + 1; }
  [[nodiscard]] bool contains(int u, int v) const {
    return u >= u_min && u <= u_max && v >= v_min && v <= v_max;
  }
};

struct Detection {
  DetectionKind kind = DetectionKind::kTarget;
  PixelBox bbox;
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();  // (u, v) mean of the region's pixels
  int pixel_count = 0;                                    // pixels in the region (bbox area for
                                                          // box-only detectors)
  // World frame (metres). Target: the region centroid back-projected with the median depth of the
  // region's valid pixels (a point on the visible surface). Person: the estimated position on the
  // floor (z = 0). Unset when the region has no valid depth (too near or too far).
  std::optional<Eigen::Vector3d> world_point;
  int valid_depth_pixels = 0;  // region pixels with a depth reading
  double confidence = 0.0;     // in [0, 1]
  // Row-major pixel indices (RgbdFrame::pixel) of the region, when the detector segments and was
  // asked to keep them; empty otherwise.
  std::vector<std::uint32_t> pixels;
};

class Detector {
 public:
  virtual ~Detector() = default;
  // Detections in `frame`, targets first, each kind in a deterministic order. Must be safe to call
  // concurrently from several threads on one const detector.
  [[nodiscard]] virtual std::vector<Detection> detect(const RgbdFrame& frame) const = 0;
};

// A desk top as the target assignment needs it (world metres, z up).
struct DeskSurface {
  int id = 0;
  std::vector<Eigen::Vector2d> polygon;  // top outline, either orientation
  double top_height_m = 0.0;             // upper surface above the floor
};

struct DeskAssignmentOptions {
  double margin_m = 0.05;            // the point may lie this far outside the polygon
  double target_radius_m = 0.04;     // an object resting on the top has its centre this high above
  double height_tolerance_m = 0.06;  // |z - (top + radius)| allowed
};

// The desk a target's world point lies on: inside the polygon (or within margin_m of it) and at the
// height of an object resting on the top. When several desks qualify, the one whose polygon is
// nearest (inside beats outside), then the one whose height fits best; nullopt when none does.
[[nodiscard]] std::optional<int> assign_to_desk(const Eigen::Vector3d& world_point,
                                                const std::vector<DeskSurface>& desks,
                                                const DeskAssignmentOptions& options = {});

}  // namespace coseek::perception
