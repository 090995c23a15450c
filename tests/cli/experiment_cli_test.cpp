// `coseek experiment` and `coseek experiment merge` on the command line: bad arguments exit 2 with
// one clear message and no output; merge of shards (made by the library with a fake trial
// function) gives the same files as the unsharded experiment.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "coseek/core/random.hpp"
#include "coseek/sim/experiment.hpp"
#include "datasets/test_dirs.hpp"
#include "support/run_coseek.hpp"

namespace {

namespace fs = std::filesystem;
using coseek::test::file_bytes;
using coseek::test::run_coseek;
using coseek::test::scratch_dir;

void expect_usage_error(const std::string& args, const std::string& needle, const fs::path& out) {
  const coseek::test::CliRun r = run_coseek(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << args << "\n" << r.output;
  EXPECT_FALSE(fs::exists(out)) << args;
}

TEST(ExperimentCli, BadArguments) {
  const fs::path root = scratch_dir("experiment_cli_bad");
  const fs::path out = root / "out";
  const std::string o = " --out " + out.string();
  expect_usage_error("experiment --trials 2 --conditions none,sideways" + o, "sideways", out);
  expect_usage_error("experiment --trials 2 --conditions none,none" + o, "twice", out);
  expect_usage_error("experiment --trials 2 --shard 3/2" + o, "bad shard '3/2'", out);
  expect_usage_error("experiment --trials 2 --shard half" + o, "bad shard 'half'", out);
  expect_usage_error("experiment --trials 0" + o, "--trials", out);
  expect_usage_error("experiment --trials 2 --jobs 0" + o, "--jobs", out);
  expect_usage_error("experiment --trials 2", "--out", out);
  expect_usage_error("experiment --trials 2 --scene no_such_scene" + o, "no_such_scene", out);
  expect_usage_error("experiment --trials 2 --set person.no_such_key=1" + o, "no_such_key", out);
  expect_usage_error("experiment --trials 2 --config " + (root / "none.yaml").string() + o,
                     "none.yaml", out);
  expect_usage_error("experiment merge" + o, "DIR", out);
  expect_usage_error("experiment merge " + (root / "nowhere").string() + o, "nowhere", out);
  fs::create_directories(root / "empty");
  expect_usage_error("experiment merge " + (root / "empty").string() + o, "experiment.json", out);
}

coseek::sim::RunMetrics fake_trial(const coseek::sim::Scene&, const coseek::sim::RunOptions& o) {
  coseek::Rng rng(coseek::derive_seed(o.seed, coseek::robot::to_string(o.condition)));
  coseek::sim::RunMetrics m;
  m.condition = o.condition;
  m.seed = o.seed;
  m.time_s = 100.0 + 50.0 * coseek::uniform01(rng);
  m.duplicate_searches = static_cast<int>(4.0 * coseek::uniform01(rng));
  m.total_distance_m = 80.0 + 40.0 * coseek::uniform01(rng);
  return m;
}

TEST(ExperimentCli, MergeShards) {
  const fs::path root = scratch_dir("experiment_cli_merge");
  const coseek::sim::Scene scene = coseek::sim::load_scene(coseek::sim::resolve_scene("office"));
  coseek::sim::ExperimentOptions o;
  o.trials = 5;
  o.conditions = {coseek::robot::Condition::kNone, coseek::robot::Condition::kHumanOnly};
  o.plots = false;
  (void)coseek::sim::run_experiment(scene, o, root / "full", fake_trial);
  o.shard = {1, 2};
  (void)coseek::sim::run_experiment(scene, o, root / "s1", fake_trial);
  o.shard = {2, 2};
  (void)coseek::sim::run_experiment(scene, o, root / "s2", fake_trial);

  const coseek::test::CliRun r =
      run_coseek("--quiet experiment merge --no-plots " + (root / "s1").string() + " " +
                 (root / "s2").string() + " --out " + (root / "merged").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f :
       {"experiment.json", "config.yaml", "trials.csv", "summary.json", "summary.md"}) {
    EXPECT_EQ(file_bytes(root / "full" / f), file_bytes(root / "merged" / f)) << f;
  }
  // One shard alone: refused, exit 2, nothing written.
  expect_usage_error("experiment merge --no-plots " + (root / "s1").string() + " --out " +
                         (root / "half").string(),
                     "missing", root / "half");
}

}  // namespace
