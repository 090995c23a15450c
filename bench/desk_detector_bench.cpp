// Desk tracker update time per frame along the office tour: frames rendered once, then integrated
// into a fresh voxel map and slice (not timed) with the tracker update after each frame timed.
// Counters: median / 90th percentile / max ms per update (and the same for a full recomputation
// each frame), and the quality after the whole tour against the scene's truth: desk recall and
// precision at IoU >= 0.5, mean IoU of the matched desks, id switches over the tour.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "coseek/datasets/scene_truth.hpp"
#include "coseek/geometry/pointing.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/depth_to_cloud.hpp"
#include "coseek/perception/desk_detector.hpp"
#include "coseek/perception/filter_pipeline.hpp"
#include "coseek/sim/recorder.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace {

using namespace coseek;

struct TourFrames {
  geometry::Grid2 grid;
  datasets::SceneTruth truth;
  std::vector<std::vector<Eigen::Vector3f>> points;
  std::vector<Eigen::Vector3d> origins;
};

TourFrames render_tour(const std::string& scene_name) {
  TourFrames f;
  const sim::Scene scene = sim::load_scene(sim::resolve_scene(scene_name));
  const auto targets = sim::place_targets(scene, 1);
  const sim::TourOptions options;
  const sim::TourPlan plan = sim::plan_tour(scene, options);
  const sim::Renderer renderer(sim::build_primitives(scene, targets));
  coseek::Rng rng(coseek::derive_seed(1, "desk-bench-depth"));
  f.grid = geometry::Grid2::covering(scene.min_corner(), scene.max_corner(), 0.05);
  f.truth = sim::make_scene_truth(scene, targets);
  // Frames every 2 s over the whole tour (the recorder's rate is 2 Hz; this thins it 4x).
  for (double t = plan.trajectory.start_s(); t <= plan.trajectory.end_s(); t += 2.0) {
    const sim::TrajectorySample s = plan.trajectory.at(t);
    const Eigen::Isometry3d pose = sim::camera_pose(s.base, s.pan_rad, s.tilt_rad, options.head);
    const perception::RgbdFrame frame = renderer.render_rgbd(pose, t, rng);
    f.points.push_back(
        perception::filter_cloud(perception::depth_to_camera_cloud(frame), pose).points);
    f.origins.push_back(pose.translation());
  }
  return f;
}

const TourFrames& tour_frames(const std::string& scene_name) {
  static std::map<std::string, TourFrames> cache;
  auto it = cache.find(scene_name);
  if (it == cache.end()) it = cache.emplace(scene_name, render_tour(scene_name)).first;
  return it->second;
}

using Polygon = std::vector<Eigen::Vector2d>;

// Intersection over union sampled every 1 cm (0 when the boxes do not overlap).
double iou(const Polygon& a, const Polygon& b) {
  Eigen::Vector2d alo = a.front(), ahi = a.front(), blo = b.front(), bhi = b.front();
  for (const auto& v : a) {
    alo = alo.cwiseMin(v);
    ahi = ahi.cwiseMax(v);
  }
  for (const auto& v : b) {
    blo = blo.cwiseMin(v);
    bhi = bhi.cwiseMax(v);
  }
  if ((alo.array() > bhi.array()).any() || (blo.array() > ahi.array()).any()) return 0.0;
  const Eigen::Vector2d lo = alo.cwiseMin(blo), hi = ahi.cwiseMax(bhi);
  int both = 0, either = 0;
  for (double x = lo.x() + 0.005; x < hi.x(); x += 0.01) {
    for (double y = lo.y() + 0.005; y < hi.y(); y += 0.01) {
      const bool ia = coseek::geometry::point_in_polygon(a, {x, y}),
                 ib = coseek::geometry::point_in_polygon(b, {x, y});
      both += ia && ib;
      either += ia || ib;
    }
  }
  return either > 0 ? static_cast<double>(both) / either : 0.0;
}

