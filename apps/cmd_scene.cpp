// coseek scene validate | list | render | generate
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "coseek/geometry/atomic_file.hpp"
#include "coseek/geometry/error.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/scene_generator.hpp"

namespace {
using coseek::Error;
namespace sim = coseek::sim;

std::string summary(const sim::Scene& scene) {
  std::string s = std::to_string(scene.desks.size()) + " desks, " +
                  std::to_string(scene.walls.size()) + " walls, " +
                  std::to_string(scene.boxes.size()) + " boxes, " +
                  std::to_string(scene.chairs.size()) + " chairs, ";
  if (!scene.targets.fixed.empty()) {
    s += std::to_string(scene.targets.fixed.size()) + " fixed targets";
  } else {
    s += std::to_string(scene.targets.count) + " random targets";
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

}  // namespace
