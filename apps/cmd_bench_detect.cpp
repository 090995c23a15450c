// coseek bench detect: desks, frontiers and targets over full simulated tours against the scenes'
// ground truth (docs/detect_bench.md). Writes detection.json and detection.md; the JSON also goes
// to stdout.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/core/stopwatch.hpp"
#include "coseek/datasets/detection_eval.hpp"
#include "coseek/datasets/map_sequence.hpp"
#include "coseek/datasets/sequence_detection.hpp"
#include "coseek/mapping/cell_state.hpp"
#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/recorder.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/scene_generator.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace {
using coseek::app::format_fixed;
namespace fs = std::filesystem;
namespace sim = coseek::sim;
namespace datasets = coseek::datasets;
namespace mapping = coseek::mapping;
namespace geometry = coseek::geometry;
namespace perception = coseek::perception;
using coseek::Error;
using coseek::thread_cpu_ms;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string scenes = "office,lab,open_plan,generated:10";
  std::string out;
  std::uint64_t seed = 1;
  std::size_t frame_stride = 1;
  std::size_t max_frames = 0;
  int depth_stride = 1;
  double rgbd_hz = 2.0;
  double laser_hz = 10.0;
  int generated_desks = 12;
  int generated_rooms = 1;
  int jobs = 1;
  double frontier_tolerance_m = 0.05;
  double target_match_m = 0.1;
};

struct SceneSpec {
  std::string label;
  std::string path;  // shipped name or file; empty for generated
  std::uint64_t generator_seed = 0;
};

