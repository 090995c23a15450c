// Simulated sensors on the shipped office scene: one RGB-D frame, one laser scan, moving the
// person. Poses cycle over views spread across the free floor (sim::sample_sensor_poses).
#include <benchmark/benchmark.h>

#include <cstddef>
#include <memory>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensor_poses.hpp"
#include "coseek/sim/sensors.hpp"

namespace {
namespace sim = coseek::sim;

struct Office {
  sim::Scene scene;
  sim::ScenePrimitives primitives;
  std::unique_ptr<sim::Renderer> renderer;
  std::vector<sim::SensorPose> poses;
  std::vector<Eigen::Isometry3d> camera_poses;

  Office() {
    scene = sim::load_scene(sim::resolve_scene("office"));
    primitives = sim::build_primitives(scene, sim::place_targets(scene, 1));
    renderer = std::make_unique<sim::Renderer>(primitives);
    renderer->set_person(scene.person_start.position());
    poses = sim::sample_sensor_poses(scene, primitives, 24, 1);
    for (const sim::SensorPose& p : poses) {
      camera_poses.push_back(sim::camera_pose(p.base, p.pan_rad, p.tilt_rad));
    }
  }
};

Office& office() {
  static Office o;
  return o;
}

void BM_RenderRgbd(benchmark::State& state) {
  Office& o = office();
  coseek::Rng rng(1);
  std::size_t i = 0;
  for (auto _ : state) {
    auto frame = o.renderer->render_rgbd(o.camera_poses[i++ % o.camera_poses.size()], 0.0, rng);
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
}
BENCHMARK(BM_RenderRgbd)->Unit(benchmark::kMillisecond);

void BM_RenderRgbdReusedFrame(benchmark::State& state) {
  Office& o = office();
  coseek::Rng rng(1);
  coseek::perception::RgbdFrame frame;
  std::size_t i = 0;
  for (auto _ : state) {
    o.renderer->render_rgbd(o.camera_poses[i++ % o.camera_poses.size()], 0.0, rng, frame);
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
}
BENCHMARK(BM_RenderRgbdReusedFrame)->Unit(benchmark::kMillisecond);

void BM_LaserScan(benchmark::State& state) {
  Office& o = office();
  coseek::Rng rng(1);
  std::size_t i = 0;
  for (auto _ : state) {
    auto scan = o.renderer->scan(o.poses[i++ % o.poses.size()].base, 0.0, rng);
    benchmark::DoNotOptimize(scan.ranges_m.data());
  }
}
BENCHMARK(BM_LaserScan)->Unit(benchmark::kMicrosecond);

void BM_SetPerson(benchmark::State& state) {
  Office& o = office();
  int i = 0;
  for (auto _ : state) {
    o.renderer->set_person(o.scene.person_start.position() +
                           Eigen::Vector2d(0.01 * (i++ % 100), 0.0));
  }
  o.renderer->set_person(o.scene.person_start.position());
}
BENCHMARK(BM_SetPerson)->Unit(benchmark::kMicrosecond);

}  // namespace
