#pragma once
// The explanation every reasoning decision carries.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace coseek::reasoning {

// Why a decision came out as it did: the simulator logs it and `coseek reason` prints it.
struct Reason {
  std::string rule;                     // short machine-readable rule name
  std::string thesis_section;           // e.g. "4.1.2"
  std::string detail;                   // one sentence for people
  std::vector<std::size_t> candidates;  // the candidates the rule looked at
  std::optional<double> value;          // the measured quantity (s or rad)
  std::optional<double> threshold;      // what it was compared with
};

}  // namespace coseek::reasoning