// "office,lab,generated:3" -> specs; throws for an empty or malformed entry.
std::vector<SceneSpec> parse_scenes(const std::string& list) {
  std::vector<SceneSpec> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string item = list.substr(start, comma - start);
    start = comma + 1;
    if (item.empty()) throw Error("--scenes: empty entry in '" + list + "'");
    if (item.rfind("generated:", 0) == 0) {
      const std::string n_text = item.substr(10);
      std::size_t used = 0;
      long n = 0;
      try {
        n = std::stol(n_text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != n_text.size() || n < 1 || n > 10000)
        throw Error("--scenes: '" + item + "': expected generated:N with N a positive count");
      for (long s = 1; s <= n; ++s)
        out.push_back({"generated_s" + std::to_string(s), "", static_cast<std::uint64_t>(s)});
    } else {
      out.push_back({item, item, 0});
    }
    if (comma == list.size()) break;
  }
  return out;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct SceneJob {
  SceneSpec spec;
  sim::Scene scene;
  sim::TourPlan plan;
  std::vector<double> frame_times_s;  // frames used (after striding)
  std::vector<double> scan_times_s;
};

struct SceneResult {
  std::string name;
  std::size_t frames = 0, scans = 0, viewpoints = 0, unviewable = 0;
  datasets::DeskEvaluation desks;
  std::size_t id_switches = 0, merges = 0;
  std::vector<datasets::DeskIdSwitch> switch_events;
  std::vector<bool> merged_later;
  std::size_t id_switches_not_merged = 0;
  std::vector<double> desk_update_ms, desk_update_cpu_ms, frame_ms, frame_cpu_ms;
  datasets::FrontierEvaluation frontiers;  // summed over the frames
  std::size_t targets_truth = 0, targets_found = 0, targets_on_right_desk = 0, objects_detected = 0,
              objects_matched = 0;
  double wall_s = 0.0;
};

SceneJob prepare(const SceneSpec& spec, const Args& a) {
  SceneJob job;
  job.spec = spec;
  if (spec.path.empty()) {
    sim::GeneratorOptions g;
    g.seed = spec.generator_seed;
    g.desks = a.generated_desks;
    g.rooms = a.generated_rooms;
    job.scene = sim::generate_scene(g);
  } else {
    job.scene = sim::load_scene(sim::resolve_scene(spec.path));
  }
  job.plan = sim::plan_tour(job.scene, {});
  const sim::Trajectory& tr = job.plan.trajectory;
  if (tr.empty()) throw Error("scene " + spec.label + ": the tour is empty");
  // As coseek record: frames at k / rgbd_hz, scans at k / laser_hz up to the last frame.
  std::size_t count = static_cast<std::size_t>(std::floor(tr.duration_s() * a.rgbd_hz + 1e-9)) + 1;
  std::vector<double> all;
  for (std::size_t k = 0; k < count; ++k)
    all.push_back(tr.start_s() + static_cast<double>(k) / a.rgbd_hz);
  for (std::size_t k = 0; k < all.size(); k += a.frame_stride) {
    if (a.max_frames > 0 && job.frame_times_s.size() >= a.max_frames) break;
    job.frame_times_s.push_back(all[k]);
  }
  if (a.laser_hz > 0) {
    const double last = job.frame_times_s.back();
    for (std::size_t k = 0;; ++k) {
      const double t = tr.start_s() + static_cast<double>(k) / a.laser_hz;
      if (t > last + 1e-9) break;
      job.scan_times_s.push_back(t);
    }
  }
  return job;
}

SceneResult run_scene(const SceneJob& job, const Args& a, const std::function<void()>& tick) {
  const auto wall0 = Clock::now();
  SceneResult r;
  r.name = job.scene.name;
  r.viewpoints = job.plan.viewpoints.size();
  r.unviewable = job.plan.unviewable_desks.size();
  const std::vector<sim::Target> targets = sim::place_targets(job.scene, a.seed);
  const datasets::SceneTruth truth = sim::make_scene_truth(job.scene, targets);
  const sim::ScenePrimitives primitives = sim::build_primitives(job.scene, targets);
  const sim::Renderer renderer(primitives);  // depth and laser noise on
  coseek::Rng camera_rng(coseek::derive_seed(a.seed, "camera"));
  coseek::Rng laser_rng(coseek::derive_seed(a.seed, "laser"));
  const sim::HeadOptions head;
  const sim::Trajectory& tr = job.plan.trajectory;

  datasets::SequenceDetectionOptions options;
  options.map.depth_stride = a.depth_stride;
  datasets::SequenceDetection detection(options);
  datasets::set_bounds_from_truth(detection.pipeline(), truth);
  datasets::DeskIdSwitchCounter switches(truth);

  // Reference frontiers: the known area of a noise-free laser run over the same scans, in
  // lockstep with the pipeline; known cells inside an obstacle of the scene (at the laser's
  // height) count as occupied. Compared with the pipeline's frontiers after every frame.
  sim::LaserOptions clean_laser;
  clean_laser.noise = false;
  const sim::Renderer clean(primitives, {}, clean_laser);
  coseek::Rng unused(0);
  mapping::OccupancyGridOptions grid_options;
  grid_options.resolution_m = options.map.grid_resolution_m;
  grid_options.grow_margin_m = options.map.grow_margin_m;
  mapping::OccupancyGrid reference(detection.pipeline().occupancy().grid(), grid_options);
  mapping::FrontierOptions frontier_options;
  frontier_options.min_length_m = options.map.frontier_min_length_m;
  mapping::FrontierMap reference_frontiers(frontier_options);
  geometry::Grid2 blocked_grid;
  std::vector<std::uint8_t> blocked, states;
  const auto evaluate_frontiers_now = [&] {
    const geometry::Grid2& rg = reference.grid();
    if (!(rg == blocked_grid)) {
      blocked = sim::rasterize_obstacles(primitives, rg, clean_laser.height_m - 0.02,
                                         clean_laser.height_m + 0.02, 0.0);
      blocked_grid = rg;
    }
    states = reference.states();
    for (std::size_t i = 0; i < rg.size(); ++i)
      if (blocked[i] && states[i] != static_cast<std::uint8_t>(mapping::CellState::kUnknown))
        states[i] = static_cast<std::uint8_t>(mapping::CellState::kOccupied);
    reference_frontiers.recompute(rg, states);
    const perception::MapPipeline& p = detection.pipeline();
    const datasets::FrontierEvaluation ev =
        datasets::evaluate_frontiers(p.occupancy().grid(), p.frontiers().frontiers(), rg,
                                     reference_frontiers.frontiers(), a.frontier_tolerance_m);
    r.frontiers.detected_cells += ev.detected_cells;
    r.frontiers.reference_cells += ev.reference_cells;
    r.frontiers.detected_near_reference += ev.detected_near_reference;
    r.frontiers.reference_near_detected += ev.reference_near_detected;
  };
  const auto scan_at = [&](double ts) {
    const geometry::Pose2 base = tr.at(ts).base;
    detection.integrate_scan(renderer.scan(base, ts, laser_rng));
    reference.integrate(clean.scan(base, ts, unused));
  };

  std::size_t next_scan = 0;
  for (double t : job.frame_times_s) {
    while (next_scan < job.scan_times_s.size() && job.scan_times_s[next_scan] <= t + 1e-9)
      scan_at(job.scan_times_s[next_scan++]);
    const sim::TrajectorySample s = tr.at(t);
    const Eigen::Isometry3d world_T_camera = sim::camera_pose(s.base, s.pan_rad, s.tilt_rad, head);
    coseek::perception::RgbdFrame frame = renderer.render_rgbd(world_T_camera, t, camera_rng);
    frame.timestamp_s = t;
    frame.world_T_camera = world_T_camera;
    const double cpu0 = thread_cpu_ms();
    detection.integrate_frame(frame);
    r.frame_cpu_ms.push_back(thread_cpu_ms() - cpu0);
    switches.observe(detection.tracker());
    evaluate_frontiers_now();
    if (tick) tick();
  }
  while (next_scan < job.scan_times_s.size()) scan_at(job.scan_times_s[next_scan++]);
  detection.finish();
  const perception::MapPipeline& pipeline = detection.pipeline();
  r.frames = pipeline.stats().frames;
  r.scans = pipeline.stats().scans;
  r.desks = datasets::evaluate_desks(detection.desks(), truth);
  r.id_switches = switches.switches();
  r.switch_events = switches.events();
  for (const datasets::DeskIdSwitch& e : r.switch_events)
    r.merged_later.push_back(switches.merged_later(e));
  r.id_switches_not_merged = switches.switches_not_merged_later();
  r.merges = switches.merges();
  for (const datasets::TimelineEntry& e : detection.timeline()) {
    r.desk_update_ms.push_back(e.desk_update_ms);
    r.desk_update_cpu_ms.push_back(e.desk_update_cpu_ms);
    r.frame_ms.push_back(e.frame_ms);
  }

  // Targets: a truth target is found when a merged object lies within target_match_m of it.
  const auto& objects = detection.objects().objects();
  r.targets_truth = truth.objects.size();
  r.objects_detected = objects.size();
  std::vector<bool> object_used(objects.size(), false);
  for (const datasets::ObjectTruth& t : truth.objects) {
    std::size_t best = objects.size();
    double best_d = a.target_match_m;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const double d = (objects[i].position_world - t.position).norm();
      if (!object_used[i] && d <= best_d) {
        best = i;
        best_d = d;
      }
    }
    if (best == objects.size()) continue;
    object_used[best] = true;
    ++r.targets_found;
    // The object's desk is a detected desk; right when that desk is matched to the true one.
    const int detected_desk = detection.object_desks()[best];
    for (const datasets::DeskMatch& m : r.desks.matches)
      if (m.truth_id == t.desk_id && m.detected_id == detected_desk && detected_desk != 0)
        ++r.targets_on_right_desk;
  }
  r.objects_matched = r.targets_found;
  r.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  return r;
}

