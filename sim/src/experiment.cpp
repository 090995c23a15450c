#include "coseek/sim/experiment.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include <nlohmann/json.hpp>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/sim/statistics.hpp"

namespace coseek::sim {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kFormat = "coseek-experiment";
constexpr int kFormatVersion = 1;
constexpr const char* kReference = "none";

// The metrics of the thesis's tables and figures (5.3), in table order.
struct ThesisMetric {
  const char* name;
  const char* column;  // Table 5.1 column
  const char* title;   // Tables 5.2-5.4 caption
};
constexpr ThesisMetric kThesisMetrics[] = {
    {"time_s", "Average time taken [s]", "Total time taken per search task"},
    {"duplicate_searches", "Average duplicated searches", "Duplicate searches"},
    {"total_distance_m", "Average distance cost [m]", "Total distance cost"},
};

// The thesis's Table 5.1 (21 participants in VR): time [s], duplicates, distance [m].
struct ThesisRow {
  robot::Condition condition;
  double values[3];
};
constexpr ThesisRow kThesisTable51[] = {
    {robot::Condition::kNone, {156.33, 2.95, 126.33}},
    {robot::Condition::kRobotOnly, {148.00, 1.43, 114.14}},
    {robot::Condition::kHumanOnly, {146.81, 0.86, 101.13}},
    {robot::Condition::kBidirectional, {159.14, 1.48, 106.96}},
};

const char* display_name(robot::Condition c) {
  switch (c) {
    case robot::Condition::kNone:
      return "None";
    case robot::Condition::kRobotOnly:
      return "Robot-only";
    case robot::Condition::kHumanOnly:
      return "Human-only";
    case robot::Condition::kBidirectional:
      return "Bidirectional";
    case robot::Condition::kOracle:
      return "Oracle";
  }
  return "None";
}

// Shortest text that reads back to the same double (CSV and hashes).
std::string number_text(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return std::isnan(v) ? "n/a" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string signed_fixed(double v, int decimals) {
  return (std::isfinite(v) && v > 0.0 ? "+" : "") + fixed(v, decimals);
}

// p-values as the thesis prints them: six decimals, small ones in scientific notation.
std::string p_text(double p) {
  if (!std::isfinite(p)) return "n/a";
  if (p != 0.0 && p < 1e-4) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2e", p);
    return buf;
  }
  return fixed(p, 6);
}

std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string hex16(std::uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string scene_hash(const Scene& scene) { return hex16(fnv1a(scene_to_yaml(scene))); }

void check_options(const ExperimentOptions& o) {
  if (o.trials < 1)
    throw Error("experiment: trials must be at least 1 (got " + std::to_string(o.trials) + ")");
  if (o.conditions.empty()) throw Error("experiment: no condition given");
  for (std::size_t i = 0; i < o.conditions.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (o.conditions[i] == o.conditions[j]) {
        throw Error(std::string("experiment: condition '") + to_string(o.conditions[i]) +
                    "' given twice");
      }
    }
  }
  if (o.jobs < 1) throw Error("experiment: jobs must be at least 1");
  if (o.shard.count < 1 || o.shard.index < 1 || o.shard.index > o.shard.count) {
    throw Error("experiment: shard " + std::to_string(o.shard.index) + "/" +
                std::to_string(o.shard.count) + " is not K/N with 1 <= K <= N");
  }
}

// Values of one metric per condition, ordered by trial.
std::vector<double> column(const TrialTable& table, robot::Condition c, std::size_t metric) {
  std::vector<const TrialRow*> rows;
  for (const TrialRow& r : table.rows) {
    if (r.condition == c) rows.push_back(&r);
  }
  std::sort(rows.begin(), rows.end(),
            [](const TrialRow* a, const TrialRow* b) { return a->trial < b->trial; });
  std::vector<double> out;
  out.reserve(rows.size());
  for (const TrialRow* r : rows) out.push_back(r->values[metric]);
  return out;
}

// The conditions of `order` that have rows in the table.
std::vector<robot::Condition> present_conditions(const TrialTable& table,
                                                 const std::vector<robot::Condition>& order) {
  std::vector<robot::Condition> out;
  for (robot::Condition c : order) {
    for (const TrialRow& r : table.rows) {
      if (r.condition == c) {
        out.push_back(c);
        break;
      }
    }
  }
  return out;
}

std::size_t metric_index(const TrialTable& table, const std::string& name) {
  for (std::size_t i = 0; i < table.metrics.size(); ++i) {
    if (table.metrics[i] == name) return i;
  }
  return table.metrics.size();
}

// A condition's change against None over the trials both ran (paired by trial): the mean paired
// difference with its 95 % Student-t interval, and both relative to None's mean.
struct PairedChange {
  std::size_t n = 0;
  double mean_difference = 0.0;
  double ci95_low = 0.0, ci95_high = 0.0;
  double reference_mean = 0.0;
  [[nodiscard]] double relative(double v) const { return 100.0 * v / reference_mean; }
};

std::optional<PairedChange> paired_change(const TrialTable& table, robot::Condition c,
                                          std::size_t metric) {
  std::map<long long, double> reference;
  for (const TrialRow& r : table.rows) {
    if (r.condition == robot::Condition::kNone) reference[r.trial] = r.values[metric];
  }
  std::map<long long, double> values;
  for (const TrialRow& r : table.rows) {
    if (r.condition == c && reference.count(r.trial)) values[r.trial] = r.values[metric];
  }
  if (values.size() < 2) return std::nullopt;
  std::vector<double> diffs, ref;
  for (const auto& [trial, v] : values) {  // map order: by trial
    diffs.push_back(v - reference[trial]);
    ref.push_back(reference[trial]);
  }
  PairedChange out;
  out.n = diffs.size();
  out.mean_difference = mean(diffs);
  std::tie(out.ci95_low, out.ci95_high) = mean_confidence_interval(diffs, 0.95);
  out.reference_mean = mean(ref);
  return out;
}

// The thesis's Table 5.1 change of a condition against None, in percent (NaN: not in the thesis).
double thesis_change_percent(robot::Condition c, std::size_t thesis_metric) {
  double none = std::nan(""), value = std::nan("");
  for (const ThesisRow& row : kThesisTable51) {
    if (row.condition == robot::Condition::kNone) none = row.values[thesis_metric];
    if (row.condition == c) value = row.values[thesis_metric];
  }
  return 100.0 * (value - none) / none;
}

Json test_json(const TTestResult& r) {
  Json j;
  j["df"] = r.df;
  j["t"] = r.t;  // +-inf (no spread) is written as null
  j["p_one_sided"] = r.p_one_sided;
  j["p_two_sided"] = r.p_two_sided;
  j["mean_difference"] = r.mean_difference;
  j["mark"] = significance_mark(r.p_one_sided);
  return j;
}

enum class TestKind { kUnpaired, kWelch, kPaired };

// The test of `c` against `none` for a metric, if both have enough values.
std::optional<TTestResult> run_test(const TrialTable& table, robot::Condition c, std::size_t metric,
                                    TestKind kind) {
  const std::vector<double> a = column(table, robot::Condition::kNone, metric);
  const std::vector<double> b = column(table, c, metric);
  if (a.size() < 2 || b.size() < 2) return std::nullopt;
  switch (kind) {
    case TestKind::kUnpaired:
      return unpaired_t_test(a, b);
    case TestKind::kWelch:
      return welch_t_test(a, b);
    case TestKind::kPaired:
      if (a.size() != b.size()) return std::nullopt;
      return paired_t_test(a, b);
  }
  return std::nullopt;
}

Json experiment_json(const std::string& scene_name, const std::string& scene_hash_text,
                     const std::string& options_hash_text, std::uint64_t seed, int trials,
                     const std::vector<robot::Condition>& conditions, const Shard& shard,
                     const std::vector<int>& trial_indices) {
  Json j;
  j["format"] = kFormat;
  j["version"] = kFormatVersion;
  j["scene"] = scene_name;
  j["scene_hash"] = scene_hash_text;
  j["options_hash"] = options_hash_text;
  j["seed"] = seed;
  j["trials"] = trials;
  Json names = Json::array();
  for (robot::Condition c : conditions) names.push_back(to_string(c));
  j["conditions"] = names;
  j["shard"] = {{"index", shard.index}, {"count", shard.count}};
  j["trial_indices"] = trial_indices;
  return j;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

// Runs the plotting script on `dir` (which holds trials.csv); a warning on failure.
void draw_plots(const fs::path& dir, fs::path script, const std::string& python,
                std::vector<std::string>& warnings) {
  if (script.empty()) script = plot_script_path();
  if (!fs::is_regular_file(python)) {
    warnings.push_back("box plots not drawn: " + python +
                       " not found (Debian: apt install python3 python3-matplotlib)");
    return;
  }
  if (!fs::is_regular_file(script)) {
    warnings.push_back("box plots not drawn: " + script.string() +
                       " not found (set COSEEK_SCRIPTS_DIR)");
    return;
  }
  const std::string command = shell_quote(python) + " " + shell_quote(script.string()) + " " +
                              shell_quote(dir.string()) + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) {
    warnings.push_back("box plots not drawn: could not start " + python);
    return;
  }
  std::string output;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
  const int status = ::pclose(pipe);
  if (status != 0) {
    while (!output.empty() && (output.back() == '\n' || output.back() == '\r')) output.pop_back();
    const std::size_t last = output.rfind('\n');
    const std::string line = last == std::string::npos ? output : output.substr(last + 1);
    warnings.push_back("box plots not drawn: " + script.string() + " failed" +
                       (line.empty() ? std::string() : ": " + line));
  }
}

// The outputs of a complete experiment (or one shard) into a staged directory.
// `produce` makes the table, given where per-run outputs go (runs/ of the staged directory).
ExperimentReport write_outputs(const fs::path& out_dir, const Json& identity,
                               const std::function<TrialTable(const fs::path&)>& produce,
                               const std::vector<robot::Condition>& conditions,
                               const std::string& config_yaml, const std::string& scene_name,
                               bool complete, bool plots, const fs::path& script,
                               const std::string& python) {
  ExperimentReport report;
  StagedDirectory staged(out_dir);
  const fs::path& dir = staged.staging_path();
  const TrialTable table = produce(dir / "runs");
  report.runs = table.rows.size();
  write_bytes_atomically(dir / "experiment.json", identity.dump(2) + "\n");
  write_bytes_atomically(dir / "config.yaml", config_yaml);
  write_bytes_atomically(dir / "trials.csv", trials_to_csv(table));
  if (complete) {
    write_bytes_atomically(dir / "summary.json", summary_to_json(table, conditions));
    write_bytes_atomically(dir / "summary.md", summary_to_markdown(table, conditions, scene_name));
    if (plots) draw_plots(dir, script, python, report.warnings);
  }
  staged.commit();
  return report;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::in_file(path.string(), "cannot read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A shard directory read back.
struct ShardData {
  fs::path dir;
  Json identity;
  TrialTable table;
  std::string config_yaml;
};

ShardData read_shard(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw Error::in_file(dir.string(), "no such experiment directory");
  ShardData s;
  s.dir = dir;
  const fs::path json_path = dir / "experiment.json";
  if (!fs::is_regular_file(json_path)) {
    throw Error::in_file(json_path.string(), "missing: not an experiment or shard directory");
  }
  try {
    s.identity = Json::parse(read_text(json_path));
  } catch (const Json::parse_error& e) {
    throw Error::in_file(json_path.string(), std::string("not valid JSON: ") + e.what());
  }
  const char* keys[] = {"format", "scene",      "scene_hash", "options_hash", "seed",
                        "trials", "conditions", "shard",      "trial_indices"};
  for (const char* k : keys) {
    if (!s.identity.is_object() || !s.identity.contains(k)) {
      throw Error::in_file(json_path.string(), std::string("missing key '") + k + "'");
    }
  }
  if (s.identity["format"] != kFormat) {
    throw Error::in_file(json_path.string(),
                         "not a coseek experiment (format is not '" + std::string(kFormat) + "')");
  }
  const fs::path config_path = dir / "config.yaml";
  s.config_yaml = read_text(config_path);
  if (hex16(fnv1a(s.config_yaml)) != s.identity["options_hash"]) {
    throw Error::in_file(config_path.string(),
                         "does not match the options_hash of experiment.json (edited?)");
  }
  const fs::path csv_path = dir / "trials.csv";
  s.table = parse_trials_csv(read_text(csv_path), csv_path.string());
  return s;
}

}  // namespace

Shard parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  auto bad = [&] {
    return Error("bad shard '" + text + "': expected K/N with 1 <= K <= N (e.g. 2/4)");
  };
  if (slash == std::string::npos) throw bad();
  Shard s;
  const char* b = text.data();
  const char* e = text.data() + text.size();
  auto r1 = std::from_chars(b, b + slash, s.index);
  auto r2 = std::from_chars(b + slash + 1, e, s.count);
  if (r1.ec != std::errc() || r1.ptr != b + slash || r2.ec != std::errc() || r2.ptr != e ||
      slash == 0 || s.count < 1 || s.index < 1 || s.index > s.count) {
    throw bad();
  }
  return s;
}

std::vector<int> shard_trials(int trials, const Shard& shard) {
  std::vector<int> out;
  for (int i = 0; i < trials; ++i) {
    if (i % shard.count == shard.index - 1) out.push_back(i);
  }
  return out;
}

std::uint64_t trial_seed(std::uint64_t seed, int trial) {
  return coseek::derive_seed(seed, "trial", static_cast<std::uint64_t>(trial));
}

std::vector<std::string> experiment_metric_names() {
  std::vector<std::string> names;
  for (const std::string& n : scalar_metric_names()) {
    if (n != "seed" && n != "trial") names.push_back(n);
  }
  return names;
}

std::string options_hash(const RunOptions& options) {
  // Every section of the config (run, dialogue, person, robot); condition and seed are per run
  // and not in it.
  return hex16(fnv1a(run_options_to_yaml(options)));
}

fs::path plot_script_path() {
  const char* name = "plot_experiment.py";
  if (const char* env = std::getenv("COSEEK_SCRIPTS_DIR"); env != nullptr && *env != '\0') {
    return fs::path(env) / name;
  }
#ifdef COSEEK_SOURCE_SCRIPTS_DIR
  if (fs::is_directory(COSEEK_SOURCE_SCRIPTS_DIR))
    return fs::path(COSEEK_SOURCE_SCRIPTS_DIR) / name;
#endif
#ifdef COSEEK_INSTALL_SCRIPTS_DIR
  return fs::path(COSEEK_INSTALL_SCRIPTS_DIR) / name;
#else
  return fs::path("scripts") / name;
#endif
}

TrialTable run_trials(const Scene& scene, const ExperimentOptions& options,
                      const TrialFunction& trial, const ExperimentProgress& progress,
                      const fs::path& runs_dir) {
  check_options(options);
  const std::vector<int> trials = shard_trials(options.trials, options.shard);
  const std::size_t n_conditions = options.conditions.size();
  const std::size_t total = trials.size() * n_conditions;

  TrialTable table;
  table.metrics = experiment_metric_names();
  table.rows.resize(total);

  // The default trial is run_search; with keep_runs its outputs go under runs_dir.
  const bool keep = !trial && options.keep_runs && !runs_dir.empty();

  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::vector<std::exception_ptr> errors(total);
  std::mutex progress_mutex;
  std::size_t done = 0;
  if (progress) progress(0, total);

  auto work = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= total || failed.load()) return;
      const int trial_index = trials[k / n_conditions];
      const robot::Condition condition = options.conditions[k % n_conditions];
      RunOptions ro = options.run;
      ro.condition = condition;
      ro.seed = trial_seed(options.seed, trial_index);
      try {
        RunMetrics metrics;
        if (trial) {
          metrics = trial(scene, ro);
        } else if (!keep) {
          metrics = run_search(scene, ro).metrics;
        } else {
          std::unique_ptr<robot::RobotAgent> robot;
          const RunResult result = run_search(scene, ro, {}, &robot);
          char name[32];
          std::snprintf(name, sizeof name, "trial_%03d", trial_index);
          write_run_outputs(runs_dir / to_string(condition) / name, scene, ro, result, robot.get());
          metrics = result.metrics;
        }
        TrialRow& row = table.rows[k];
        row.trial = trial_index;
        row.seed = ro.seed;
        row.condition = condition;
        row.values.reserve(table.metrics.size());
        for (const std::string& m : table.metrics) row.values.push_back(metric_value(metrics, m));
      } catch (...) {
        errors[k] = std::current_exception();
        failed.store(true);
        return;
      }
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, total);
      }
    }
  };
  const int jobs = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options.jobs),
                                                          std::max<std::size_t>(total, 1)));
  if (jobs <= 1) {
    work();
  } else {
    std::vector<std::thread> threads;
    threads.reserve(static_cast<std::size_t>(jobs));
    for (int j = 0; j < jobs; ++j) threads.emplace_back(work);
    for (std::thread& t : threads) t.join();
  }
  // The first failing run in index order (the same whatever the thread count).
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return table;
}

