#include "coseek/sim/recorder.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/datasets/tum.hpp"
#include "coseek/sim/primitives.hpp"

namespace coseek::sim {
namespace fs = std::filesystem;

datasets::SceneTruth make_scene_truth(const Scene& scene, const std::vector<Target>& targets) {
  datasets::SceneTruth truth;
  truth.scene = scene.name;
  for (const Desk& d : scene.desks) {
    datasets::DeskTruth t;
    t.id = d.id;
    for (const auto& c : d.corners()) t.polygon.push_back(c);
    t.top_height_m = d.top_height_m;
    truth.desks.push_back(std::move(t));
  }
  for (const Box& b : scene.boxes) {
    datasets::ObstacleTruth o;
    o.name = b.name;
    o.kind = b.kind;
    for (const auto& c : b.corners()) o.footprint.push_back(c);
    o.base_height_m = b.base_z_m;
    o.top_height_m = b.base_z_m + b.size_m.z();
    truth.obstacles.push_back(std::move(o));
  }
  for (std::size_t i = 0; i < scene.chairs.size(); ++i) {
    // The chair's seat square (0.45 m) and its back's top, as sim::build_primitives makes it.
    const Chair& ch = scene.chairs[i];
    Box seat;
    seat.center = ch.center;
    seat.size_m = {0.45, 0.45, 0.9};
    seat.yaw_rad = ch.yaw_rad;
    datasets::ObstacleTruth o;
    o.name = "chair_" + std::to_string(i + 1);
    o.kind = "chair";
    for (const auto& c : seat.corners()) o.footprint.push_back(c);
    o.base_height_m = 0.0;
    o.top_height_m = 0.9;
    truth.obstacles.push_back(std::move(o));
  }
  for (const Target& t : targets) {
    datasets::ObjectTruth o;
    o.kind = "apple";
    o.desk_id = t.desk_id;
    o.position = t.center;
    o.radius_m = t.radius_m;
    truth.objects.push_back(o);
  }
  return truth;
}

namespace {

// Metadata of the recording: everything needed to reproduce it (no wall-clock values, so the
// file is identical between runs).
std::string recording_json(const Scene& scene, const RecordOptions& o, std::size_t frames,
                           std::size_t scans, double duration_s) {
  nlohmann::ordered_json j;
  j["format"] = "coseek recording 1";
  j["scene"] = scene.name;
  j["seed"] = o.seed;
  j["noise"] = o.noise;
  j["rgbd_hz"] = o.rgbd_hz;
  j["laser_hz"] = o.laser_hz;
  j["labels"] = o.write_labels;
  j["frames"] = frames;
  j["scans"] = scans;
  j["duration_s"] = duration_s;
  j["head"] = {{"mount_height_m", o.head.mount_height_m},
               {"forward_offset_m", o.head.forward_offset_m}};
  j["camera"] = {{"depth_noise", o.noise && o.camera.depth_noise},
                 {"noise_a_m", o.camera.noise_a_m},
                 {"noise_b_per_m", o.camera.noise_b_per_m},
                 {"noise_c_m", o.camera.noise_c_m}};
  j["laser"] = {{"height_m", o.laser.height_m},       {"fov_deg", o.laser.fov_deg},
                {"step_deg", o.laser.step_deg},       {"range_min_m", o.laser.range_min_m},
                {"range_max_m", o.laser.range_max_m}, {"noise", o.noise && o.laser.noise},
                {"sigma_m", o.laser.sigma_m}};
  return j.dump(2) + "\n";
}

std::uintmax_t directory_bytes(const fs::path& dir) {
  std::uintmax_t total = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) total += e.file_size();
  }
  return total;
}

}  // namespace