double ratio(std::size_t num, std::size_t den) {
  return den == 0 ? 1.0 : static_cast<double>(num) / static_cast<double>(den);
}

nlohmann::ordered_json scene_json(const SceneResult& r) {
  nlohmann::ordered_json j;
  j["frames"] = r.frames;
  j["scans"] = r.scans;
  j["truth_desks"] = r.desks.truth_desks;
  j["detected_desks"] = r.desks.detected_desks;
  j["matched_desks"] = r.desks.matches.size();
  j["unviewable_desks"] = r.unviewable;
  j["desk_precision"] = r.desks.precision();
  j["desk_recall"] = r.desks.recall();
  j["mean_iou"] = r.desks.mean_iou();
  j["centroid_error_m"] = r.desks.mean_centroid_error_m();
  j["height_error_m"] = r.desks.mean_height_error_m();
  j["id_switches"] = r.id_switches;
  j["desk_merges"] = r.merges;
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < r.switch_events.size(); ++i) {
    const datasets::DeskIdSwitch& e = r.switch_events[i];
    events.push_back({{"frame", e.update + 1},
                      {"truth_id", e.truth_id},
                      {"from", e.from_id},
                      {"to", e.to_id},
                      {"merged_later", static_cast<bool>(r.merged_later[i])}});
  }
  j["id_switches_not_merged_later"] = r.id_switches_not_merged;
  j["id_switch_events"] = events;
  j["desk_update_ms"] = median_of(r.desk_update_ms);
  j["desk_update_cpu_ms"] = median_of(r.desk_update_cpu_ms);
  j["desk_update_max_ms"] = r.desk_update_ms.empty() ? 0.0
                                                     : *std::max_element(r.desk_update_ms.begin(),
                                                                         r.desk_update_ms.end());
  j["frame_ms"] = median_of(r.frame_ms);
  j["frame_cpu_ms"] = median_of(r.frame_cpu_ms);
  j["frontier_precision"] = r.frontiers.precision();
  j["frontier_recall"] = r.frontiers.recall();
  j["frontier_cells"] = r.frontiers.detected_cells;
  j["reference_frontier_cells"] = r.frontiers.reference_cells;
  j["targets"] = r.targets_truth;
  j["targets_found"] = r.targets_found;
  j["targets_on_right_desk"] = r.targets_on_right_desk;
  j["objects_detected"] = r.objects_detected;
  nlohmann::ordered_json m = nlohmann::ordered_json::array();
  for (const datasets::DeskMatch& x : r.desks.matches)
    m.push_back({{"truth_id", x.truth_id},
                 {"detected_id", x.detected_id},
                 {"iou", x.iou},
                 {"centroid_error_m", x.centroid_error_m},
                 {"height_error_m", x.height_error_m}});
  j["matches"] = m;
  j["wall_s"] = r.wall_s;
  return j;
}