ExperimentReport run_experiment(const Scene& scene, const ExperimentOptions& options,
                                const fs::path& out_dir, const TrialFunction& trial,
                                const ExperimentProgress& progress) {
  check_options(options);
  if (options.keep_runs && trial) {
    throw std::invalid_argument("run_experiment: keep_runs needs the default trial (run_search)");
  }
  const Json identity = experiment_json(scene.name, scene_hash(scene), options_hash(options.run),
                                        options.seed, options.trials, options.conditions,
                                        options.shard, shard_trials(options.trials, options.shard));
  const auto produce = [&](const fs::path& runs_dir) {
    return run_trials(scene, options, trial, progress, options.keep_runs ? runs_dir : fs::path());
  };
  return write_outputs(out_dir, identity, produce, options.conditions,
                       run_options_to_yaml(options.run), scene.name, options.shard.count == 1,
                       options.plots, options.plot_script, options.python);
}

ExperimentReport merge_experiments(const std::vector<fs::path>& shard_dirs, const fs::path& out_dir,
                                   const MergeOptions& options) {
  if (shard_dirs.empty()) throw Error("experiment merge: no shard directory given");
  std::vector<ShardData> shards;
  shards.reserve(shard_dirs.size());
  for (const fs::path& d : shard_dirs) shards.push_back(read_shard(d));

  const ShardData& first = shards.front();
  const char* same_keys[] = {"scene", "scene_hash", "options_hash", "seed", "trials", "conditions"};
  for (const ShardData& s : shards) {
    for (const char* k : same_keys) {
      if (s.identity[k] != first.identity[k]) {
        throw Error("experiment merge: " + s.dir.string() + " and " + first.dir.string() +
                    " are not shards of the same experiment (" + k + ": " + s.identity[k].dump() +
                    " vs " + first.identity[k].dump() + ")");
      }
    }
    if (s.identity["shard"]["count"] != first.identity["shard"]["count"]) {
      throw Error("experiment merge: " + s.dir.string() + " is shard " +
                  s.identity["shard"]["index"].dump() + "/" + s.identity["shard"]["count"].dump() +
                  " but " + first.dir.string() + " is one of " +
                  first.identity["shard"]["count"].dump());
    }
    if (s.table.metrics != first.table.metrics) {
      throw Error::in_file((s.dir / "trials.csv").string(),
                           "metric columns differ from " + (first.dir / "trials.csv").string());
    }
  }

  std::vector<robot::Condition> conditions;
  for (const Json& name : first.identity["conditions"]) {
    const auto c = robot::parse_condition(name.get<std::string>());
    if (!c) {
      throw Error::in_file((first.dir / "experiment.json").string(),
                           "unknown condition " + name.dump());
    }
    conditions.push_back(*c);
  }
  const int trials = first.identity["trials"].get<int>();
  const std::uint64_t seed = first.identity["seed"].get<std::uint64_t>();

  // Each trial exactly once, each shard's rows exactly its trials x conditions.
  std::map<int, fs::path> owner;
  for (const ShardData& s : shards) {
    const fs::path csv = s.dir / "trials.csv";
    std::set<std::pair<int, int>> expected;
    for (const Json& t : s.identity["trial_indices"]) {
      const int i = t.get<int>();
      if (i < 0 || i >= trials) {
        throw Error::in_file((s.dir / "experiment.json").string(),
                             "trial " + std::to_string(i) + " out of range");
      }
      const auto [it, inserted] = owner.emplace(i, s.dir);
      if (!inserted) {
        throw Error("experiment merge: trial " + std::to_string(i) + " is in both " +
                    it->second.string() + " and " + s.dir.string() + " (a shard given twice?)");
      }
      for (std::size_t c = 0; c < conditions.size(); ++c) {
        expected.emplace(i, static_cast<int>(conditions[c]));
      }
    }
    std::set<std::pair<int, int>> seen;
    for (const TrialRow& r : s.table.rows) {
      const std::pair<int, int> key{r.trial, static_cast<int>(r.condition)};
      if (expected.count(key) == 0 || !seen.insert(key).second) {
        throw Error::in_file(csv.string(), "unexpected or repeated row for trial " +
                                               std::to_string(r.trial) + ", condition " +
                                               to_string(r.condition));
      }
      if (r.seed != trial_seed(seed, r.trial)) {
        throw Error::in_file(csv.string(), "trial " + std::to_string(r.trial) + " has seed " +
                                               std::to_string(r.seed) +
                                               ", not the experiment's trial seed");
      }
    }
    if (seen.size() != expected.size()) {
      throw Error::in_file(csv.string(), "has " + std::to_string(seen.size()) + " rows, " +
                                             "experiment.json promises " +
                                             std::to_string(expected.size()));
    }
  }
  std::string missing;
  int n_missing = 0;
  for (int i = 0; i < trials; ++i) {
    if (owner.count(i) == 0) {
      if (n_missing < 10) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
      ++n_missing;
    }
  }
  if (n_missing > 0) {
    throw Error("experiment merge: " + std::to_string(n_missing) + " of " + std::to_string(trials) +
                " trials missing (" + missing + (n_missing > 10 ? ", ..." : "") +
                "): a shard is not given");
  }

  // Rows in the unsharded order: by trial, then condition.
  TrialTable table;
  table.metrics = first.table.metrics;
  for (const ShardData& s : shards) {
    table.rows.insert(table.rows.end(), s.table.rows.begin(), s.table.rows.end());
  }
  auto condition_rank = [&](robot::Condition c) {
    return std::find(conditions.begin(), conditions.end(), c) - conditions.begin();
  };
  std::sort(table.rows.begin(), table.rows.end(), [&](const TrialRow& a, const TrialRow& b) {
    if (a.trial != b.trial) return a.trial < b.trial;
    return condition_rank(a.condition) < condition_rank(b.condition);
  });
  std::vector<int> all(static_cast<std::size_t>(trials));
  for (int i = 0; i < trials; ++i) all[static_cast<std::size_t>(i)] = i;
  const std::string scene_name = first.identity["scene"].get<std::string>();
  const Json identity = experiment_json(scene_name, first.identity["scene_hash"].get<std::string>(),
                                        first.identity["options_hash"].get<std::string>(), seed,
                                        trials, conditions, Shard{}, all);
  const auto produce = [&](const fs::path& runs_dir) {
    for (const ShardData& s : shards) {
      const fs::path src = s.dir / "runs";
      if (!fs::is_directory(src)) continue;
      fs::create_directories(runs_dir);
      fs::copy(src, runs_dir, fs::copy_options::recursive | fs::copy_options::skip_existing);
    }
    return table;
  };
  return write_outputs(out_dir, identity, produce, conditions, first.config_yaml, scene_name, true,
                       options.plots, options.plot_script, options.python);
}

