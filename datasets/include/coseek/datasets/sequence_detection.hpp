#pragma once
// Desks, frontiers and target objects over a recorded sequence (`coseek detect --dataset`, and
// the objects of `coseek map`): the map pipeline integrates each frame, the desk tracker updates
// from the frame's voxel changes (stable ids, thesis 3.1.2), the colour detector finds the targets
// in the frame's image and the object map merges them across frames; at the end each object is
// assigned to the desk it rests on. docs/detect_cloud.md ("Sequences").

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "coseek/datasets/scene_truth.hpp"
#include "coseek/perception/color_detector.hpp"
#include "coseek/perception/desk.hpp"
#include "coseek/perception/desk_detector.hpp"
#include "coseek/perception/map_pipeline.hpp"
#include "coseek/perception/object_map.hpp"

namespace coseek::datasets {

struct SequenceDetectionOptions {
  perception::MapPipelineOptions map;
  perception::DeskDetectorOptions desks;
  perception::ColorDetectorOptions colors;
  perception::ObjectMapOptions objects;
  perception::DeskAssignmentOptions assignment;
  bool detect_objects = true;
  // true: the tracker updates after every frame (timeline, stable ids); false: desks are detected
  // once from the final map (as `coseek map` does).
  bool track_desks = true;
};

// The state after one frame.
struct TimelineEntry {
  std::size_t frame = 0;  // frames integrated so far
  double timestamp_s = 0.0;
  struct DeskState {
    int id = 0;
    double area_m2 = 0.0;
  };
  std::vector<DeskState> desks;  // by id
  std::size_t frontiers = 0;
  std::size_t frontier_cells = 0;
  std::size_t objects = 0;          // merged target objects so far
  double desk_update_ms = 0.0;      // the tracker's update, wall time (0 when not tracking)
  double desk_update_cpu_ms = 0.0;  // the same in CPU time of the calling thread
  double frame_ms = 0.0;            // the whole frame: mapping, desks and targets
};

// A desk with the target objects assigned to it.
struct DeskObjects {
  perception::Desk desk;
  std::vector<perception::MappedObject> objects;
};

class SequenceDetection {
 public:
  explicit SequenceDetection(const SequenceDetectionOptions& options = {});

  // Processes the sequence in `dir` (map_sequence) and finishes. Throws coseek::Error naming the
  // file for a bad sequence.
  void run(const std::filesystem::path& dir, const perception::MapProgress& progress = {});

  // The steps, for callers feeding their own frames and scans (in time order).
  void integrate_frame(const perception::RgbdFrame& frame);
  void integrate_scan(const mapping::LaserScan& scan) { pipeline_.integrate_scan(scan); }
  // Finishes the map, detects the desks (when not tracking), writes desk ids into the LabelMap
  // and assigns the objects to desks.
  void finish();

  [[nodiscard]] perception::MapPipeline& pipeline() { return pipeline_; }
  [[nodiscard]] const perception::MapPipeline& pipeline() const { return pipeline_; }
  // scene_truth.json of the sequence, when run() found one.
  [[nodiscard]] const std::optional<SceneTruth>& truth() const { return truth_; }
  [[nodiscard]] const perception::DeskTracker& tracker() const { return tracker_; }
  [[nodiscard]] const std::vector<perception::Desk>& desks() const { return tracker_.desks(); }
  [[nodiscard]] const perception::ObjectMap& objects() const { return objects_; }
  // After finish(): the desk of each object (0: none), parallel to objects().objects().
  [[nodiscard]] const std::vector<int>& object_desks() const { return object_desks_; }
  // After finish(): every desk with its objects, by id.
  [[nodiscard]] std::vector<DeskObjects> desks_with_objects() const;
  [[nodiscard]] const std::vector<TimelineEntry>& timeline() const { return timeline_; }
  [[nodiscard]] const SequenceDetectionOptions& options() const { return options_; }

 private:
  void after_frame(const perception::RgbdFrame& frame, double integrate_ms);
  // finish() after the map's own finish: desks, their ids in the LabelMap, objects to desks.
  void finish_detection();

  SequenceDetectionOptions options_;
  perception::MapPipeline pipeline_;
  std::optional<SceneTruth> truth_;
  perception::DeskTracker tracker_;
  perception::ColorDetector detector_;
  perception::ObjectMap objects_;
  std::vector<int> object_desks_;
  std::vector<TimelineEntry> timeline_;
};

// desks.json: {"desks": [{"id", "polygon": [[x, y], ...], "top_height_m", "area_m2",
// "confidence", "objects": [{"kind", "position": [x, y, z], "observations"}]}],
// "unassigned_objects": [...]}, world metres. Identical bytes for identical input.
[[nodiscard]] std::string desks_to_json(const std::vector<DeskObjects>& desks,
                                        const std::vector<perception::MappedObject>& unassigned);
// The unassigned objects of a finished detection.
[[nodiscard]] std::vector<perception::MappedObject> unassigned_objects(
    const SequenceDetection& detection);
// One JSON object per line: {"frame", "t", "desks": [{"id", "area_m2"}], "frontiers",
// "frontier_cells", "objects"}; no timings, so equal inputs give identical bytes.
[[nodiscard]] std::string timeline_to_jsonl(const std::vector<TimelineEntry>& timeline);

}  // namespace coseek::datasets
