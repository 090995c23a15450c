// Colour target and person detection on frames of the shipped office scene (3 apples, the person
// at its start), rendered from poses spread over the free floor. The time is per frame over 24
// views; the counters give the pixel-level precision and recall of the target and person regions
// against the renderer's label image over 200 views.
#include <benchmark/benchmark.h>

#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/perception/color_detector.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensor_poses.hpp"
#include "coseek/sim/sensors.hpp"

namespace {
namespace sim = coseek::sim;
namespace perception = coseek::perception;

struct Office {
  sim::Scene scene;
  std::unique_ptr<sim::Renderer> renderer;
  std::vector<Eigen::Isometry3d> camera_poses;
  std::vector<perception::RgbdFrame> frames;  // the first 24 views, for timing

  Office() {
    scene = sim::load_scene(sim::resolve_scene("office"));
    const sim::ScenePrimitives primitives =
        sim::build_primitives(scene, sim::place_targets(scene, 1));
    renderer = std::make_unique<sim::Renderer>(primitives);
    renderer->set_person(scene.person_start.position());
    for (const sim::SensorPose& p : sim::sample_sensor_poses(scene, primitives, 200, 1)) {
      camera_poses.push_back(sim::camera_pose(p.base, p.pan_rad, p.tilt_rad));
    }
    coseek::Rng rng(coseek::derive_seed(1, "camera"));
    for (std::size_t i = 0; i < 24; ++i) {
      frames.push_back(renderer->render_rgbd(camera_poses[i], 0.1 * i, rng));
    }
  }
};

const Office& office() {
  static const Office o;
  return o;
}

// Pixel-level accuracy over all frames, computed once (not timed).
const std::map<std::string, double>& accuracy() {
  static const std::map<std::string, double> result = [] {
    const Office& o = office();
    coseek::Rng rng(coseek::derive_seed(2, "camera"));
    perception::RgbdFrame frame;
    perception::ColorDetectorOptions options;
    options.keep_region_pixels = true;
    const perception::ColorDetector keeping(options);
    double both[2] = {0, 0}, detected[2] = {0, 0}, truth[2] = {0, 0};
    double frames_with_target = 0;
    for (std::size_t i = 0; i < o.camera_poses.size(); ++i) {
      o.renderer->render_rgbd(o.camera_poses[i], 0.1 * i, rng, frame);
      std::vector<std::uint8_t> mine(frame.labels.size(), 0);
      for (const perception::Detection& d : keeping.detect(frame)) {
        for (std::uint32_t p : d.pixels)
          mine[p] = d.kind == perception::DetectionKind::kTarget ? 1 : 2;
      }
      bool target_seen = false;
      for (std::size_t p = 0; p < mine.size(); ++p) {
        const sim::ElementKind kind = sim::label_kind(frame.labels[p]);
        const bool t[2] = {kind == sim::ElementKind::kTarget, kind == sim::ElementKind::kPerson};
        target_seen = target_seen || t[0];
        for (int k = 0; k < 2; ++k) {
          const bool m = mine[p] == k + 1;
          detected[k] += m;
          truth[k] += t[k];
          both[k] += m && t[k];
        }
      }
      frames_with_target += target_seen;
    }
    return std::map<std::string, double>{{"target_precision", both[0] / detected[0]},
                                         {"target_recall", both[0] / truth[0]},
                                         {"person_precision", both[1] / detected[1]},
                                         {"person_recall", both[1] / truth[1]},
                                         {"frames_with_target", frames_with_target}};
  }();
  return result;
}

void BM_ColorDetector(benchmark::State& state) {
  const Office& o = office();
  const perception::ColorDetector detector;
  std::size_t i = 0;
  for (auto _ : state) {
    auto ds = detector.detect(o.frames[i++ % o.frames.size()]);
    benchmark::DoNotOptimize(ds.data());
  }
  for (const auto& [name, value] : accuracy()) state.counters[name] = value;
}
BENCHMARK(BM_ColorDetector)->Unit(benchmark::kMillisecond);

}  // namespace