std::string trials_to_csv(const TrialTable& table) {
  std::string out = "trial,seed,condition";
  for (const std::string& m : table.metrics) out += "," + m;
  out += "\n";
  for (const TrialRow& r : table.rows) {
    out += std::to_string(r.trial) + "," + std::to_string(r.seed) + "," + to_string(r.condition);
    for (double v : r.values) out += "," + number_text(v);
    out += "\n";
  }
  return out;
}

TrialTable parse_trials_csv(const std::string& text, const std::string& file_name) {
  TrialTable table;
  std::size_t pos = 0;
  int line_no = 0;
  std::size_t fields_expected = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    // Fields with their 1-based columns.
    std::vector<std::pair<std::string, int>> fields;
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = line.find(',', start);
      fields.emplace_back(line.substr(start, comma - start), static_cast<int>(start) + 1);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (line_no == 1) {
      if (fields.size() < 3 || fields[0].first != "trial" || fields[1].first != "seed" ||
          fields[2].first != "condition") {
        throw Error::at(file_name, 1, 1, "header must start with trial,seed,condition");
      }
      for (std::size_t i = 3; i < fields.size(); ++i) table.metrics.push_back(fields[i].first);
      fields_expected = fields.size();
      continue;
    }
    if (fields.size() != fields_expected) {
      throw Error::at(file_name, line_no, 1,
                      "expected " + std::to_string(fields_expected) + " fields, found " +
                          std::to_string(fields.size()));
    }
    TrialRow row;
    auto parse_int = [&](const std::pair<std::string, int>& f, auto& value, const char* what) {
      const char* b = f.first.data();
      const char* e = b + f.first.size();
      const auto r = std::from_chars(b, e, value);
      if (r.ec != std::errc() || r.ptr != e || f.first.empty()) {
        throw Error::at(file_name, line_no, f.second,
                        std::string("bad ") + what + " '" + f.first + "'");
      }
    };
    parse_int(fields[0], row.trial, "trial");
    parse_int(fields[1], row.seed, "seed");
    const auto c = robot::parse_condition(fields[2].first);
    if (!c) {
      throw Error::at(file_name, line_no, fields[2].second,
                      "unknown condition '" + fields[2].first + "'");
    }
    row.condition = *c;
    for (std::size_t i = 3; i < fields.size(); ++i) {
      const std::string& f = fields[i].first;
      double v = 0.0;
      const auto r = std::from_chars(f.data(), f.data() + f.size(), v);
      if (f.empty() || r.ec != std::errc() || r.ptr != f.data() + f.size()) {
        throw Error::at(file_name, line_no, fields[i].second,
                        "bad number '" + f + "' for " + table.metrics[i - 3]);
      }
      row.values.push_back(v);
    }
    table.rows.push_back(std::move(row));
  }
  if (line_no == 0) throw Error::in_file(file_name, "empty (no header)");
  return table;
}

