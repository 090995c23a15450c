#include "coseek/datasets/map_sequence.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <vector>

#include "coseek/datasets/tum.hpp"

namespace coseek::datasets {

bool set_bounds_from_truth(perception::MapPipeline& pipeline, const SceneTruth& truth) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  auto add = [&](const std::vector<Eigen::Vector2d>& poly) {
    for (const Eigen::Vector2d& p : poly) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  };
  for (const DeskTruth& d : truth.desks) add(d.polygon);
  for (const ObstacleTruth& o : truth.obstacles) add(o.footprint);
  if (!(lo.x() <= hi.x() && lo.y() <= hi.y())) return false;
  const Eigen::Vector2d m = Eigen::Vector2d::Constant(pipeline.options().bounds_margin_m);
  pipeline.set_bounds(lo - m, hi + m);
  return true;
}

std::optional<SceneTruth> map_sequence(perception::MapPipeline& pipeline,
                                       const std::filesystem::path& dir,
                                       const perception::MapProgress& progress,
                                       const perception::MapFrameHook& on_frame) {
  const auto t0 = std::chrono::steady_clock::now();
  const perception::MapPipelineOptions& options = pipeline.options();
  perception::MapPipelineStats& stats = pipeline.stats();
  const TumSequence seq = TumSequence::open(dir);
  stats.frames_in_sequence = seq.size();

  std::optional<SceneTruth> truth;
  const std::filesystem::path truth_path = dir / "scene_truth.json";
  if (std::filesystem::exists(truth_path)) truth = read_scene_truth(truth_path);
  if (options.bounds_from_truth && truth && pipeline.occupancy().grid().size() == 0)
    stats.bounds_from_truth = set_bounds_from_truth(pipeline, *truth);

  std::vector<mapping::LaserScan> scans;
  if (options.use_scans && seq.has_scans()) scans = read_scans(seq.scans_path());
  if (scans.empty()) pipeline.use_projected_occupancy();
  // scans.txt need not be sorted: integrate in time order (stable for equal stamps).
  std::stable_sort(scans.begin(), scans.end(),
                   [](const mapping::LaserScan& a, const mapping::LaserScan& b) {
                     return a.timestamp_s < b.timestamp_s;
                   });

  std::vector<std::size_t> chosen;
  bool limited = false;  // with a frame limit, scans stop at the last frame used
  for (std::size_t i = 0; i < seq.size(); i += options.frame_stride) {
    if (options.max_frames > 0 && chosen.size() >= options.max_frames) {
      limited = true;
      break;
    }
    chosen.push_back(i);
  }
  std::size_t next_scan = 0;
  for (std::size_t n = 0; n < chosen.size(); ++n) {
    const perception::RgbdFrame frame = seq.load(chosen[n]);
    while (next_scan < scans.size() && scans[next_scan].timestamp_s <= frame.timestamp_s)
      pipeline.integrate_scan(scans[next_scan++]);
    pipeline.integrate_frame(frame);
    if (on_frame) on_frame(frame);
    if (progress) progress(n + 1, chosen.size());
  }
  if (!limited || chosen.empty())
    while (next_scan < scans.size()) pipeline.integrate_scan(scans[next_scan++]);
  pipeline.finish();
  stats.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return truth;
}

}  // namespace coseek::datasets
