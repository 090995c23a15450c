// coseek run: one simulated search (issue F): the robot and the simulated person search a scene for
// the trial's apples under one communication condition; writes metrics, events, trajectories, the
// robot's final maps and paths.png.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "coseek/core/error.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/search_run.hpp"

namespace {
using coseek::Error;
namespace sim = coseek::sim;
namespace robot = coseek::robot;

std::string condition_names() {
  std::string s;
  for (const robot::Condition c : robot::all_conditions())
    s += (s.empty() ? "" : ", ") + std::string(robot::to_string(c));
  return s;
}

const coseek::app::CommandRegistration kRun{
    "run",
    "Run one simulated search: robot and person look for the apples together under one "
    "communication condition",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::string scene = "thesis_office";
        std::string condition = "bidirectional";
        std::uint64_t seed = 1;
        std::string out = "out/run";
        std::string config;
        std::vector<std::string> sets;
        double time_cap_s = -1.0;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("--scene", a->scene,
                     "scene file or shipped scene name (default thesis_office)");
      sub.add_option("--condition", a->condition,
                     "communication condition: " + condition_names() + " (default bidirectional)");
      sub.add_option("--seed", a->seed, "trial seed: apples, person, noise (default 1)");
      sub.add_option("--out,-o", a->out, "output directory (default out/run)");
      sub.add_option("--config", a->config, "YAML options (format of config/default.yaml)");
      sub.add_option("--set", a->sets, "override one option: section.key=value (repeatable)");
      sub.add_option("--time-cap", a->time_cap_s, "time cap in simulated seconds (default 900)")
          ->check(CLI::PositiveNumber);
      return [a] {
        const auto condition = robot::parse_condition(a->condition);
        if (!condition) {
          throw Error("--condition: unknown condition '" + a->condition + "' (expected " +
                      condition_names() + ")");
        }
        const sim::Scene scene = sim::load_scene(sim::resolve_scene(a->scene));
        sim::RunOptions options = sim::load_run_options(a->config, a->sets);
        options.condition = *condition;
        options.seed = a->seed;
        if (a->time_cap_s > 0.0) options.time_cap_s = a->time_cap_s;

        coseek::app::Progress bar("run", static_cast<std::size_t>(std::ceil(options.time_cap_s)));
        std::unique_ptr<robot::RobotAgent> agent;
        const sim::RunResult result = sim::run_search(
            scene, options, [&](double t, double) { bar.update(static_cast<std::size_t>(t)); },
            &agent);
        bar.finish();
        sim::write_run_outputs(a->out, scene, options, result, agent.get());
        const sim::RunMetrics& m = result.metrics;
        coseek::app::info(
            scene.name + ", " + robot::to_string(m.condition) + ", seed " + std::to_string(m.seed) +
            ": " +
            (m.completed ? "all " + std::to_string(m.targets) + " apples found in "
                         : "not completed, " +
                               std::to_string(m.targets_found_robot + m.targets_found_person) +
                               " of " + std::to_string(m.targets) + " apples in ") +
            coseek::app::format_number("%.1f s", m.time_s) + "; duplicates " +
            std::to_string(m.duplicate_searches) + ", distance " +
            coseek::app::format_number("%.1f m", m.total_distance_m) + " (robot " +
            coseek::app::format_number("%.1f", m.robot_distance_m) + ", person " +
            coseek::app::format_number("%.1f", m.human_distance_m) + "), questions robot->person " +
            std::to_string(m.questions_robot_to_human) + ", person->robot " +
            std::to_string(m.questions_human_to_robot) + "; wall " +
            coseek::app::format_number("%.1f s", result.timing.wall_s) + " (" +
            coseek::app::format_number("%.0fx real time", result.timing.real_time_factor) +
            ") -> " + a->out);
        return 0;
      };
    }};

}  // namespace
