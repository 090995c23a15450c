// coseek bench sensors: time the simulated RGB-D camera and laser on a scene (JSON on stdout).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/core/stopwatch.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensor_poses.hpp"
#include "coseek/sim/sensors.hpp"

namespace {
namespace sim = coseek::sim;
namespace geometry = coseek::geometry;
using coseek::ms_since;
using coseek::thread_cpu_ms;
using Clock = std::chrono::steady_clock;

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Wall-clock median, min, max and the median thread CPU time of a series of calls.
struct Timings {
  std::vector<double> wall_ms, cpu_ms;

  template <typename F>
  void time(F&& f) {
    const double c0 = thread_cpu_ms();
    const auto t0 = Clock::now();
    f();
    wall_ms.push_back(ms_since(t0));
    cpu_ms.push_back(thread_cpu_ms() - c0);
  }
  [[nodiscard]] nlohmann::json json() const {
    return {{"median", median_of(wall_ms)},
            {"min", *std::min_element(wall_ms.begin(), wall_ms.end())},
            {"max", *std::max_element(wall_ms.begin(), wall_ms.end())},
            {"cpu_median", median_of(cpu_ms)}};
  }
};

struct Args {
  std::string scene = "office";
  int frames = 200;
  std::uint64_t seed = 1;
  int poses = 24;
};

int run(const Args& a) {
  const sim::Scene scene = sim::load_scene(sim::resolve_scene(a.scene));
  const std::vector<sim::Target> targets = sim::place_targets(scene, a.seed);
  const sim::ScenePrimitives primitives = sim::build_primitives(scene, targets);
  const auto t_build = Clock::now();
  sim::Renderer renderer(primitives);
  const double build_ms = ms_since(t_build);
  const std::vector<sim::SensorPose> poses =
      sim::sample_sensor_poses(scene, primitives, a.poses, a.seed);
  if (poses.empty()) throw coseek::Error("scene " + a.scene + ": no free floor to place sensors");
  renderer.set_person(scene.person_start.position());
  coseek::app::info("bench sensors: " + scene.name + ", " + std::to_string(poses.size()) +
                    " poses, " + std::to_string(a.frames) + " frames");

  coseek::Rng rng(coseek::derive_seed(a.seed, "bench-sensors"));
  Timings frame_ms, reused_ms, scan_ms, person_ms;
  std::size_t valid_depth = 0, pixels = 0, returns = 0, beams = 0;
  coseek::perception::RgbdFrame reused;
  // One warm-up pass (page-in, caches) that is not timed.
  for (const sim::SensorPose& p : poses) {
    const Eigen::Isometry3d pose = sim::camera_pose(p.base, p.pan_rad, p.tilt_rad);
    renderer.render_rgbd(pose, 0.0, rng, reused);
    static_cast<void>(renderer.scan(p.base, 0.0, rng));
  }
  coseek::app::Progress progress("frames", static_cast<std::size_t>(a.frames));
  for (int i = 0; i < a.frames; ++i) {
    const sim::SensorPose& p = poses[static_cast<std::size_t>(i) % poses.size()];
    const Eigen::Isometry3d pose = sim::camera_pose(p.base, p.pan_rad, p.tilt_rad);
    const double t = 0.1 * i;

    std::optional<coseek::perception::RgbdFrame> frame;
    frame_ms.time([&] { frame = renderer.render_rgbd(pose, t, rng); });
    for (float z : frame->depth_m) valid_depth += z > 0.0f;
    pixels += frame->depth_m.size();
    frame.reset();

    reused_ms.time([&] { renderer.render_rgbd(pose, t, rng, reused); });

    std::optional<coseek::mapping::LaserScan> scan_opt;
    scan_ms.time([&] { scan_opt = renderer.scan(p.base, t, rng); });
    const coseek::mapping::LaserScan& scan = *scan_opt;
    for (std::size_t b = 0; b < scan.ranges_m.size(); ++b) returns += scan.is_return(b);
    beams += scan.ranges_m.size();

    // The person walks along a line through its start.
    const Eigen::Vector2d person =
        scene.person_start.position() + Eigen::Vector2d(0.01 * (i % 100), 0.0);
    person_ms.time([&] { renderer.set_person(person); });
    progress.update(static_cast<std::size_t>(i + 1));
  }
  progress.finish();

  const coseek::perception::CameraIntrinsics& k = renderer.camera_options().intrinsics;
  nlohmann::json out;
  out["scene"] = scene.name;
  out["frames"] = a.frames;
  out["poses"] = poses.size();
  out["seed"] = a.seed;
  out["threads"] = 1;
  out["image"] = {{"width", k.width}, {"height", k.height}};
  out["depth_noise"] = renderer.camera_options().depth_noise;
  // rgbd_frame_ms: rendering into a kept frame, as a simulation loop does every tick;
  // rgbd_frame_new_buffers_ms: render_rgbd returning a fresh frame (adds allocation and
  // first-touch page faults of its 2.7 MB).
  out["rgbd_frame_ms"] = reused_ms.json();
  out["rgbd_frame_new_buffers_ms"] = frame_ms.json();
  out["laser_scan_ms"] = scan_ms.json();
  out["laser_beams"] = beams / static_cast<std::size_t>(a.frames);
  out["set_person_ms"] = person_ms.json();
  out["build_ms"] = build_ms;
  out["valid_depth_fraction"] = pixels ? static_cast<double>(valid_depth) / pixels : 0.0;
  out["laser_return_fraction"] = beams ? static_cast<double>(returns) / beams : 0.0;
  out["primitives"] = {{"boxes", primitives.boxes.size()},
                       {"spheres", primitives.spheres.size()},
                       {"cylinders", primitives.cylinders.size()}};
  std::cout << out.dump(2) << "\n";
  return 0;
}

const coseek::app::CommandRegistration kBenchSensors{
    "bench sensors",
    "Time the simulated RGB-D camera and laser over poses spread across a scene (JSON)",
    [](CLI::App& sub) -> coseek::app::RunFn {
      auto a = std::make_shared<Args>();
      sub.add_option("--scene", a->scene, "shipped scene name or scene file (default office)");
      sub.add_option("--frames", a->frames, "frames (and scans) to time (default 200)")
          ->check(CLI::Range(1, 1000000));
      sub.add_option("--seed", a->seed, "seed of the poses, targets and noise (default 1)");
      sub.add_option("--poses", a->poses, "distinct poses, cycled (default 24)")
          ->check(CLI::Range(1, 100000));
      return [a] { return run(*a); };
    }};

}  // namespace
