#pragma once
// Ground truth of a scene for evaluating detectors on recorded sequences: desk tops, the
// footprints of other tall objects (which a desk detector must reject) and the target objects.
// World frame: metres, z up. Stored as scene_truth.json (format in docs/datasets.md).

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace coseek::datasets {

struct DeskTruth {
  int id = 0;
  std::vector<Eigen::Vector2d> polygon;  // top outline in the plane, counter-clockwise
  double top_height_m = 0.72;
};

// A tall object that is not a desk (shelf, cabinet, partition, chair, ...).
struct ObstacleTruth {
  std::string name;
  std::string kind;
  std::vector<Eigen::Vector2d> footprint;  // counter-clockwise
  double base_height_m = 0.0;
  double top_height_m = 0.0;
};

// A target object (an apple).
struct ObjectTruth {
  std::string kind = "apple";
  int desk_id = 0;  // the desk it rests on
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double radius_m = 0.04;
};

struct SceneTruth {
  std::string scene;
  std::vector<DeskTruth> desks;
  std::vector<ObstacleTruth> obstacles;
  std::vector<ObjectTruth> objects;

  [[nodiscard]] const DeskTruth* find_desk(int id) const;
};

// JSON text (2-space indent, fixed key order: identical bytes for identical truth).
[[nodiscard]] std::string scene_truth_to_json(const SceneTruth& truth);
// Parses JSON text; `name_for_errors` is the FILE in messages ("FILE:LINE:COLUMN: problem" for a
// syntax error, "FILE: desks[2].polygon: ..." for a wrong value).
[[nodiscard]] SceneTruth parse_scene_truth(const std::string& json_text,
                                           const std::string& name_for_errors);
// Atomic write.
void write_scene_truth(const std::filesystem::path& path, const SceneTruth& truth);
[[nodiscard]] SceneTruth read_scene_truth(const std::filesystem::path& path);

}  // namespace coseek::datasets