nlohmann::ordered_json overall_json(const std::vector<SceneResult>& results) {
  std::size_t truth = 0, detected = 0, matched = 0, switches = 0, merges = 0, not_merged = 0;
  std::size_t f_det = 0, f_ref = 0, f_det_ok = 0, f_ref_ok = 0, t_truth = 0, t_found = 0,
              t_right = 0, objects = 0;
  double iou = 0.0, centroid = 0.0, height = 0.0;
  std::vector<double> update_ms, update_cpu_ms, frame_ms, frame_cpu_ms;
  for (const SceneResult& r : results) {
    truth += r.desks.truth_desks;
    detected += r.desks.detected_desks;
    matched += r.desks.matches.size();
    for (const datasets::DeskMatch& m : r.desks.matches) {
      iou += m.iou;
      centroid += m.centroid_error_m;
      height += m.height_error_m;
    }
    switches += r.id_switches;
    not_merged += r.id_switches_not_merged;
    merges += r.merges;
    f_det += r.frontiers.detected_cells;
    f_ref += r.frontiers.reference_cells;
    f_det_ok += r.frontiers.detected_near_reference;
    f_ref_ok += r.frontiers.reference_near_detected;
    t_truth += r.targets_truth;
    t_found += r.targets_found;
    t_right += r.targets_on_right_desk;
    objects += r.objects_detected;
    update_ms.insert(update_ms.end(), r.desk_update_ms.begin(), r.desk_update_ms.end());
    update_cpu_ms.insert(update_cpu_ms.end(), r.desk_update_cpu_ms.begin(),
                         r.desk_update_cpu_ms.end());
    frame_ms.insert(frame_ms.end(), r.frame_ms.begin(), r.frame_ms.end());
    frame_cpu_ms.insert(frame_cpu_ms.end(), r.frame_cpu_ms.begin(), r.frame_cpu_ms.end());
  }
  const double n = matched > 0 ? static_cast<double>(matched) : 1.0;
  nlohmann::ordered_json j;
  j["scenes"] = results.size();
  j["truth_desks"] = truth;
  j["detected_desks"] = detected;
  j["matched_desks"] = matched;
  j["desk_precision"] = ratio(matched, detected);
  j["desk_recall"] = ratio(matched, truth);
  j["mean_iou"] = matched > 0 ? iou / n : 0.0;
  j["centroid_error_m"] = matched > 0 ? centroid / n : 0.0;
  j["height_error_m"] = matched > 0 ? height / n : 0.0;
  j["id_switches"] = switches;
  j["id_switches_not_merged_later"] = not_merged;
  j["desk_merges"] = merges;
  j["desk_update_ms"] = median_of(update_ms);
  j["desk_update_cpu_ms"] = median_of(update_cpu_ms);
  j["frame_ms"] = median_of(frame_ms);
  j["frame_cpu_ms"] = median_of(frame_cpu_ms);
  j["frontier_precision"] = ratio(f_det_ok, f_det);
  j["frontier_recall"] = ratio(f_ref_ok, f_ref);
  j["targets"] = t_truth;
  j["targets_found"] = t_found;
  j["targets_on_right_desk"] = t_right;
  j["objects_detected"] = objects;
  return j;
}

