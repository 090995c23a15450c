#pragma once
// A recorded sequence through the frame-to-map pipeline (`coseek map`, thesis 3.1): a TUM RGB-D
// directory, optionally with scans.txt and scene_truth.json, into a perception::MapPipeline.
// Frames and scans are integrated in timestamp order, one after another. docs/map_command.md.

#include <filesystem>
#include <optional>

#include "coseek/datasets/scene_truth.hpp"
#include "coseek/perception/map_pipeline.hpp"

namespace coseek::datasets {

// Opens the sequence in `dir`, reads scene_truth.json when present (for the bounds, when the
// options ask for them and the grid has none yet), integrates the chosen frames and the scans in
// time order and finishes the pipeline. Returns the scene truth it read. Throws coseek::Error
// naming the file for a bad sequence (index files, ground truth, images, scans.txt,
// scene_truth.json).
std::optional<SceneTruth> map_sequence(perception::MapPipeline& pipeline,
                                       const std::filesystem::path& dir,
                                       const perception::MapProgress& progress = {},
                                       const perception::MapFrameHook& on_frame = {});

// Sets the pipeline's bounds to the truth's desks and obstacles plus bounds_margin_m (before the
// first frame or scan); false (nothing set) when the truth has no desk or obstacle.
bool set_bounds_from_truth(perception::MapPipeline& pipeline, const SceneTruth& truth);

}  // namespace coseek::datasets
