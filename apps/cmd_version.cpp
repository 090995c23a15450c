#include <iostream>

#include "cli.hpp"

namespace {
const coseek::app::CommandRegistration kVersion{
    "version", "Print the coseek version", [](CLI::App&) -> coseek::app::RunFn {
      return [] {
        std::cout << "coseek 0.1.0\n";
        return 0;
      };
    }};
}  // namespace