std::string markdown(const std::vector<std::string>& names,
                     const std::vector<nlohmann::ordered_json>& rows) {
  std::string s =
      "| scene | frames | desks (truth / detected / matched) | desk P | desk R | mean IoU | "
      "centroid err (m) | height err (m) | id switches | desk update ms (median wall / CPU) | "
      "frontier P | "
      "frontier R | targets found |\n"
      "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
      "|\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& j = rows[i];
    const bool overall = names[i] == "overall";
    s += "| " + (overall ? std::string("**overall**") : names[i]) + " | " +
         (overall ? std::string("") : std::to_string(j["frames"].get<std::size_t>())) + " | " +
         std::to_string(j["truth_desks"].get<std::size_t>()) + " / " +
         std::to_string(j["detected_desks"].get<std::size_t>()) + " / " +
         std::to_string(j["matched_desks"].get<std::size_t>()) + " | " +
         format_fixed(j["desk_precision"], 3) + " | " + format_fixed(j["desk_recall"], 3) + " | " +
         format_fixed(j["mean_iou"], 3) + " | " + format_fixed(j["centroid_error_m"], 3) + " | " +
         format_fixed(j["height_error_m"], 3) + " | " +
         std::to_string(j["id_switches"].get<std::size_t>()) + " | " +
         format_fixed(j["desk_update_ms"], 2) + " / " + format_fixed(j["desk_update_cpu_ms"], 2) +
         " | " + format_fixed(j["frontier_precision"], 3) + " | " +
         format_fixed(j["frontier_recall"], 3) + " | " +
         std::to_string(j["targets_found"].get<std::size_t>()) + " / " +
         std::to_string(j["targets"].get<std::size_t>()) + " |\n";
  }
  return s;
}

