#pragma once
// Records a simulated sequence: renders RGB-D frames and laser scans along a trajectory and
// writes them as a TUM RGB-D sequence with scans, intrinsics and scene ground truth (layout in
// docs/datasets.md). The output directory appears only when the recording is complete.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

#include "coseek/datasets/scene_truth.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace coseek::sim {

struct RecordOptions {
  std::size_t max_frames = 0;  // RGB-D frames to record; 0 = the whole trajectory
  std::uint64_t seed = 1;      // targets (place_targets) and the noise streams
  bool noise = true;           // depth and laser noise
  double rgbd_hz = 2.0;
  double laser_hz = 10.0;
  bool write_labels = false;     // labels/<timestamp>.png (16-bit sim::Label per pixel)
  int threads = 0;               // PNG encoding threads; 0 = all cores. Output is the same for any.
  std::size_t batch_frames = 8;  // frames rendered before they are encoded together
  CameraOptions camera;
  LaserOptions laser;
  HeadOptions head;
};

struct RecordSummary {
  std::size_t frames = 0;
  std::size_t scans = 0;
  double duration_s = 0.0;  // simulated time covered
  double wall_s = 0.0;
  std::uintmax_t bytes = 0;  // size of the written files
  std::filesystem::path dir;
};

// (done, total) in RGB-D frames; may throw to abort (the partial output is removed).
using RecordProgress = std::function<void(std::size_t, std::size_t)>;

// Renders along `trajectory` (RGB-D at rgbd_hz, laser at laser_hz, both from the trajectory's
// start) and writes the sequence to `out_dir` through a StagedDirectory: on any exception nothing
// is left at `out_dir` (an earlier coseek output there is kept until the new one is complete).
// Same scene, trajectory and options give byte-identical files at any thread count.
RecordSummary record_sequence(const Scene& scene, const Trajectory& trajectory,
                              const RecordOptions& options, const std::filesystem::path& out_dir,
                              const RecordProgress& progress = {});

// The ground truth a detector is evaluated against: desk tops, boxes and chairs as tall
// obstacles, the targets.
[[nodiscard]] datasets::SceneTruth make_scene_truth(const Scene& scene,
                                                    const std::vector<Target>& targets);

}  // namespace coseek::sim