namespace {

// Each condition's change against None in percent, paired by trial, with its 95 % interval, the
// thesis's change beside it.
void change_table(std::ostringstream& md, const TrialTable& table,
                  const std::vector<robot::Condition>& present) {
  if (std::find(present.begin(), present.end(), robot::Condition::kNone) == present.end()) return;
  md << "## Change against None (paired by trial)\n\n| Communication |";
  for (const ThesisMetric& tm : kThesisMetrics) md << " " << tm.title << " | thesis |";
  md << "\n|---|";
  for (std::size_t i = 0; i < std::size(kThesisMetrics); ++i) md << "---|---|";
  md << "\n";
  for (robot::Condition c : present) {
    if (c == robot::Condition::kNone) continue;
    md << "| " << display_name(c) << " |";
    for (std::size_t k = 0; k < std::size(kThesisMetrics); ++k) {
      const std::size_t m = metric_index(table, kThesisMetrics[k].name);
      const auto ch = m == table.metrics.size() ? std::nullopt : paired_change(table, c, m);
      if (!ch) {
        md << " n/a |";
      } else {
        md << " " << signed_fixed(ch->relative(ch->mean_difference), 1) << " % ["
           << signed_fixed(ch->relative(ch->ci95_low), 1) << ", "
           << signed_fixed(ch->relative(ch->ci95_high), 1) << "] |";
      }
      const double thesis = thesis_change_percent(c, k);
      md << " " << (std::isfinite(thesis) ? signed_fixed(thesis, 1) + " %" : "-") << " |";
    }
    md << "\n";
  }
  md << "\nMean of (condition - None) over the same trial seeds, in percent of None's mean, with "
        "its 95 % interval (Student t, df = n - 1). An interval that excludes 0 is a change at "
        "the 5 % level (two-sided).\n\n";
}

// The robot's searches of the desk it chose to look at against incidental ones (its camera
// covered the desk while it looked at another, drove or approached the person).
void robot_split_table(std::ostringstream& md, const TrialTable& table,
                       const std::vector<robot::Condition>& present) {
  const char* robot_split[] = {"desk_searches_robot", "desk_searches_robot_chosen",
                               "duplicate_searches_robot", "duplicate_searches_robot_chosen"};
  bool has_split = true;
  for (const char* name : robot_split)
    has_split = has_split && metric_index(table, name) != table.metrics.size();
  if (!has_split) return;
  md << "## The robot's searches: chosen and incidental\n\n";
  md << "| Communication | Robot searches | of them chosen | Robot duplicates | of them chosen "
        "|\n|---|---|---|---|---|\n";
  for (robot::Condition c : present) {
    md << "| " << display_name(c) << " |";
    for (const char* name : robot_split)
      md << " " << fixed(summarize(column(table, c, metric_index(table, name))).mean, 2) << " |";
    md << "\n";
  }
  md << "\nMeans per trial. Chosen: the desk was the robot's object-exploration target; the "
        "rest are incidental.\n\n";
}

}  // namespace