int run(const Args& a) {
  const std::vector<SceneSpec> specs = parse_scenes(a.scenes);
  std::vector<SceneJob> jobs;
  std::size_t total_frames = 0;
  for (const SceneSpec& s : specs) {
    jobs.push_back(prepare(s, a));
    total_frames += jobs.back().frame_times_s.size();
  }
  coseek::app::info("bench detect: " + std::to_string(jobs.size()) + " scenes, " +
                    std::to_string(total_frames) + " frames, " + std::to_string(a.jobs) +
                    " job(s)");
  std::vector<SceneResult> results(jobs.size());
  coseek::app::Progress bar("detect", total_frames);
  std::mutex bar_mutex;
  std::atomic<std::size_t> done{0};
  const auto tick = [&] {
    const std::size_t d = ++done;
    const std::lock_guard<std::mutex> lock(bar_mutex);
    bar.update(d);
  };
  const auto wall0 = Clock::now();
  tbb::task_arena arena(std::max(1, a.jobs));
  arena.execute([&] {
    // One scene per task; each scene's result depends only on its inputs.
    tbb::parallel_for(std::size_t{0}, jobs.size(), std::size_t{1},
                      [&](std::size_t i) { results[i] = run_scene(jobs[i], a, tick); });
  });
  bar.finish();
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();

  nlohmann::ordered_json out;
  out["format"] = "coseek detection benchmark 1";
  out["options"] = {{"scenes", a.scenes},
                    {"seed", a.seed},
                    {"frame_stride", a.frame_stride},
                    {"max_frames", a.max_frames},
                    {"depth_stride", a.depth_stride},
                    {"rgbd_hz", a.rgbd_hz},
                    {"laser_hz", a.laser_hz},
                    {"desk_min_iou", 0.5},
                    {"frontier_tolerance_m", a.frontier_tolerance_m},
                    {"target_match_m", a.target_match_m},
                    {"jobs", a.jobs}};
  out["scenes"] = nlohmann::ordered_json::object();
  std::vector<std::string> names;
  std::vector<nlohmann::ordered_json> rows;
  for (const SceneResult& r : results) {
    std::string key = r.name;
    for (int k = 2; out["scenes"].contains(key); ++k) key = r.name + "#" + std::to_string(k);
    out["scenes"][key] = scene_json(r);
    names.push_back(key);
    rows.push_back(out["scenes"][key]);
  }
  out["overall"] = overall_json(results);
  names.push_back("overall");
  rows.push_back(out["overall"]);
  out["wall_s"] = wall_s;
  const std::string json = out.dump(2) + "\n";

  coseek::StagedDirectory dir(a.out);
  coseek::write_bytes_atomically(dir.staging_path() / "detection.json", json);
  coseek::write_bytes_atomically(
      dir.staging_path() / "detection.md",
      "# Detection benchmark\n\nScenes `" + a.scenes + "`, seed " + std::to_string(a.seed) +
          ", frame stride " + std::to_string(a.frame_stride) + ", depth stride " +
          std::to_string(a.depth_stride) + "; desks matched at IoU >= 0.5, frontier cells within " +
          format_fixed(a.frontier_tolerance_m, 2) + " m; wall " + format_fixed(wall_s, 1) +
          " s with " + std::to_string(a.jobs) + " job(s).\n\n" + markdown(names, rows));
  dir.commit();
  std::cout << json;
  coseek::app::info("wrote detection.json and detection.md in " + a.out + " (" +
                    format_fixed(wall_s, 1) + " s)");
  return 0;
}

const coseek::app::CommandRegistration kBenchDetect{
    "bench detect",
    "Desk, frontier and target detection over full simulated tours against the scene ground "
    "truth (detection.json, detection.md)",
    [](CLI::App& sub) -> coseek::app::RunFn {
      auto a = std::make_shared<Args>();
      sub.add_option("--scenes", a->scenes,
                     "comma-separated shipped names, scene files or generated:N (seeds 1..N); "
                     "default office,lab,open_plan,generated:10");
      sub.add_option("--out,-o", a->out, "output directory (detection.json, detection.md)")
          ->required();
      sub.add_option("--seed", a->seed, "targets and sensor noise seed (default 1)");
      sub.add_option("--frame-stride", a->frame_stride,
                     "use every K-th RGB-D frame of the tour (default 1; all scans are used)")
          ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
      sub.add_option("--max-frames", a->max_frames, "at most N frames per scene (0 = all)");
      sub.add_option("--depth-stride", a->depth_stride,
                     "use every n-th depth pixel in u and v (default 1)")
          ->check(CLI::Range(1, 64));
      sub.add_option("--rgbd-hz", a->rgbd_hz, "RGB-D frame rate along the tour (default 2)")
          ->check(CLI::Range(0.01, 100.0));
      sub.add_option("--laser-hz", a->laser_hz, "laser scan rate (default 10)")
          ->check(CLI::Range(0.0, 100.0));
      sub.add_option("--generated-desks", a->generated_desks,
                     "desks per generated scene (default 12)")
          ->check(CLI::Range(1, 200));
      sub.add_option("--generated-rooms", a->generated_rooms,
                     "rooms per generated scene (default 1)")
          ->check(CLI::Range(1, 20));
      sub.add_option("--frontier-tolerance", a->frontier_tolerance_m,
                     "a frontier cell matches within this distance, m (default 0.05: one cell)")
          ->check(CLI::NonNegativeNumber);
      sub.add_option("--jobs,-j", a->jobs,
                     "scenes processed in parallel (default 1; results other than timings are "
                     "the same for any count)")
          ->check(CLI::Range(1, 256));
      return [a] { return run(*a); };
    }};

}  // namespace
