#pragma once
// Target objects seen over a sequence: the world points of detections from many frames merged
// into one object per physical target, then each object assigned to the desk it rests on.
// World frame, metres, z up. Eigen and std only.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "coseek/perception/desk.hpp"
#include "coseek/perception/detector.hpp"

namespace coseek::perception {

struct ObjectMapOptions {
  // A detection joins the nearest object of its kind within this distance of the object's mean
  // point. A target's world point lies on its visible surface, so views from opposite sides of an
  // apple differ by up to its diameter (0.08 m).
  double merge_distance_m = 0.15;
};

struct MappedObject {
  DetectionKind kind = DetectionKind::kTarget;
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();  // mean of the merged world points
  std::size_t observations = 0;                              // detections merged
  double first_seen_s = 0.0;
  double last_seen_s = 0.0;
};

class ObjectMap {
 public:
  explicit ObjectMap(const ObjectMapOptions& options = {});

  // Adds the target detections of one frame that have a finite world point (persons and
  // detections without depth are skipped). The result depends only on the order of the calls.
  void add(const std::vector<Detection>& detections, double timestamp_s);

  // Objects in the order they were first seen.
  [[nodiscard]] const std::vector<MappedObject>& objects() const { return objects_; }
  [[nodiscard]] const ObjectMapOptions& options() const { return options_; }

 private:
  ObjectMapOptions options_;
  std::vector<MappedObject> objects_;
  std::vector<Eigen::Vector3d> sums_;
};

// The desk of each object (assign_to_desk on its mean point), 0 when it lies on none.
[[nodiscard]] std::vector<int> assign_objects(const std::vector<MappedObject>& objects,
                                              const std::vector<Desk>& desks,
                                              const DeskAssignmentOptions& options = {});

}  // namespace coseek::perception