std::string summary_to_json(const TrialTable& table,
                            const std::vector<robot::Condition>& conditions) {
  const std::vector<robot::Condition> present = present_conditions(table, conditions);
  Json j;
  Json conds = Json::object();
  for (robot::Condition c : present) {
    Json metrics = Json::object();
    for (std::size_t m = 0; m < table.metrics.size(); ++m) {
      const SampleSummary s = summarize(column(table, c, m));
      Json entry;
      entry["mean"] = s.mean;  // NaN (no value) is written as null
      entry["sd"] = s.sd;
      entry["ci95"] = Json::array({s.ci95_low, s.ci95_high});
      entry["n"] = s.n;
      metrics[table.metrics[m]] = entry;
    }
    conds[to_string(c)] = metrics;
  }
  j["conditions"] = conds;

  Json tests;
  tests["reference"] = kReference;
  tests["t"] = "mean(none) - mean(condition) over its standard error: positive when lower";
  tests["p_one_sided"] = "P(T >= |t|), as the thesis's Tables 5.2-5.4";
  tests["marks"] = {{"**", "p_one_sided < 0.05"}, {"*", "p_one_sided < 0.10"}, {"ns", "otherwise"}};
  const bool has_reference =
      std::find(present.begin(), present.end(), robot::Condition::kNone) != present.end();
  const std::pair<const char*, TestKind> kinds[] = {{"unpaired", TestKind::kUnpaired},
                                                    {"welch", TestKind::kWelch},
                                                    {"paired", TestKind::kPaired}};
  for (const auto& [key, kind] : kinds) {
    Json per_condition = Json::object();
    if (has_reference) {
      for (robot::Condition c : present) {
        if (c == robot::Condition::kNone) continue;
        Json metrics = Json::object();
        for (std::size_t m = 0; m < table.metrics.size(); ++m) {
          const auto r = run_test(table, c, m, kind);
          if (r) metrics[table.metrics[m]] = test_json(*r);
        }
        per_condition[to_string(c)] = metrics;
      }
    }
    tests[key] = per_condition;
  }
  j["tests"] = tests;

  Json changes = Json::object();
  if (has_reference) {
    for (robot::Condition c : present) {
      if (c == robot::Condition::kNone) continue;
      Json metrics = Json::object();
      for (std::size_t m = 0; m < table.metrics.size(); ++m) {
        const auto ch = paired_change(table, c, m);
        if (!ch) continue;
        Json e;
        e["n"] = ch->n;
        e["mean_difference"] = ch->mean_difference;
        e["ci95"] = Json::array({ch->ci95_low, ch->ci95_high});
        e["relative_percent"] = ch->relative(ch->mean_difference);
        e["relative_ci95_percent"] =
            Json::array({ch->relative(ch->ci95_low), ch->relative(ch->ci95_high)});
        for (std::size_t k = 0; k < std::size(kThesisMetrics); ++k) {
          if (table.metrics[m] == kThesisMetrics[k].name) {
            e["thesis_relative_percent"] = thesis_change_percent(c, k);
          }
        }
        metrics[table.metrics[m]] = e;
      }
      changes[to_string(c)] = metrics;
    }
  }
  j["change_vs_none"] = {
      {"definition",
       "condition - none over the trials both ran (paired by trial): mean, Student-t 95 % "
       "interval, and both in percent of none's mean"},
      {"conditions", changes}};
  return j.dump(2) + "\n";
}

