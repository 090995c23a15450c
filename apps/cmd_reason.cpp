// coseek reason --scenario FILE.yaml [--output FILE.json]
#include <iostream>
#include <memory>
#include <string>

#include "cli.hpp"
#include "coseek/geometry/atomic_file.hpp"
#include "coseek/reasoning/scenario.hpp"

namespace {

struct ReasonArgs {
  std::string scenario;
  std::string output;
};

const coseek::app::CommandRegistration kReason{
    "reason",
    "Run route estimation, prediction and the robot's question on a scenario file; print JSON",
    [](CLI::App& sub) -> coseek::app::RunFn {
      auto args = std::make_shared<ReasonArgs>();
      sub.add_option("--scenario", args->scenario, "scenario file (YAML, see docs/reasoning.md)")
          ->required();
      sub.add_option("-o,--output", args->output, "write the JSON here instead of stdout");
      return [args] {
        const auto scenario = coseek::reasoning::load_scenario(args->scenario);
        const std::string json = coseek::reasoning::reason_about(scenario);
        if (args->output.empty()) {
          std::cout << json;
        } else {
          coseek::write_bytes_atomically(args->output, json);
          coseek::app::info("wrote " + args->output);
        }
        return 0;
      };
    }};

}  // namespace
