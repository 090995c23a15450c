#pragma once
// Target and person detection by colour: HSV thresholds, a morphological opening, connected
// components with a minimum area, and the depth image to place each region in the world. Made for
// the simulator's red apples and green-clothed person (docs/sensors.md); on real images a learned
// detector behind the same `Detector` interface is the better choice. OpenCV stays in the .cpp.

#include <cstdint>

#include "coseek/perception/detector.hpp"

namespace coseek::perception {

// A colour class in OpenCV's 8-bit HSV: hue in [0, 180) (degrees / 2), saturation and value in
// [0, 255]. hue_min > hue_max means the range wraps around 0 (red: 170 .. 10).
struct HsvRange {
  int hue_min = 0;
  int hue_max = 179;
  int saturation_min = 0;
  int value_min = 0;
};

struct ColorDetectorOptions {
  // Apple red (200, 20, 20): hue 0, saturation 229; shading only scales the value.
  HsvRange target{170, 10, 150, 40};
  // Clothing green (20, 160, 60): hue 69, saturation 223. Plants (60, 130, 60) have saturation 137.
  HsvRange person{58, 80, 170, 30};
  int opening_kernel_px = 3;    // side of the square opening element; <= 1 disables
  int target_min_area_px = 30;  // after the opening (an apple at 3.5 m covers about 130 px)
  int person_min_area_px = 400;
  // Person regions whose floor points lie closer than this are one person (a desk leg or a chair
  // in front of the body splits it).
  double person_merge_distance_m = 0.6;
  // The body is taken as a vertical cylinder of this radius: the centroid of its visible surface
  // lies pi r / 4 in front of the axis (pixels are spread evenly across its width), so the floor
  // point is pushed that far away from the camera. 0 keeps the surface centroid.
  double person_body_radius_m = 0.22;
  // Simulated misses for experiments: each detection is dropped with this probability, drawn from
  // derive_seed(miss_seed, "detector-miss", frame key) where the frame key is the timestamp in
  // microseconds, so the outcome depends on the frame only, never on call order or threads.
  double target_miss_probability = 0.0;
  double person_miss_probability = 0.0;
  std::uint64_t miss_seed = 0;
  bool keep_region_pixels = false;  // fill Detection::pixels
};

class ColorDetector final : public Detector {
 public:
  explicit ColorDetector(ColorDetectorOptions options = {});
  [[nodiscard]] std::vector<Detection> detect(const RgbdFrame& frame) const override;
  [[nodiscard]] const ColorDetectorOptions& options() const { return options_; }

 private:
  ColorDetectorOptions options_;
};

}  // namespace coseek::perception
