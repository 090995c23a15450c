// plan_action (thesis 3.4) on the office scene at the robot's 0.05 m grid, with the occlusion on
// the occupancy grid (2D) and in a voxel map built from the rendered office tour (3D). Cases: all
// 15 desks unseen (the first plan of a search) and one desk left (desk 8; the others seen).
// Counters: positions evaluated, rays cast, the chosen desk and its visible cells (the gain in
// the label).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "coseek/geometry/pointing.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/depth_to_cloud.hpp"
#include "coseek/perception/filter_pipeline.hpp"
#include "coseek/reasoning/action_planning.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace {

using namespace coseek;

struct OfficeWorld {
  mapping::LabelMap labels;
  mapping::VoxelMap voxels;
  Eigen::Vector2d robot_m;
};

const OfficeWorld& office() {
  static const std::unique_ptr<OfficeWorld> world = [] {
    auto w = std::make_unique<OfficeWorld>();
    const sim::Scene scene = sim::load_scene(sim::resolve_scene("office"));
    const geometry::Grid2 grid =
        geometry::Grid2::covering(scene.min_corner(), scene.max_corner(), 0.05);
    const sim::ScenePrimitives prims = sim::build_primitives(scene, sim::place_targets(scene, 1));
    const std::vector<std::uint8_t> blocked =
        sim::rasterize_obstacles(prims, grid, 0.29, 0.31, 0.0);
    std::vector<std::uint8_t> states(grid.size());
    for (std::size_t i = 0; i < states.size(); ++i)
      states[i] = static_cast<std::uint8_t>(blocked[i] ? mapping::CellState::kOccupied
                                                       : mapping::CellState::kFree);
    w->labels = mapping::LabelMap(grid);
    w->labels.set_occupancy(grid, states);
    for (const sim::Desk& d : scene.desks) {
      const auto corners = d.corners();
      for (std::size_t i = 0; i < grid.size(); ++i) {
        const geometry::Cell c = grid.cell_at(i);
        if (coseek::geometry::point_in_polygon(corners, grid.center_of(c)))
          w->labels.set_desk_id(c, static_cast<std::uint16_t>(d.id));
      }
    }
    // The voxel map of the office tour, frames every 2 s (as the desk detector bench).
    const sim::TourOptions options;
    const sim::TourPlan plan = sim::plan_tour(scene, options);
    const sim::Renderer renderer(prims);
    coseek::Rng rng(coseek::derive_seed(1, "planning-bench-depth"));
    for (double t = plan.trajectory.start_s(); t <= plan.trajectory.end_s(); t += 2.0) {
      const sim::TrajectorySample s = plan.trajectory.at(t);
      const Eigen::Isometry3d pose = sim::camera_pose(s.base, s.pan_rad, s.tilt_rad, options.head);
      const perception::RgbdFrame frame = renderer.render_rgbd(pose, t, rng);
      w->voxels.integrate(
          perception::filter_cloud(perception::depth_to_camera_cloud(frame), pose).points,
          pose.translation());
    }
    w->robot_m = scene.robot_start.position();
    return w;
  }();
  return *world;
}

void BM_PlanAction(benchmark::State& state) {
  const bool with_voxels = state.range(0) != 0;
  const bool one_desk_left = state.range(1) != 0;
  const OfficeWorld& w = office();
  mapping::LabelMap labels = w.labels;
  if (one_desk_left) {
    for (std::size_t i = 0; i < labels.desk_ids().size(); ++i) {
      const int id = labels.desk_ids()[i];
      if (id != 0 && id != 8) labels.add_coverage(labels.grid().cell_at(i), mapping::kSeenByRobot);
    }
  }
  reasoning::PlanningInput in;
  in.map = &labels;
  in.robot_m = w.robot_m;
  in.voxels = with_voxels ? &w.voxels : nullptr;
  reasoning::PlannedAction a;
  for (auto _ : state) {
    a = reasoning::plan_action(in);
    benchmark::DoNotOptimize(a.visible_cells);  // (an integer: the inline asm can garble doubles)
  }
  state.counters["evaluated"] = static_cast<double>(a.stats.evaluated);
  state.counters["rays"] = static_cast<double>(a.stats.rays_cast);
  state.counters["visible_cells"] = static_cast<double>(a.visible_cells);
  state.counters["target_desk"] = a.target_id;
  state.SetLabel(std::string(with_voxels ? "voxel occlusion" : "grid occlusion") +
                 (one_desk_left ? ", desk 8 left" : ", all desks unseen") + ", gain " +
                 std::to_string(a.gain) + ", travel " + std::to_string(a.travel_time_s) + " s");
}
BENCHMARK(BM_PlanAction)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"voxels", "one_left"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
