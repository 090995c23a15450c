// coseek detect: tabletop planes, desk polygons and the objects on them in a single capture
// (--cloud), or desks, frontiers and targets over a recorded sequence (--dataset). The input is
// one option of a mutually exclusive group.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/datasets/pcd_sequence.hpp"
#include "coseek/datasets/sequence_detection.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/mapping/map_io.hpp"
#include "coseek/perception/tabletop.hpp"

namespace {
using coseek::Error;
using coseek::app::format_number;
namespace fs = std::filesystem;
namespace perception = coseek::perception;

int detect_cloud(const std::string& file, const std::string& out,
                 const perception::TabletopOptions& options) {
  perception::validate(options);
  const auto start = std::chrono::steady_clock::now();
  const coseek::datasets::PcdCloud pcd = coseek::datasets::read_pcd(file);
  if (pcd.points.empty()) throw Error::in_file(file, "the cloud has no points");
  if (pcd.valid_count() == 0)
    throw Error::in_file(file, "no valid point: all " + std::to_string(pcd.points.size()) +
                                   " points are NaN or infinite");
  perception::Cloud cloud;
  cloud.points = pcd.points;
  cloud.colors = pcd.rgb;
  const perception::TabletopResult result =
      perception::detect_tabletops(cloud, pcd.organized(), pcd.width, pcd.height, options);
  const double detect_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const std::string json =
      perception::tabletops_to_json(result, fs::path(file).filename().string());
  const std::string png = perception::render_tabletop_overlay_png(cloud, pcd.organized(), pcd.width,
                                                                  pcd.height, result);
  coseek::StagedDirectory dir(out);
  coseek::write_bytes_atomically(dir.staging_path() / "desks.json", json);
  coseek::write_bytes_atomically(dir.staging_path() / "overlay.png", png);
  dir.commit();

  coseek::app::detail(std::to_string(pcd.valid_count()) + " valid points (" +
                      std::to_string(pcd.nan_count) + " NaN), " +
                      std::to_string(result.points_used) + " after the voxel grid, " +
                      std::to_string(result.planes.size()) + " planes");
  if (result.floor_plane_sensor) {
    coseek::app::info("floor: camera " + format_number("%.2f m", *result.camera_height_m) +
                      " above it");
  } else {
    coseek::app::info("floor: not visible (" + result.floor_reason + "); up from the " +
                      result.up_source);
  }
  for (const auto& t : result.tables) {
    coseek::app::info("desk " + std::to_string(t.id) + ": " + format_number("%.2f m^2", t.area_m2) +
                      ", top " +
                      (t.top_height_m ? format_number("%.3f m above the floor", *t.top_height_m)
                                      : "height unknown") +
                      ", " + std::to_string(t.objects.size()) + " object(s)");
  }
  for (const auto& reason : result.reasons) coseek::app::info(reason);
  coseek::app::info("wrote " + (fs::path(out) / "desks.json").string() + " and overlay.png in " +
                    format_number("%.2f s", detect_s));
  return 0;
}

// A recorded sequence: desks and frontiers after every frame, targets merged across frames.
int detect_dataset(const std::string& dataset, const std::string& out,
                   const coseek::datasets::SequenceDetectionOptions& options) {
  namespace datasets = coseek::datasets;
  if (!fs::is_directory(dataset)) throw Error::in_file(dataset, "dataset directory not found");
  datasets::SequenceDetection detection(options);
  {
    coseek::app::Progress bar("detect", 0);
    detection.run(dataset, bar.callback());
    bar.finish();
  }
  const perception::MapPipeline& pipeline = detection.pipeline();
  if (pipeline.stats().frames == 0 || pipeline.slice() == nullptr)
    throw Error::in_file(dataset, "no RGB-D frame to detect in");

  coseek::StagedDirectory dir(out);
  coseek::write_bytes_atomically(
      dir.staging_path() / "desks.json",
      datasets::desks_to_json(detection.desks_with_objects(), unassigned_objects(detection)));
  coseek::write_bytes_atomically(dir.staging_path() / "timeline.jsonl",
                                 datasets::timeline_to_jsonl(detection.timeline()));
  coseek::mapping::write_label_map_png(dir.staging_path() / "overlay.png", pipeline.label_map());
  coseek::mapping::write_frontiers_json(dir.staging_path() / "frontiers.json",
                                        pipeline.occupancy().grid(),
                                        pipeline.frontiers().frontiers());
  dir.commit();

  std::size_t on_desks = 0;
  for (int d : detection.object_desks()) on_desks += d != 0;
  std::vector<double> update_ms;
  for (const auto& e : detection.timeline()) update_ms.push_back(e.desk_update_ms);
  std::sort(update_ms.begin(), update_ms.end());
  const double median_ms = update_ms.empty() ? 0.0 : update_ms[update_ms.size() / 2];
  coseek::app::info(std::to_string(pipeline.stats().frames) + " frames, " +
                    std::to_string(pipeline.stats().scans) +
                    " scans: " + std::to_string(detection.desks().size()) + " desks, " +
                    std::to_string(pipeline.frontiers().frontiers().size()) + " frontiers, " +
                    std::to_string(detection.objects().objects().size()) + " targets (" +
                    std::to_string(on_desks) + " on desks); desk update " +
                    format_number("%.2f ms", median_ms) + " median; wall " +
                    format_number("%.1f s", pipeline.stats().wall_s));
  coseek::app::info("wrote desks.json, timeline.jsonl, frontiers.json and overlay.png in " + out);
  return 0;
}

const coseek::app::CommandRegistration kDetect{
    "detect",
    "Detect desks (tabletop planes, polygons, objects on them) in a single point cloud without "
    "a pose, or desks, frontiers and targets over a recorded sequence",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::string cloud;
        std::string dataset;
        std::string out;
        perception::TabletopOptions options;
        coseek::datasets::SequenceDetectionOptions sequence;
      };
      auto a = std::make_shared<Args>();
      auto* input = sub.add_option_group("input", "what to detect in (exactly one)");
      input->add_option("--cloud", a->cloud, "a single capture (PCD, sensor/optical frame)");
      input->add_option("--dataset", a->dataset,
                        "a recorded sequence (TUM RGB-D layout, optional scans.txt)");
      input->require_option(1);
      sub.add_option("--out,-o", a->out,
                     "output directory (desks.json, overlay.png; with --dataset also "
                     "timeline.jsonl, frontiers.json)")
          ->required();
      sub.add_option("--voxel", a->options.voxel_leaf_m,
                     "voxel-grid leaf before the plane search, m (default 0.02; 0 = none)");
      sub.add_option("--max-range", a->options.max_range_m,
                     "ignore points farther than this from the camera, m (default 6)");
      sub.add_option("--min-height", a->options.min_table_height_m,
                     "lowest desk top above the floor, m (default 0.4)");
      sub.add_option("--max-height", a->options.max_table_height_m,
                     "highest desk top above the floor, m (default 1.1)");
      sub.add_option("--min-area", a->options.min_table_area_m2,
                     "smallest desk top, m^2 (default 0.15)");
      auto& m = a->sequence.map;
      sub.add_option("--frames", m.max_frames, "--dataset: use at most N frames (0 = all)");
      sub.add_option("--stride", m.frame_stride, "--dataset: use every K-th frame (default 1)")
          ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
      sub.add_option("--depth-stride", m.depth_stride,
                     "--dataset: use every n-th depth pixel in u and v (default 1)")
          ->check(CLI::Range(1, 64));
      sub.add_option("--min-desk-area", a->sequence.desks.min_area_m2,
                     "--dataset: smallest desk in the height slice, m^2 (default 0.3)")
          ->check(CLI::PositiveNumber);
      return [a] {
        if (!a->dataset.empty()) return detect_dataset(a->dataset, a->out, a->sequence);
        return detect_cloud(a->cloud, a->out, a->options);
      };
    }};

}  // namespace
