#pragma once
// Pieces of `coseek bench mapping`, each measured in its own file (see README "Benchmarks").

#include <nlohmann/json.hpp>

#include "coseek/sim/scene.hpp"

namespace coseek::app {

// {"laser_scan_ms": ..., "frontier_update": {"incremental_ms", "full_ms"}} (medians), measured on
// the given scene (occupancy grid and frontiers).
[[nodiscard]] nlohmann::json bench_grid_section(const sim::Scene& scene, int repetitions);

}  // namespace coseek::app
