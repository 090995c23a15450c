// coseek experiment: trials x conditions of the search run with the thesis's statistics and box
// plots (issue F, thesis 5.4); `coseek experiment merge` joins the shards of a job array.

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "coseek/core/error.hpp"
#include "coseek/robot/conditions.hpp"
#include "coseek/sim/experiment.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/search_run.hpp"

namespace {

namespace sim = coseek::sim;
namespace robot = coseek::robot;

// "all" or a comma-separated list of condition names.
std::vector<robot::Condition> parse_conditions(const std::string& text) {
  if (text == "all") return robot::all_conditions();
  std::vector<robot::Condition> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string name = text.substr(start, comma - start);
    const auto c = robot::parse_condition(name);
    if (!c) {
      std::string known;
      for (robot::Condition k : robot::all_conditions()) {
        known += (known.empty() ? "" : ", ") + std::string(robot::to_string(k));
      }
      throw coseek::Error("--conditions: unknown condition '" + name + "' (known: all, " + known +
                          ")");
    }
    for (robot::Condition seen : out) {
      if (seen == *c) throw coseek::Error("--conditions: '" + name + "' given twice");
    }
    out.push_back(*c);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

void print_warnings(const sim::ExperimentReport& report) {
  for (const std::string& w : report.warnings) coseek::app::info("warning: " + w);
}

const coseek::app::CommandRegistration kExperiment{
    "experiment",
    "Run trials x conditions of the search (paired trial seeds) and write trials.csv, "
    "summary.json, summary.md and box plots",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::string scene = "thesis_office";
        std::string conditions = "all";
        std::string out;
        std::string shard;
        std::string config;
        std::vector<std::string> sets;
        bool no_plots = false;
        sim::ExperimentOptions options;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("--scene", a->scene,
                     "scene file or shipped scene name (default thesis_office)");
      sub.add_option("--trials", a->options.trials, "trials per condition (default 21)")
          ->check(CLI::Range(1, 1000000));
      sub.add_option("--conditions", a->conditions,
                     "all, or a comma-separated list of none, robot_only, human_only, "
                     "bidirectional, oracle (default all)");
      sub.add_option("--jobs,-j", a->options.jobs,
                     "runs in parallel (default 1; the results do not depend on it)")
          ->check(CLI::Range(1, 256));
      sub.add_option("--seed", a->options.seed, "experiment seed (default 1)");
      sub.add_option("--out,-o", a->out, "output directory (required)");
      sub.add_option("--shard", a->shard,
                     "K/N: run trials i with i % N == K-1 only, into a shard directory for "
                     "`coseek experiment merge`");
      sub.add_option("--config", a->config, "YAML config (run, dialogue, person, robot sections)");
      sub.add_option("--set", a->sets, "override a config value: section.key=value (repeatable)");
      sub.add_flag("--keep-runs", a->options.keep_runs,
                   "also write every run's outputs to runs/<condition>/trial_<i>");
      sub.add_flag("--no-plots", a->no_plots, "do not draw the box plots");
      // Runs only for `experiment` itself, not for `experiment merge`.
      return [a] {
        if (a->out.empty()) throw coseek::Error("experiment: --out DIR is required");
        a->options.conditions = parse_conditions(a->conditions);
        if (!a->shard.empty()) a->options.shard = sim::parse_shard(a->shard);
        a->options.plots = !a->no_plots;
        a->options.run = sim::load_run_options(a->config, a->sets);
        const sim::Scene scene = sim::load_scene(sim::resolve_scene(a->scene));
        const std::size_t runs = sim::shard_trials(a->options.trials, a->options.shard).size() *
                                 a->options.conditions.size();
        coseek::app::Progress bar("experiment", runs);
        const sim::ExperimentReport report =
            sim::run_experiment(scene, a->options, a->out, {}, bar.callback());
        bar.finish();
        print_warnings(report);
        coseek::app::info("experiment: " + std::to_string(report.runs) + " runs on " + scene.name +
                          " in " + a->out +
                          (a->options.shard.count > 1
                               ? " (shard " + a->shard + "; join with coseek experiment merge)"
                               : ""));
        return 0;
      };
    }};

const coseek::app::CommandRegistration kMerge{
    "experiment merge",
    "Join the shard directories of one experiment (--shard K/N) into the full outputs",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::vector<std::string> dirs;
        std::string out;
        bool no_plots = false;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("DIR", a->dirs, "shard directories")->required();
      sub.add_option("--out,-o", a->out, "output directory")->required();
      sub.add_flag("--no-plots", a->no_plots, "do not draw the box plots");
      return [a] {
        std::vector<std::filesystem::path> dirs(a->dirs.begin(), a->dirs.end());
        sim::MergeOptions options;
        options.plots = !a->no_plots;
        const sim::ExperimentReport report = sim::merge_experiments(dirs, a->out, options);
        print_warnings(report);
        coseek::app::info("experiment merge: " + std::to_string(report.runs) + " runs from " +
                          std::to_string(dirs.size()) + " shards in " + a->out);
        return 0;
      };
    }};

}  // namespace
