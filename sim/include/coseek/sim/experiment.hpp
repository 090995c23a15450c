#pragma once
// Experiments (issue F, thesis 5.4): trials x conditions of the search run, with the statistics
// and pictures of the thesis. Trial i has the seed derive_seed(seed, "trial", i) in every
// condition (a paired design: the apples, drawn from the trial seed inside the run, and every other
// random stream are the same across conditions). Runs are placed by index, so the outputs are
// byte-identical at any number of jobs, and a sharded experiment merged is byte-identical to the
// unsharded one.
//
// Output directory (written staged, appearing complete or not at all):
//   experiment.json  identity: scene, scene and options hashes, seed, trials, conditions, shard
//   config.yaml      the base run options (run_options_to_yaml; options_hash is its hash)
//   trials.csv       a row per trial and condition: trial, seed, condition, every scalar metric
//   summary.json     {"conditions": {NAME: {METRIC: {mean, sd, ci95, n}}}, "tests": {...}}
//   summary.md       the thesis's Table 5.1 and Tables 5.2-5.4 layouts, paired tests, the thesis
//   box_<metric>.png box plots of time, duplicates and distance (thesis Figures 5.2-5.4)
//   runs/<condition>/trial_<i>/  each run's own outputs, when keep_runs is set
// A shard (count > 1) writes experiment.json, config.yaml, trials.csv and runs/ only;
// merge_experiments joins shards into the full outputs.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "coseek/robot/conditions.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/search_run.hpp"

namespace coseek::sim {

// Shard K of N (1 <= K <= N): trial indices i with i % N == K - 1 (round robin, so shards of an
// experiment take about equally long).
struct Shard {
  int index = 1;
  int count = 1;
};
// Parses "K/N"; throws coseek::Error naming the text otherwise.
[[nodiscard]] Shard parse_shard(const std::string& text);
// The trial indices of a shard, ascending.
[[nodiscard]] std::vector<int> shard_trials(int trials, const Shard& shard);
// The seed of trial i (the same in every condition).
[[nodiscard]] std::uint64_t trial_seed(std::uint64_t seed, int trial);

struct ExperimentOptions {
  int trials = 21;  // thesis 5.4: 21 participants
  std::vector<robot::Condition> conditions = robot::all_conditions();
  int jobs = 1;  // parallel runs; results do not depend on it
  std::uint64_t seed = 1;
  Shard shard;
  RunOptions run;          // the base options; condition and seed are set per run
  bool keep_runs = false;  // also write each run's outputs to runs/<condition>/trial_<i>
  bool plots = true;       // box plots through scripts/plot_experiment.py
  // The plotting script and interpreter; an empty script means plot_script_path().
  std::filesystem::path plot_script;
  std::string python = "/usr/bin/python3";
};

// One run of the experiment: the metrics of `options` (condition and seed set) on the scene.
using TrialFunction = std::function<RunMetrics(const Scene&, const RunOptions&)>;
// (runs done, runs in total); called from worker threads one at a time.
using ExperimentProgress = std::function<void(std::size_t, std::size_t)>;

// A row of trials.csv.
struct TrialRow {
  int trial = 0;
  std::uint64_t seed = 0;
  robot::Condition condition = robot::Condition::kNone;
  std::vector<double> values;  // one per TrialTable::metrics
};
struct TrialTable {
  std::vector<std::string> metrics;  // scalar metric names (metrics.json keys), in column order
  std::vector<TrialRow> rows;        // by trial, then condition in the experiment's order
};

// The metric columns of trials.csv: scalar_metric_names() without the seed (a column already).
[[nodiscard]] std::vector<std::string> experiment_metric_names();

// Runs the experiment's shard: every (trial, condition) with `trial` (empty: run_search; then
// keep_runs writes each run's outputs under `runs_dir`). Throws coseek::Error for bad options.
[[nodiscard]] TrialTable run_trials(const Scene& scene, const ExperimentOptions& options,
                                    const TrialFunction& trial = {},
                                    const ExperimentProgress& progress = {},
                                    const std::filesystem::path& runs_dir = {});

struct ExperimentReport {
  std::size_t runs = 0;
  std::vector<std::string> warnings;  // e.g. box plots not drawn (no python or matplotlib)
};

// Runs the experiment and writes its outputs to `out_dir` (see the top of this file).
ExperimentReport run_experiment(const Scene& scene, const ExperimentOptions& options,
                                const std::filesystem::path& out_dir,
                                const TrialFunction& trial = {},
                                const ExperimentProgress& progress = {});

struct MergeOptions {
  bool plots = true;
  std::filesystem::path plot_script;
  std::string python = "/usr/bin/python3";
};
// Joins shard directories of one experiment into `out_dir`, with the outputs of an unsharded run
// (byte-identical). Throws coseek::Error when a shard is missing or unreadable, when shards are of
// different experiments (scene, options, seed, trials, conditions), or when trials are duplicated
// or missing.
ExperimentReport merge_experiments(const std::vector<std::filesystem::path>& shard_dirs,
                                   const std::filesystem::path& out_dir,
                                   const MergeOptions& options = {});

// trials.csv text, and back (throws coseek::Error "FILE:LINE:COLUMN: ..." for bad text).
[[nodiscard]] std::string trials_to_csv(const TrialTable& table);
[[nodiscard]] TrialTable parse_trials_csv(const std::string& text, const std::string& file_name);
// summary.json and summary.md of a complete table. Conditions appear in `conditions` order; the
// tests compare every condition with `none` when it is present.
[[nodiscard]] std::string summary_to_json(const TrialTable& table,
                                          const std::vector<robot::Condition>& conditions);
[[nodiscard]] std::string summary_to_markdown(const TrialTable& table,
                                              const std::vector<robot::Condition>& conditions,
                                              const std::string& scene_name);

// The FNV-1a hash of run_options_to_yaml(options) (every option but the condition and seed, which
// are per run), as 16 hex digits; shards of one experiment agree on it.
[[nodiscard]] std::string options_hash(const RunOptions& options);
// scripts/plot_experiment.py: $COSEEK_SCRIPTS_DIR, else the source tree's scripts, else the
// installed share/coseek/scripts.
[[nodiscard]] std::filesystem::path plot_script_path();

}  // namespace coseek::sim