// The detection matched to each truth desk (index into desks, -1 none): best IoU >= 0.5.
std::vector<int> match(const datasets::SceneTruth& truth,
                       const std::vector<perception::Desk>& desks,
                       std::vector<double>* ious = nullptr) {
  std::vector<int> m(truth.desks.size(), -1);
  for (std::size_t t = 0; t < truth.desks.size(); ++t) {
    double best = 0.5;
    for (std::size_t d = 0; d < desks.size(); ++d) {
      const double v = iou(desks[d].polygon, truth.desks[t].polygon);
      if (v >= best) {
        best = v;
        m[t] = static_cast<int>(d);
      }
    }
    if (ious != nullptr && m[t] >= 0) ious->push_back(best);
  }
  return m;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

void run(benchmark::State& state, const std::string& scene, bool incremental) {
  const TourFrames& f = tour_frames(scene);
  std::vector<double> ms;
  std::size_t desks = 0;
  double recall = 0.0, precision = 0.0, mean_iou = 0.0;
  int id_switches = 0;
  for (auto _ : state) {
    mapping::VoxelMap map;
    mapping::HeightSlice slice(f.grid, map.resolution_m());
    perception::DeskTracker tracker;
    double total_s = 0.0;
    std::vector<int> last_id(f.truth.desks.size(), 0);
    id_switches = 0;
    for (std::size_t i = 0; i < f.points.size(); ++i) {
      map.integrate(f.points[i], f.origins[i]);
      slice.update(map.last_changes());
      const auto t0 = std::chrono::steady_clock::now();
      const auto& result =
          incremental ? tracker.update(slice, map) : tracker.recompute(slice, map.tree());
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(result.data());
      const double s = std::chrono::duration<double>(t1 - t0).count();
      total_s += s;
      if (i > 0) ms.push_back(1e3 * s);  // the first update of a fresh tracker is a full one
      desks = result.size();
      if (incremental && i % 4 == 3) {
        // Id switches: a truth desk matched to another track than before.
        const std::vector<int> m = match(f.truth, result);
        for (std::size_t t = 0; t < m.size(); ++t) {
          if (m[t] < 0) continue;
          const int id = result[static_cast<std::size_t>(m[t])].id;
          if (last_id[t] != 0 && last_id[t] != id) ++id_switches;
          last_id[t] = id;
        }
      }
    }
    std::vector<double> ious;
    const std::vector<int> m = match(f.truth, tracker.desks(), &ious);
    std::size_t matched = 0;
    std::vector<char> used(tracker.desks().size(), 0);
    for (int d : m) {
      if (d < 0) continue;
      ++matched;
      used[static_cast<std::size_t>(d)] = 1;
    }
    recall = static_cast<double>(matched) / static_cast<double>(f.truth.desks.size());
    const std::size_t true_positive =
        static_cast<std::size_t>(std::count(used.begin(), used.end(), 1));
    precision = tracker.desks().empty() ? 0.0
                                        : static_cast<double>(true_positive) /
                                              static_cast<double>(tracker.desks().size());
    mean_iou = 0.0;
    for (double v : ious) mean_iou += v / static_cast<double>(ious.size());
    state.SetIterationTime(total_s);
  }
  state.counters["frames"] = static_cast<double>(f.points.size());
  state.counters["desks"] = static_cast<double>(desks);
  state.counters["median_ms"] = percentile(ms, 0.5);
  state.counters["p90_ms"] = percentile(ms, 0.9);
  state.counters["max_ms"] = percentile(ms, 1.0);
  state.counters["desk_recall"] = recall;
  state.counters["desk_precision"] = precision;
  state.counters["mean_iou"] = mean_iou;
  if (incremental) state.counters["id_switches"] = id_switches;
}

void BM_DeskTrackerUpdateOfficeTour(benchmark::State& state) { run(state, "office", true); }
void BM_DeskTrackerRecomputeOfficeTour(benchmark::State& state) { run(state, "office", false); }
void BM_DeskTrackerUpdateLabTour(benchmark::State& state) { run(state, "lab", true); }
BENCHMARK(BM_DeskTrackerUpdateOfficeTour)
    ->UseManualTime()
    ->Iterations(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DeskTrackerUpdateLabTour)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DeskTrackerRecomputeOfficeTour)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