RecordSummary record_sequence(const Scene& scene, const Trajectory& trajectory,
                              const RecordOptions& options, const fs::path& out_dir,
                              const RecordProgress& progress) {
  const auto wall_start = std::chrono::steady_clock::now();
  if (trajectory.empty()) throw Error("record: the trajectory is empty");
  if (!(options.rgbd_hz > 0) || !(options.laser_hz >= 0)) {
    throw Error("record: --rgbd-hz must be > 0 and --laser-hz >= 0");
  }
  // Frame times: k / rgbd_hz from the trajectory's start, as far as it goes (or max_frames).
  const double t0 = trajectory.start_s();
  std::size_t frame_count =
      static_cast<std::size_t>(std::floor(trajectory.duration_s() * options.rgbd_hz + 1e-9)) + 1;
  if (options.max_frames > 0) frame_count = std::min(frame_count, options.max_frames);
  const double last_frame_s = t0 + static_cast<double>(frame_count - 1) / options.rgbd_hz;
  std::size_t scan_count = 0;
  if (options.laser_hz > 0) {
    scan_count =
        static_cast<std::size_t>(std::floor((last_frame_s - t0) * options.laser_hz + 1e-9)) + 1;
  }

  const std::vector<Target> targets = place_targets(scene, options.seed);
  CameraOptions camera = options.camera;
  camera.depth_noise = options.noise && camera.depth_noise;
  LaserOptions laser = options.laser;
  laser.noise = options.noise && laser.noise;
  const Renderer renderer(build_primitives(scene, targets), camera, laser);
  coseek::Rng camera_rng(coseek::derive_seed(options.seed, "camera"));
  coseek::Rng laser_rng(coseek::derive_seed(options.seed, "laser"));

  StagedDirectory staged(out_dir);
  const fs::path dir = staged.staging_path();
  datasets::TumWriterOptions writer_options;
  writer_options.write_labels = options.write_labels;
  writer_options.description = "scene " + scene.name + ", seed " + std::to_string(options.seed);
  datasets::TumWriter writer(dir, camera.intrinsics, writer_options);

  std::string robot_txt =
      "# robot state per RGB-D frame (coseek)\n"
      "# timestamp x y yaw pan tilt: base pose in the world plane (m, rad), head pan and tilt "
      "(rad)\n";
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  const std::size_t batch = std::max<std::size_t>(1, options.batch_frames);
  std::size_t next_scan = 0;
  if (progress) progress(0, frame_count);
  for (std::size_t first = 0; first < frame_count; first += batch) {
    const std::size_t last = std::min(frame_count, first + batch);
    // Render in time order on this thread (the noise draws follow the frame order), scans
    // interleaved by time.
    std::vector<perception::RgbdFrame> frames;
    frames.reserve(last - first);
    for (std::size_t k = first; k < last; ++k) {
      const double t = t0 + static_cast<double>(k) / options.rgbd_hz;
      // Scans up to this frame's time first (separate noise stream: order is immaterial).
      while (next_scan < scan_count &&
             t0 + static_cast<double>(next_scan) / options.laser_hz <= t + 1e-9) {
        const double ts = t0 + static_cast<double>(next_scan) / options.laser_hz;
        writer.add_scan(renderer.scan(trajectory.at(ts).base, ts, laser_rng));
        ++next_scan;
      }
      const TrajectorySample s = trajectory.at(t);
      const Eigen::Isometry3d world_T_camera =
          camera_pose(s.base, s.pan_rad, s.tilt_rad, options.head);
      frames.push_back(renderer.render_rgbd(world_T_camera, t, camera_rng));
      frames.back().timestamp_s = t;
      frames.back().world_T_camera = world_T_camera;
      char line[160];
      std::snprintf(line, sizeof(line), "%s %.9f %.9f %.9f %.9f %.9f\n",
                    datasets::format_timestamp(t).c_str(), s.base.x, s.base.y, s.base.yaw,
                    s.pan_rad, s.tilt_rad);
      robot_txt += line;
    }
    // Encode in parallel: a pure function of each frame, so the bytes do not depend on threads.
    std::vector<datasets::EncodedFrame> encoded(frames.size());
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, frames.size(), [&](std::size_t i) {
        encoded[i] = datasets::encode_frame(frames[i], options.write_labels);
      });
    });
    for (const auto& e : encoded) writer.add_encoded(e);
    if (progress) progress(last, frame_count);
  }
  writer.finish();
  write_bytes_atomically(dir / "robot.txt", robot_txt);
  datasets::write_scene_truth(dir / "scene_truth.json", make_scene_truth(scene, targets));
  write_bytes_atomically(dir / "scene.yaml", scene_to_yaml(scene));
  const double duration = last_frame_s - t0;
  write_bytes_atomically(dir / "recording.json", recording_json(scene, options, frame_count,
                                                                writer.scan_count(), duration));
  staged.commit();

  RecordSummary summary;
  summary.frames = frame_count;
  summary.scans = writer.scan_count();
  summary.duration_s = duration;
  summary.dir = staged.final_path();
  summary.bytes = directory_bytes(summary.dir);
  summary.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return summary;
}

}  // namespace coseek::sim