std::string summary_to_markdown(const TrialTable& table,
                                const std::vector<robot::Condition>& conditions,
                                const std::string& scene_name) {
  const std::vector<robot::Condition> present = present_conditions(table, conditions);
  std::size_t n = 0;
  for (robot::Condition c : present) {
    std::size_t rows = 0;
    for (const TrialRow& r : table.rows) rows += r.condition == c ? 1 : 0;
    n = std::max(n, rows);
  }
  std::ostringstream md;
  md << "# Experiment on `" << scene_name << "`: " << n << " trials per condition\n\n";
  md << "Each trial has its own seed, the same in every condition (paired design). Cells: mean "
        "(standard deviation) [95 % interval of the mean].\n\n";

  // Table 5.1 layout, the thesis's values beside.
  md << "## Summary (thesis Table 5.1 layout)\n\n";
  md << "| Communication |";
  for (const ThesisMetric& tm : kThesisMetrics) md << " " << tm.column << " | thesis |";
  md << " Completed |\n|---|";
  for (std::size_t i = 0; i < std::size(kThesisMetrics); ++i) md << "---|---|";
  md << "---|\n";
  const std::size_t completed = metric_index(table, "completed");
  for (robot::Condition c : present) {
    md << "| " << display_name(c) << " |";
    for (std::size_t k = 0; k < std::size(kThesisMetrics); ++k) {
      const std::size_t m = metric_index(table, kThesisMetrics[k].name);
      if (m == table.metrics.size()) {
        md << " n/a |";
      } else {
        const SampleSummary s = summarize(column(table, c, m));
        md << " " << fixed(s.mean, 2) << " (" << fixed(s.sd, 2) << ") [" << fixed(s.ci95_low, 2)
           << ", " << fixed(s.ci95_high, 2) << "] |";
      }
      std::string thesis = "-";
      for (const ThesisRow& row : kThesisTable51) {
        if (row.condition == c) thesis = fixed(row.values[k], 2);
      }
      md << " " << thesis << " |";
    }
    if (completed == table.metrics.size()) {
      md << " n/a |\n";
    } else {
      const std::vector<double> v = column(table, c, completed);
      double sum = 0.0;
      for (double x : v) sum += x;
      md << " " << fixed(sum, 0) << "/" << v.size() << " |\n";
    }
  }
  md << "\nThesis: 21 participants in VR, one search task per condition each (thesis 5.4).\n\n";
  change_table(md, table, present);

  robot_split_table(md, table, present);

  // Tables 5.2-5.4 layout, then the paired tests.
  const bool has_reference =
      std::find(present.begin(), present.end(), robot::Condition::kNone) != present.end();
  const std::pair<const char*, TestKind> sections[] = {
      {"Unpaired t-tests against None (thesis Tables 5.2-5.4 layout; pooled variance)",
       TestKind::kUnpaired},
      {"Paired t-tests against None (same trial seeds; df = n - 1)", TestKind::kPaired}};
  for (const auto& [heading, kind] : sections) {
    md << "## " << heading << "\n\n";
    if (!has_reference || n < 2) {
      md << "Needs the `none` condition and at least two trials.\n\n";
      continue;
    }
    for (const ThesisMetric& tm : kThesisMetrics) {
      const std::size_t m = metric_index(table, tm.name);
      if (m == table.metrics.size()) continue;
      md << "### " << tm.title << " (`" << tm.name << "`)\n\n";
      md << "| Conditions | Degrees of freedom | t-value | p-value | |\n|---|---|---|---|---|\n";
      for (robot::Condition c : present) {
        if (c == robot::Condition::kNone) continue;
        const auto r = run_test(table, c, m, kind);
        if (!r) continue;
        md << "| " << display_name(c) << " | " << fixed(r->df, 0) << " | " << fixed(r->t, 5)
           << " | " << p_text(r->p_one_sided) << " | " << significance_mark(r->p_one_sided)
           << " |\n";
      }
      md << "\n";
    }
  }
  md << "t = (mean of None - mean of the condition) / standard error: positive when the "
        "condition lowers the metric. p is one-sided, P(T >= |t|), as in the thesis's tables. "
        "Marks: ** p < 0.05, * p < 0.10, ns otherwise. The thesis marks p = 0.0876 with * and "
        "calls it insignificant at .05, and every ** it prints is below 0.01, so whether ** means "
        "p < 0.05 or p < 0.01 is ambiguous; coseek uses p < 0.05. Welch's tests are in "
        "summary.json.\n\n";

  // Every scalar metric.
  md << "## All metrics (mean (sd))\n\n| Metric |";
  for (robot::Condition c : present) md << " " << display_name(c) << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < present.size(); ++i) md << "---|";
  md << "\n";
  for (std::size_t m = 0; m < table.metrics.size(); ++m) {
    md << "| `" << table.metrics[m] << "` |";
    for (robot::Condition c : present) {
      const SampleSummary s = summarize(column(table, c, m));
      md << " " << fixed(s.mean, 3) << " (" << fixed(s.sd, 3) << ") |";
    }
    md << "\n";
  }
  md << "\n## Box plots (thesis Figures 5.2-5.4)\n\n";
  for (const ThesisMetric& tm : kThesisMetrics) {
    md << "![" << tm.title << "](box_" << tm.name << ".png)\n";
  }
  return md.str();
}

}  // namespace coseek::sim
