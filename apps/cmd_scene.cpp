// coseek scene validate | list | render | generate
#include <cstdint>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/scene_generator.hpp"
#include "coseek/sim/scene_render.hpp"

namespace {
using coseek::Error;
namespace sim = coseek::sim;

std::string count(std::size_t n, const std::string& noun, const std::string& plural = "s") {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : plural);
}

std::string summary(const sim::Scene& scene) {
  std::string s = count(scene.desks.size(), "desk") + ", " + count(scene.walls.size(), "wall") +
                  ", " + count(scene.boxes.size(), "box", "es") + ", " +
                  count(scene.chairs.size(), "chair") + ", ";
  if (!scene.targets.fixed.empty()) {
    s += count(scene.targets.fixed.size(), "fixed target");
  } else {
    s += count(static_cast<std::size_t>(scene.targets.count), "random target");
  }
  return s;
}

const coseek::app::CommandRegistration kValidate{
    "scene validate",
    "Check scene files (format, geometry, every desk reachable); exit 2 if any is invalid",
    [](CLI::App& sub) -> coseek::app::RunFn {
      auto files = std::make_shared<std::vector<std::string>>();
      sub.add_option("SCENE", *files, "scene files or shipped scene names")->required();
      return [files] {
        int status = 0;
        for (const std::string& f : *files) {
          try {
            const sim::Scene scene = sim::load_scene(sim::resolve_scene(f));
            const sim::ReachabilityReport r = sim::check_desk_reachability(scene);
            if (!r.ok()) throw Error::in_file(scene.source.string(), r.message());
            std::cout << f << ": ok (" << summary(scene) << "; every desk reachable, "
                      << static_cast<long>(r.reachable_area_m2 + 0.5) << " m2 free floor)\n";
          } catch (const Error& e) {
            std::cerr << e.what() << "\n";
            status = 2;
          }
        }
        return status;
      };
    }};

const coseek::app::CommandRegistration kList{
    "scene list", "List the shipped scenes", [](CLI::App&) -> coseek::app::RunFn {
      return [] {
        for (const std::string& name : sim::shipped_scene_names()) {
          std::cout << name << "\n";
        }
        return 0;
      };
    }};

const coseek::app::CommandRegistration kRender{
    "scene render", "Draw a scene from above as a PNG (targets of a trial with --seed)",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::string scene;
        std::string out;
        std::uint64_t seed = 0;
        double pixels_per_m = 50.0;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("SCENE", a->scene, "scene file or shipped scene name")->required();
      sub.add_option("--out,-o", a->out, "output PNG file")->required();
      auto* seed = sub.add_option("--seed", a->seed, "draw the targets placed for this trial seed");
      sub.add_option("--pixels-per-m", a->pixels_per_m, "scale (default 50)")
          ->check(CLI::Range(1.0, 400.0));
      return [a, seed] {
        const sim::Scene scene = sim::load_scene(sim::resolve_scene(a->scene));
        std::vector<sim::Target> targets;
        if (seed->count() > 0) targets = sim::place_targets(scene, a->seed);
        sim::TopDownOptions options;
        options.pixels_per_m = a->pixels_per_m;
        sim::write_top_down_png(a->out, scene, targets, options);
        coseek::app::info("wrote " + a->out);
        return 0;
      };
    }};

const coseek::app::CommandRegistration kGenerate{
    "scene generate", "Generate a random valid office layout as a scene file",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        sim::GeneratorOptions options;
        std::string out;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("--seed", a->options.seed, "layout seed")->required();
      sub.add_option("--desks", a->options.desks, "number of desks")->check(CLI::Range(1, 400));
      sub.add_option("--rooms", a->options.rooms, "number of rooms")->check(CLI::Range(1, 40));
      sub.add_option("--name", a->options.name, "scene name (default from seed and sizes)");
      sub.add_option("--out,-o", a->out, "output scene file (.yaml)")->required();
      return [a] {
        const sim::Scene scene = sim::generate_scene(a->options);
        const std::string text = sim::scene_to_yaml(scene);
        // What is written must read back as a valid scene.
        (void)sim::parse_scene(text, a->out);
        coseek::write_bytes_atomically(a->out, text);
        const sim::ReachabilityReport r = sim::check_desk_reachability(scene);
        coseek::app::info("wrote " + a->out + " (" + summary(scene) + "; " + r.message() + ")");
        return 0;
      };
    }};

}  // namespace
