// `coseek bench fmm`: Fast Marching solve times on the benchmark grids and the incremental update
// against a fresh solve (docs/fmm.md). --dump DIR also writes the grids and coseek's times as .npy
// for bench/fmm_vs_skfmm.py.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/npy.hpp"
#include "coseek/core/stopwatch.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "fmm_grids.hpp"

namespace {
namespace g = coseek::geometry;
namespace fs = std::filesystem;

double now_ms() {
  using namespace std::chrono;
  return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct BenchArgs {
  int repetitions = 5;
  int size = 1000;
  std::string dump;
};

int run(const BenchArgs& a) {
  if (a.repetitions < 1) throw coseek::Error("bench fmm: --repetitions must be >= 1");
  if (!a.dump.empty() && !fs::is_directory(a.dump)) {
    throw coseek::Error(a.dump + ": --dump directory does not exist");
  }
  nlohmann::json out;
  nlohmann::json dump_info;
  for (const std::string& name : g::fmm_benchmark_grid_names()) {
    const g::FmmBenchmarkGrid b = g::fmm_benchmark_grid(name, a.size);
    const g::SpeedMap speeds(b.grid, b.occupancy);
    const g::FieldSources src{{b.grid.center_of(b.source)}, {}};
    std::vector<double> ms, cpu;
    std::size_t reachable = 0;
    for (int r = 0; r < a.repetitions; ++r) {
      const double t0 = now_ms(), c0 = coseek::thread_cpu_ms();
      const g::TravelTimeField f(speeds, src);
      cpu.push_back(coseek::thread_cpu_ms() - c0);
      ms.push_back(now_ms() - t0);
      reachable = f.reachable_cells();
      if (r == 0 && !a.dump.empty()) {
        std::vector<std::uint8_t> blocked(b.grid.size());
        for (std::size_t i = 0; i < blocked.size(); ++i) {
          blocked[i] = speeds.speed_mps(i) > 0.0 ? 0 : 1;
        }
        const fs::path dir(a.dump);
        coseek::write_file_atomically(
            dir / (name + "_blocked.npy"),
            [&](std::ostream& o) { coseek::write_npy(o, blocked, b.grid.height, b.grid.width); },
            true);
        coseek::write_file_atomically(
            dir / (name + "_coseek.npy"),
            [&](std::ostream& o) { coseek::write_npy(o, f.times(), b.grid.height, b.grid.width); },
            true);
        dump_info[name] = {{"source_row", b.source.y},
                           {"source_col", b.source.x},
                           {"resolution_m", b.grid.resolution},
                           {"speed_mps", 1.0}};
      }
    }
    out["grids"][name] = {
        {"solve_ms", median(ms)}, {"solve_cpu_ms", median(cpu)}, {"reachable_cells", reachable}};
    coseek::app::detail("fmm " + name + ": " + std::to_string(median(ms)) + " ms");
  }
  // Incremental: reveal a 2 m x 2 m patch at the frontier of an 800 x 800 map.
  {
    const g::FmmIncrementalScenario s = g::fmm_incremental_scenario(800);
    const g::SpeedMap before(s.grid, s.occupancy);
    const g::FieldSources src{{s.grid.center_of(s.source)}, {}};
    const g::TravelTimeField base(before, src);
    std::vector<double> update_ms, fresh_ms, update_cpu, fresh_cpu;
    double max_err = 0.0;
    std::size_t changed_cells = 0;
    for (int r = 0; r < a.repetitions; ++r) {
      g::SpeedMap speeds = before;  // copies outside the timed part
      g::TravelTimeField field = base;
      const double t0 = now_ms(), c0 = coseek::thread_cpu_ms();
      const std::vector<std::size_t> changed = speeds.apply(s.reveal);
      field.update(speeds, changed);
      update_cpu.push_back(coseek::thread_cpu_ms() - c0);
      update_ms.push_back(now_ms() - t0);
      changed_cells = changed.size();
      const double t1 = now_ms(), c1 = coseek::thread_cpu_ms();
      const g::TravelTimeField fresh(speeds, src);
      fresh_cpu.push_back(coseek::thread_cpu_ms() - c1);
      fresh_ms.push_back(now_ms() - t1);
      const std::vector<double> ti = field.times(), tf = fresh.times();
      for (std::size_t i = 0; i < ti.size(); ++i) {
        if (std::isfinite(ti[i]) != std::isfinite(tf[i])) {
          max_err = g::kInfiniteTime;
        } else if (std::isfinite(ti[i])) {
          max_err = std::max(max_err, std::abs(ti[i] - tf[i]));
        }
      }
    }
    const double u = median(update_ms), f = median(fresh_ms);
    out["incremental"] = {{"update_ms", u},
                          {"fresh_ms", f},
                          {"speedup", f / u},
                          {"update_cpu_ms", median(update_cpu)},
                          {"fresh_cpu_ms", median(fresh_cpu)},
                          {"speedup_cpu", median(fresh_cpu) / median(update_cpu)},
                          {"max_abs_error_s", max_err},
                          {"changed_cells", changed_cells},
                          {"grid_cells", s.grid.size()}};
  }
  out["repetitions"] = a.repetitions;
  if (!a.dump.empty()) {
    coseek::write_file_atomically(fs::path(a.dump) / "grids.json",
                                  [&](std::ostream& o) { o << dump_info.dump(2) << '\n'; });
  }
  std::cout << out.dump(2) << '\n';
  return 0;
}

const coseek::app::CommandRegistration kBenchFmm{
    "bench fmm", "Fast Marching solve and incremental update times (JSON, medians)",
    [](CLI::App& sub) -> coseek::app::RunFn {
      auto a = std::make_shared<BenchArgs>();
      sub.add_option("--repetitions", a->repetitions, "timed runs per case (median reported)")
          ->capture_default_str();
      sub.add_option("--size", a->size, "benchmark grid side in cells")->capture_default_str();
      sub.add_option("--dump", a->dump,
                     "directory for <grid>_blocked.npy, <grid>_coseek.npy and grids.json");
      return [a] { return run(*a); };
    }};

}  // namespace
