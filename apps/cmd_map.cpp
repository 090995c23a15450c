// coseek map: a recorded sequence -> occupancy grid (map_server PGM + YAML), OctoMap .bt,
// LabelMap picture and frontiers; coseek map info: read such files back and describe them.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/datasets/sequence_detection.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/mapping/map_io.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/desk_detector.hpp"
#include "coseek/perception/filter_pipeline.hpp"
#include "coseek/perception/map_pipeline.hpp"

namespace {
using coseek::app::format_fixed;
namespace fs = std::filesystem;
namespace datasets = coseek::datasets;
namespace mapping = coseek::mapping;
using coseek::Error;
namespace perception = coseek::perception;

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted = true; }

// Restores the previous SIGINT / SIGTERM handlers when it goes out of scope.
class InterruptGuard {
 public:
  InterruptGuard() {
    g_interrupted = false;
    old_int_ = std::signal(SIGINT, on_interrupt);
    old_term_ = std::signal(SIGTERM, on_interrupt);
  }
  ~InterruptGuard() {
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  void (*old_int_)(int) = SIG_DFL;
  void (*old_term_)(int) = SIG_DFL;
};

// 1234567 -> "1,234,567".
std::string grouped(std::size_t n) {
  std::string s = std::to_string(n);
  for (int i = static_cast<int>(s.size()) - 3; i > 0; i -= 3)
    s.insert(static_cast<std::size_t>(i), ",");
  return s;
}

std::string summary_line(const perception::MapPipelineStats& s, const fs::path& out) {
  std::string line = "mapped " + grouped(s.frames) + " frames, " + grouped(s.scans) +
                     " scans: " + grouped(s.points_in) + " points in, " +
                     grouped(s.dropped_invalid) + " dropped as invalid (no reading, NaN), " +
                     grouped(s.dropped_out_of_range) + " out of range, " +
                     grouped(s.points_filtered) + " after filtering; " +
                     grouped(s.occupied_voxels) + " occupied / " + grouped(s.free_voxels) +
                     " free voxels, " + grouped(s.slice_cells) + " desk-height cells, " +
                     grouped(s.frontiers) + " frontiers; occupancy from " +
                     (s.occupancy_source == perception::OccupancySource::kLaserScans
                          ? "laser scans"
                          : "the voxel map projected (no scans)") +
                     "; wall " + format_fixed(s.wall_s, 1) + " s -> " + out.string();
  return line;
}

const coseek::app::CommandRegistration kMap{
    "map",
    "Process a recorded sequence (TUM RGB-D, optional scans.txt) into an occupancy grid, an "
    "OctoMap, a LabelMap picture and frontiers",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::string dataset;
        std::string out;
        std::string filter;
        bool no_scans = false;
        perception::MapPipelineOptions options;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("--dataset,-d", a->dataset, "sequence directory (TUM RGB-D layout)");
      sub.add_option("--out,-o", a->out,
                     "output directory (occupancy.pgm/.yaml, octomap.bt, labelmap.png, "
                     "frontiers.json); appears only when complete");
      sub.add_option("--frames", a->options.max_frames, "use at most N frames (0 = all)");
      sub.add_option("--stride", a->options.frame_stride, "use every K-th frame (default 1)")
          ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
      sub.add_option("--filter", a->filter,
                     "filter options (YAML: min_range_m, max_range_m, voxel_leaf_m, "
                     "outlier_removal, outlier_mean_k, outlier_stddev_mul)");
      sub.add_flag("--no-scans", a->no_scans,
                   "ignore scans.txt: project the voxel map (0.1-0.5 m) into the 2D grid");
      sub.add_option("--depth-stride", a->options.depth_stride,
                     "use every n-th depth pixel in u and v (default 1)")
          ->check(CLI::Range(1, 64));
      sub.add_option("--max-range", a->options.max_range_m, "depth range limit in m (default 3.5)")
          ->check(CLI::PositiveNumber);
      sub.add_option("--slice-min", a->options.slice.min_z_m, "desk-height band low end (0.55 m)");
      sub.add_option("--slice-max", a->options.slice.max_z_m, "desk-height band high end (0.90 m)");
      sub.add_option("--frontier-min-length", a->options.frontier_min_length_m,
                     "shortest frontier in m (default 0.3)")
          ->check(CLI::NonNegativeNumber);
      return [a] {
        if (a->dataset.empty() || a->out.empty())
          throw Error("map: --dataset DIR and --out OUT are required (see coseek map --help)");
        if (!fs::is_directory(a->dataset))
          throw Error::in_file(a->dataset, "dataset directory not found");
        if (!a->filter.empty())
          a->options.filter = coseek::perception::load_filter_options(a->filter);
        a->options.use_scans = !a->no_scans;

        const InterruptGuard guard;
        coseek::StagedDirectory staged(a->out);
        // Desks from the final slice and voxel columns (thesis 3.1.2), targets from every frame.
        datasets::SequenceDetectionOptions detection_options;
        detection_options.map = a->options;
        detection_options.track_desks = false;
        datasets::SequenceDetection detection(detection_options);
        const perception::MapPipeline& pipeline = detection.pipeline();
        {
          coseek::app::Progress bar("map", 0);
          auto draw = bar.callback();
          detection.run(a->dataset, [&](std::size_t done, std::size_t total) {
            if (g_interrupted) throw std::runtime_error("interrupted; nothing was written");
            draw(done, total);
          });
          bar.finish();
        }
        if (g_interrupted) throw std::runtime_error("interrupted; nothing was written");
        if (pipeline.occupancy().grid().size() == 0)
          throw Error::in_file(a->dataset, "no frame or scan to map");

        const fs::path dir = staged.staging_path();
        mapping::write_map(dir / "occupancy.yaml", pipeline.occupancy().to_map_file());
        pipeline.voxel_map().save(dir / "octomap.bt");
        const std::vector<perception::Desk>& desks = detection.desks();
        coseek::write_bytes_atomically(
            dir / "desks.json",
            datasets::desks_to_json(detection.desks_with_objects(), unassigned_objects(detection)));
        mapping::write_label_map_png(dir / "labelmap.png", pipeline.label_map());
        mapping::write_frontiers_json(dir / "frontiers.json", pipeline.occupancy().grid(),
                                      pipeline.frontiers().frontiers());
        if (g_interrupted) throw std::runtime_error("interrupted; nothing was written");
        staged.commit();

        const perception::MapPipelineStats& s = pipeline.stats();
        if (s.occupancy_source == perception::OccupancySource::kProjectedVoxels)
          coseek::app::info(
              "note: no laser scans used; the occupancy grid is the voxel map projected over " +
              format_fixed(a->options.projected_min_z_m, 2) + "-" +
              format_fixed(a->options.projected_max_z_m, 2) + " m");
        coseek::app::detail("filter: " + grouped(s.dropped_filter) + " dropped by range, " +
                            grouped(s.merged_voxel) + " merged by the voxel grid, " +
                            grouped(s.dropped_outliers) + " outliers; grid " +
                            std::to_string(pipeline.occupancy().grid().width) + "x" +
                            std::to_string(pipeline.occupancy().grid().height) +
                            (s.bounds_from_truth ? " (bounds from scene_truth.json)" : "") +
                            ", grew " + std::to_string(s.grid_growths) + " times");
        coseek::app::info(summary_line(s, a->out) + ", " + std::to_string(desks.size()) + " desks");
        return 0;
      };
    }};

