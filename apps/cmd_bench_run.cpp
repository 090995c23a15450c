// coseek bench run: time full simulated search runs on one thread (JSON on stdout): wall and CPU
// time per run, the real-time factor, and the share of each stage.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/stopwatch.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/search_run.hpp"

namespace {
namespace sim = coseek::sim;
namespace robot = coseek::robot;
using coseek::Error;
using coseek::thread_cpu_s;

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

const coseek::app::CommandRegistration kBenchRun{
    "bench run",
    "Time full simulated search runs on one thread (JSON: wall time per run, real-time factor, "
    "share per stage)",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::string scene = "thesis_office";
        std::vector<std::string> conditions{"none", "robot_only", "human_only", "bidirectional"};
        int seeds = 2;
        std::uint64_t first_seed = 1;
        std::string config;
        std::vector<std::string> sets;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("--scene", a->scene, "scene (default thesis_office)");
      sub.add_option("--conditions", a->conditions, "conditions to time (default the four)")
          ->delimiter(',');
      sub.add_option("--seeds", a->seeds, "seeds per condition (default 2)")
          ->check(CLI::Range(1, 1000));
      sub.add_option("--first-seed", a->first_seed, "first seed (default 1)");
      sub.add_option("--config", a->config, "YAML options");
      sub.add_option("--set", a->sets, "override one option: section.key=value");
      return [a] {
        const sim::Scene scene = sim::load_scene(sim::resolve_scene(a->scene));
        const sim::RunOptions base = sim::load_run_options(a->config, a->sets);
        nlohmann::ordered_json runs = nlohmann::ordered_json::array();
        std::vector<double> wall, cpu, factor, cpu_factor, sim_s;
        std::map<std::string, double> stage_total;
        double wall_total = 0.0;
        for (const std::string& name : a->conditions) {
          const auto condition = robot::parse_condition(name);
          if (!condition) throw Error("--conditions: unknown condition '" + name + "'");
          for (int k = 0; k < a->seeds; ++k) {
            sim::RunOptions o = base;
            o.condition = *condition;
            o.seed = a->first_seed + static_cast<std::uint64_t>(k);
            const double c0 = thread_cpu_s();
            const sim::RunResult r = sim::run_search(scene, o);
            const double c = thread_cpu_s() - c0;
            const double t = r.metrics.time_s;
            wall.push_back(r.timing.wall_s);
            cpu.push_back(c);
            sim_s.push_back(t);
            factor.push_back(r.timing.real_time_factor);
            cpu_factor.push_back(c > 0.0 ? t / c : 0.0);
            wall_total += r.timing.wall_s;
            nlohmann::ordered_json stages;
            for (const auto& [stage, s] : r.timing.stage_s) {
              stages[stage] = s;
              stage_total[stage] += s;
            }
            runs.push_back({{"condition", name},
                            {"seed", o.seed},
                            {"simulated_s", t},
                            {"completed", r.metrics.completed},
                            {"wall_s", r.timing.wall_s},
                            {"cpu_s", c},
                            {"real_time_factor", r.timing.real_time_factor},
                            {"stage_s", stages}});
            coseek::app::detail(name + " seed " + std::to_string(o.seed) + ": " +
                                std::to_string(r.timing.real_time_factor) + "x real time");
          }
        }
        nlohmann::ordered_json share;
        for (const auto& [stage, s] : stage_total)
          share[stage] = wall_total > 0 ? s / wall_total : 0;
        nlohmann::ordered_json out;
        out["scene"] = scene.name;
        out["runs"] = runs;
        out["wall_s"] = {{"median", median_of(wall)},
                         {"min", *std::min_element(wall.begin(), wall.end())},
                         {"max", *std::max_element(wall.begin(), wall.end())}};
        out["cpu_s_median"] = median_of(cpu);
        out["simulated_s_median"] = median_of(sim_s);
        out["real_time_factor"] = {{"median", median_of(factor)},
                                   {"min", *std::min_element(factor.begin(), factor.end())},
                                   {"cpu_median", median_of(cpu_factor)}};
        out["stage_share"] = share;
        std::cout << out.dump(2) << std::endl;
        return 0;
      };
    }};

}  // namespace
