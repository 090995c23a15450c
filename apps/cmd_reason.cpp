// coseek reason --scenario FILE.yaml [--output FILE.json]
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli.hpp"
#include "coseek/core/atomic_file.hpp"
#include "coseek/reasoning/scenario.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"

namespace {

namespace fs = std::filesystem;
namespace reasoning = coseek::reasoning;
namespace sim = coseek::sim;

struct ReasonArgs {
  std::string scenario;
  std::string output;
};

// `map: {scene: ...}`: the scene's true occupancy at the laser height, its desks by their top
// corners (those whose centre lies in a known area), frontiers where the known area ends.
reasoning::ScenarioMap scene_map(const reasoning::MapSpec& spec) {
  const fs::path beside = fs::path(spec.base_dir) / spec.value;
  const fs::path file = fs::path(spec.value).is_relative() && fs::is_regular_file(beside)
                            ? beside
                            : sim::resolve_scene(spec.value);
  const sim::Scene scene = sim::load_scene(file);
  reasoning::ScenarioMap m;
  m.description = "scene " + scene.name + " (" + file.string() + ")";
  const coseek::geometry::Grid2 grid =
      coseek::geometry::Grid2::covering(scene.min_corner(), scene.max_corner(), spec.resolution_m);
  const double laser_z = sim::LaserOptions{}.height_m;
  const std::vector<std::uint8_t> blocked = sim::rasterize_obstacles(
      sim::build_primitives(scene, {}), grid, laser_z - 0.01, laser_z + 0.01, 0.0);
  std::vector<std::uint8_t> states(grid.size());
  for (std::size_t i = 0; i < states.size(); ++i)
    states[i] = static_cast<std::uint8_t>(blocked[i] ? coseek::mapping::CellState::kOccupied
                                                     : coseek::mapping::CellState::kFree);
  m.labels = coseek::mapping::LabelMap(grid);
  m.labels.set_occupancy(grid, states);
  reasoning::restrict_to_known(m, spec);
  for (const sim::Desk& d : scene.desks) {
    bool known = spec.known.empty();
    for (const auto& [lo, hi] : spec.known)
      known = known || (d.center.x() >= lo.x() && d.center.y() >= lo.y() &&
                        d.center.x() <= hi.x() && d.center.y() <= hi.y());
    if (!known) continue;
    const auto corners = d.corners();
    m.desks.push_back({d.id, {corners.begin(), corners.end()}});
  }
  std::sort(m.desks.begin(), m.desks.end(),
            [](const reasoning::MapDesk& a, const reasoning::MapDesk& b) { return a.id < b.id; });
  reasoning::write_desk_ids(m);
  // The scene's bounds are its outer walls: the grid edge is not unknown space.
  coseek::mapping::FrontierOptions fo;
  fo.grid_edge_is_unknown = false;
  reasoning::recompute_frontiers(m, fo);
  m.robot_start_m = scene.robot_start.position();
  return m;
}

const coseek::app::CommandRegistration kReason{
    "reason",
    "Run route estimation, prediction, the robot's question and (with a map) its planned action "
    "on a scenario file; print JSON",
    [](CLI::App& sub) -> coseek::app::RunFn {
      auto args = std::make_shared<ReasonArgs>();
      sub.add_option("--scenario", args->scenario, "scenario file (YAML, see docs/reasoning.md)")
          ->required();
      sub.add_option("-o,--output", args->output, "write the JSON here instead of stdout");
      return [args] {
        const auto scenario = reasoning::load_scenario(args->scenario, scene_map);
        const std::string json = reasoning::reason_about(scenario);
        if (args->output.empty()) {
          std::cout << json;
        } else {
          coseek::write_bytes_atomically(args->output, json);
          coseek::app::info("wrote " + args->output);
        }
        return 0;
      };
    }};

}  // namespace