// Reads map files back (as any consumer would) and prints one line per file.
std::string describe(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".yaml" || ext == ".yml") {
    const mapping::MapFile m = mapping::read_map(path);
    std::size_t counts[3] = {0, 0, 0};
    for (mapping::CellState s : m.states) ++counts[static_cast<int>(s)];
    return path.string() + ": map " + std::to_string(m.grid.width) + "x" +
           std::to_string(m.grid.height) + " at " + format_fixed(m.grid.resolution, 3) +
           " m, origin (" + format_fixed(m.grid.origin_x, 3) + ", " +
           format_fixed(m.grid.origin_y, 3) + "): " + grouped(counts[1]) + " free, " +
           grouped(counts[2]) + " occupied, " + grouped(counts[0]) + " unknown cells";
  }
  if (ext == ".pgm") {
    const mapping::PgmImage img = mapping::read_pgm(path);
    return path.string() + ": PGM " + std::to_string(img.width) + "x" + std::to_string(img.height);
  }
  if (ext == ".bt" || ext == ".ot") {
    const mapping::VoxelMap map = mapping::VoxelMap::load(path);
    std::size_t occupied = 0, free = 0;
    perception::count_voxels(map.tree(), occupied, free);
    return path.string() + ": OcTree at " + format_fixed(map.resolution_m(), 3) + " m, " +
           grouped(occupied) + " occupied / " + grouped(free) + " free voxels";
  }
  if (ext == ".json") {
    const mapping::FrontiersFile f = mapping::read_frontiers_json(path);
    double length_m = 0.0;
    for (const mapping::Frontier& fr : f.frontiers) length_m += fr.length_m;
    return path.string() + ": " + std::to_string(f.frontiers.size()) + " frontiers, " +
           format_fixed(length_m, 2) + " m in all";
  }
  throw Error::in_file(path.string(),
                       "unknown map file type (expected .yaml, .pgm, .bt, .ot or frontiers .json)");
}

const coseek::app::CommandRegistration kMapInfo{
    "map info",
    "Read map files (map_server YAML/PGM, OctoMap .bt/.ot, frontiers JSON) and describe them",
    [](CLI::App& sub) -> coseek::app::RunFn {
      auto files = std::make_shared<std::vector<std::string>>();
      sub.add_option("FILES", *files, "map files, or a coseek map output directory")->required();
      return [files] {
        for (const std::string& f : *files) {
          if (fs::is_directory(f)) {
            for (const char* name :
                 {"occupancy.yaml", "occupancy.pgm", "octomap.bt", "frontiers.json"})
              std::printf("%s\n", describe(fs::path(f) / name).c_str());
          } else {
            std::printf("%s\n", describe(f).c_str());
          }
        }
        return 0;
      };
    }};

}  // namespace
