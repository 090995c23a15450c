// coseek record: render a simulated sequence (TUM RGB-D + laser scans + ground truth).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "cli.hpp"
#include "coseek/core/error.hpp"
#include "coseek/sim/recorder.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/tour.hpp"

namespace {
using coseek::Error;
namespace sim = coseek::sim;

const coseek::app::CommandRegistration kRecord{
    "record",
    "Record a simulated sequence (TUM RGB-D, laser scans, scene ground truth) along a tour of "
    "every desk or a waypoint file",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::string scene;
        std::string out;
        std::string trajectory;
        bool tour = false;
        bool no_noise = false;
        sim::RecordOptions options;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("--scene", a->scene, "scene file or shipped scene name")->required();
      sub.add_option("--out,-o", a->out, "output sequence directory")->required();
      auto* trajectory =
          sub.add_option("--trajectory", a->trajectory,
                         "waypoint file (YAML list of {x, y, yaw_deg?, pan_deg?, tilt_deg?, "
                         "wait_s?})");
      auto* tour = sub.add_flag("--tour", a->tour, "tour viewing every desk (the default)");
      trajectory->excludes(tour);
      tour->excludes(trajectory);
      sub.add_option("--frames", a->options.max_frames, "record at most N RGB-D frames (0 = all)");
      sub.add_option("--seed", a->options.seed, "targets and sensor noise seed (default 1)");
      sub.add_flag("--no-noise", a->no_noise, "noise-free depth and laser");
      sub.add_option("--rgbd-hz", a->options.rgbd_hz, "RGB-D frame rate (default 2)")
          ->check(CLI::Range(0.01, 100.0));
      sub.add_option("--laser-hz", a->options.laser_hz, "laser scan rate, 0 = none (default 10)")
          ->check(CLI::Range(0.0, 100.0));
      sub.add_flag("--labels", a->options.write_labels, "also write 16-bit ground-truth labels");
      sub.add_option("--threads", a->options.threads,
                     "PNG encoding threads (default: all cores; output is the same)")
          ->check(CLI::Range(0, 256));
      return [a] {
        const sim::Scene scene = sim::load_scene(sim::resolve_scene(a->scene));
        a->options.noise = !a->no_noise;
        sim::Trajectory trajectory;
        if (!a->trajectory.empty()) {
          const auto waypoints = sim::load_waypoints(a->trajectory);
          sim::check_waypoints(scene, waypoints, a->trajectory);
          trajectory = sim::trajectory_from_waypoints(waypoints, {}, a->options.head);
        } else {
          sim::TourOptions tour;
          tour.head = a->options.head;
          const sim::TourPlan plan = sim::plan_tour(scene, tour);
          if (!plan.unviewable_desks.empty()) {
            std::string ids;
            for (int id : plan.unviewable_desks)
              ids += (ids.empty() ? "" : ", ") + std::to_string(id);
            coseek::app::info("warning: no clear viewpoint for desk(s) " + ids +
                              "; the tour skips them");
          }
          coseek::app::detail(
              "tour: " + std::to_string(plan.viewpoints.size()) + " viewpoints, " +
              coseek::app::format_number("%.1f m", plan.trajectory.path_length_m()) + ", " +
              coseek::app::format_number("%.1f s", plan.trajectory.duration_s()));
          trajectory = plan.trajectory;
        }
        std::size_t total = static_cast<std::size_t>(
                                std::floor(trajectory.duration_s() * a->options.rgbd_hz + 1e-9)) +
                            1;
        if (a->options.max_frames > 0) total = std::min(total, a->options.max_frames);
        coseek::app::Progress bar("record", total);
        const sim::RecordSummary s =
            sim::record_sequence(scene, trajectory, a->options, a->out, bar.callback());
        bar.finish();
        coseek::app::info(
            "recorded " + std::to_string(s.frames) + " frames, " + std::to_string(s.scans) +
            " scans, " + coseek::app::format_number("%.1f s", s.duration_s) + " simulated, wall " +
            coseek::app::format_number("%.1f s", s.wall_s) + ", " +
            coseek::app::format_number("%.1f MB", static_cast<double>(s.bytes) / 1e6) + " in " +
            s.dir.string());
        return 0;
      };
    }};

}  // namespace
