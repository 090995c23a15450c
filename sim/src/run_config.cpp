// The run configuration file (config/default.yaml's format): sections run, dialogue, person and
// robot, each a map of the fields their options structs list in visit_options(), and the robot's
// reasoning sections (estimation, prediction, travel, questions, answers, planning, listed by
// robot::visit_reasoning_sections). Every value is checked when it is read: its type, then its
// valid range (kRanges below) or its known names.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "coseek/core/error.hpp"
#include "coseek/reasoning/question_policy.hpp"
#include "coseek/sim/search_run.hpp"

namespace coseek::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A valid range of a numeric option: lo to hi, each end included unless open.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;

  [[nodiscard]] bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
};

std::string number_text(double v);

// "> 0", ">= 1", "in (0, 1]".
std::string range_text(const Range& r) {
  if (r.hi == kInf) return std::string(r.lo_open ? "> " : ">= ") + number_text(r.lo);
  return std::string("in ") + (r.lo_open ? "(" : "[") + number_text(r.lo) + ", " +
         number_text(r.hi) + (r.hi_open ? ")" : "]");
}

constexpr Range kPositive{0.0, kInf, true, false};          // > 0: rates, speeds, resolutions
constexpr Range kNonNegative{0.0, kInf, false, false};      // >= 0: times, distances, margins
constexpr Range kProbability{0.0, 1.0, false, false};       // [0, 1]: probabilities, fractions
constexpr Range kFractionAboveZero{0.0, 1.0, true, false};  // (0, 1]
constexpr Range kAtLeastOne{1.0, kInf, false, false};       // counts
constexpr Range kAngleTurn{0.0, 2.0 * geometry::kPi, true, false};  // (0, 2 pi] rad

// The valid range of every numeric option, by "section.key". A numeric field added to a
// visit_options() needs its entry here: the run-config test EveryNumericOptionHasARange fails
// without one, and one naming no option makes describe_run_options() throw.
const std::map<std::string, Range>& ranges() {
  static const std::map<std::string, Range> kRanges = {
      // run
      {"run.dt_s", kPositive},
      {"run.time_cap_s", kPositive},
      {"run.target_match_m", kPositive},
      {"run.coverage_sample_s", kPositive},
      // dialogue: log-normal means, spread and floor
      {"dialogue.robot_asks_mean_s", kPositive},
      {"dialogue.person_asks_mean_s", kPositive},
      {"dialogue.robot_asks_bidirectional_mean_s", kPositive},
      {"dialogue.person_asks_bidirectional_mean_s", kPositive},
      {"dialogue.sigma_log", kNonNegative},
      {"dialogue.minimum_s", kNonNegative},
      // person
      {"person.speed_mps", kPositive},
      {"person.fov_deg", {0.0, 360.0, true, false}},
      {"person.view_range_m", kPositive},
      {"person.eye_height_m", kPositive},
      {"person.occluder_min_height_m", kNonNegative},
      {"person.body_radius_m", kNonNegative},
      {"person.search_distance_m", kPositive},
      {"person.search_time_s", kNonNegative},
      {"person.other_choice_probability", kProbability},
      {"person.pointing_noise_deg", kNonNegative},
      {"person.answer_error_rate", kProbability},
      {"person.saw_robot_at_desk_m", kNonNegative},
      {"person.ask_cooldown_s", kNonNegative},
      {"person.ask_back_probability", kProbability},
      {"person.attention_range_m", kNonNegative},
      {"person.sight_rate_hz", kPositive},
      {"person.nav_resolution_m", kPositive},
      {"person.sight_resolution_m", kPositive},
      {"person.did_you_search_radius_m", kNonNegative},
      {"person.indicated_desk_radius_m", kNonNegative},
      {"person.long_unseen_s", kNonNegative},
      {"person.explore_replan_s", kNonNegative},
      {"person.notice_probability", kProbability},
      {"person.memory_mean_s", kNonNegative},
      {"person.raised_notice_probability", kProbability},
      {"person.never_ask_probability", kProbability},
      {"person.ask_back_spread", {0.0, 0.5, false, false}},
      {"person.detour_max_m", kNonNegative},
      // robot
      {"robot.speed_mps", kPositive},
      {"robot.turn_rate_rad_s", kPositive},
      {"robot.head_rate_rad_s", kPositive},
      {"robot.radius_m", kNonNegative},
      {"robot.laser_rate_hz", kPositive},
      {"robot.camera_rate_hz", kPositive},
      {"robot.decision_rate_hz", kPositive},
      {"robot.grid_resolution_m", kPositive},
      {"robot.voxel_resolution_m", kPositive},
      {"robot.camera_max_range_m", kPositive},
      {"robot.depth_stride", kAtLeastOne},
      {"robot.searched_fraction", kFractionAboveZero},
      {"robot.ask_distance_m", kPositive},
      {"robot.ask_cooldown_s", kNonNegative},
      {"robot.told_intention_max_s", kNonNegative},
      {"robot.person_unseen_after_s", kNonNegative},
      {"robot.unseen_prediction_interval_s", kNonNegative},
      {"robot.observed_search_distance_m", kNonNegative},
      {"robot.observed_search_min_s", kNonNegative},
      {"robot.searched_min_area_m2", kNonNegative},
      {"robot.searched_ring_fraction", kProbability},
      {"robot.viewpoint_dwell_s", kNonNegative},
      {"robot.desk_view_attempts", kAtLeastOne},
      {"robot.approach_timeout_s", kNonNegative},
      {"robot.obstacle_min_z_m", kNonNegative},
      {"robot.obstacle_max_z_m", kPositive},
      {"robot.body_radius_m", kPositive},
      {"robot.body_height_m", kPositive},
      // estimation (thesis 3.3.1)
      {"estimation.desk_search_time_s", kNonNegative},
      {"estimation.desk_match_fraction", kFractionAboveZero},
      {"estimation.overrun_fraction", kProbability},
      {"estimation.max_nodes", kAtLeastOne},
      {"estimation.max_candidates", kAtLeastOne},
      // prediction (thesis 3.3.2)
      {"prediction.horizon_s", kPositive},
      {"prediction.branch_window_s", kNonNegative},
      {"prediction.desk_search_time_s", kNonNegative},
      {"prediction.frontier_time_s_per_m", kNonNegative},
      {"prediction.max_candidates", kAtLeastOne},
      // travel (thesis 3.2, 3.3.1)
      {"travel.walking_speed_mps", kPositive},
      {"travel.unknown_speed_mps", kPositive},
      {"travel.same_frontier_min_stay_s", kNonNegative},
      {"travel.fmm_order", {1.0, 2.0, false, false}},
      // questions (thesis 4.1.2)
      {"questions.deviation_gap_threshold_s", kNonNegative},
      // answers (thesis 4.2, 4.4)
      {"answers.attention_range_m", kNonNegative},
      {"answers.pointing_margin_rad", {0.0, geometry::kPi, false, false}},
      {"answers.cluster_max_desks", kAtLeastOne},
      {"answers.cluster_max_gap_m", kNonNegative},
      // planning (thesis 3.4)
      {"planning.candidate_spacing_m", kPositive},
      {"planning.min_desk_distance_m", kNonNegative},
      {"planning.max_desk_distance_m", kPositive},
      {"planning.yaw_step_rad", kAngleTurn},
      {"planning.desk_height_m", kPositive},
      {"planning.travel_decay_per_s", kNonNegative},
      {"planning.person_area_radius_m", kNonNegative},
      {"planning.person_area_fraction", kProbability},
  };
  return kRanges;
}

// Pairs that must keep an order: the first below the second.
struct Ordered {
  const char* lower;
  const char* upper;
};
constexpr Ordered kOrdered[] = {
    {"robot.obstacle_min_z_m", "robot.obstacle_max_z_m"},
    {"planning.min_desk_distance_m", "planning.max_desk_distance_m"},
};

// The names of an option that holds one of a few words.
std::vector<std::string> names_of(const std::string& key) {
  if (key == "robot.question_policy") return reasoning::question_policy_names();
  return {};
}

// Enumerations by name: every value with its text.
template <class T>
std::vector<std::pair<T, std::string>> enum_values() {
  static_assert(std::is_same_v<T, reasoning::OpenQuestionWhen>, "add the enumeration here");
  std::vector<std::pair<T, std::string>> v;
  for (const T w : {T::kDifferenceAbove, T::kDifferenceAtOrBelow}) v.emplace_back(w, to_string(w));
  return v;
}

std::string joined(const std::vector<std::string>& words) {
  std::string s;
  for (const std::string& w : words) s += (s.empty() ? "" : ", ") + w;
  return s;
}

template <class T>
std::vector<std::string> enum_names() {
  std::vector<std::string> names;
  for (const auto& [value, name] : enum_values<T>()) names.push_back(name);
  return names;
}

template <class T>
constexpr bool kIsNumber = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;

template <class T>
std::string type_name(const std::string& key) {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  if constexpr (std::is_enum_v<T>) return "one of " + joined(enum_names<T>());
  if constexpr (std::is_same_v<T, std::string>) {
    return names_of(key).empty() ? "a string" : "one of " + joined(names_of(key));
  }
  if constexpr (std::is_integral_v<T>) return "an integer";
  return "a finite number";
}

// Parses `text` into a value of type T (a number as a double, to be range-checked before it is
// stored); false when it does not fit the type.
template <class T>
bool parse_value(const std::string& text, T& out, double& number) {
  std::istringstream is(text);
  if constexpr (std::is_same_v<T, bool>) {
    if (text == "true") return out = true, true;
    if (text == "false") return out = false, true;
    return false;
  } else if constexpr (std::is_same_v<T, std::string>) {
    out = text;
    return true;
  } else if constexpr (std::is_enum_v<T>) {
    for (const auto& [value, name] : enum_values<T>()) {
      if (text == name) return out = value, true;
    }
    return false;
  } else if constexpr (std::is_integral_v<T>) {
    long long v = 0;
    is >> v;
    if (!is || !is.eof()) return false;
    // Negative counts are range errors, not wrapped into huge unsigned ones.
    if (v < static_cast<long long>(std::numeric_limits<std::make_signed_t<T>>::min()) ||
        (v > 0 && static_cast<unsigned long long>(v) > std::numeric_limits<T>::max()))
      return false;
    number = static_cast<double>(v);
    out = static_cast<T>(v);
    return true;
  } else {
    double v = 0.0;
    is >> v;
    if (!is || !is.eof() || !std::isfinite(v)) return false;
    number = v;
    out = v;
    return true;
  }
}

// What is wrong with `value` of option `key` ("" when it is valid).
template <class T>
std::string invalid(const std::string& key, const T& value) {
  if constexpr (kIsNumber<T>) {
    const auto it = ranges().find(key);
    const double v = static_cast<double>(value);
    if (it != ranges().end() && !it->second.contains(v))
      return key + " must be " + range_text(it->second) + ", got " + number_text(v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    const std::vector<std::string> names = names_of(key);
    if (!names.empty() && std::find(names.begin(), names.end(), value) == names.end())
      return key + " must be one of " + joined(names) + ", got '" + value + "'";
  }
  return "";
}

// Calls f(section, visit) for each section with a visitor over its fields.
template <class F>
void for_sections(RunOptions& o, F&& f) {
  f("run", [&](auto&& v) { visit_run_fields(o, v); });
  f("dialogue", [&](auto&& v) { visit_options(o.dialogue, v); });
  f("person", [&](auto&& v) { visit_options(o.person, v); });
  f("robot", [&](auto&& v) { robot::visit_options(o.robot, v); });
  robot::visit_reasoning_sections(o.robot, f);
}

// Calls f("section.key", field) for every option.
template <class F>
void for_fields(RunOptions& o, F&& f) {
  for_sections(o, [&](const char* section, auto&& visit) {
    visit([&](const char* key, auto& ref) { f(std::string(section) + "." + key, ref); });
  });
}

std::vector<std::string> section_names() {
  RunOptions o;
  std::vector<std::string> names;
  for_sections(o, [&](const char* name, auto&&) { names.emplace_back(name); });
  return names;
}

std::string unknown_section(const std::string& section) {
  return "unknown section '" + section + "' (expected " + joined(section_names()) + ")";
}

using ErrorAt = std::function<Error(const std::string&)>;

// Sets section.key from text; returns false for an unknown section or key, throws for a value of
// the wrong type or out of its range.
bool set_field(RunOptions& o, const std::string& section, const std::string& key,
               const std::string& value, const ErrorAt& error) {
  bool section_found = false, key_found = false;
  const std::string name = section + "." + key;
  for_sections(o, [&](const char* s, auto&& visit) {
    if (section != s) return;
    section_found = true;
    visit([&](const char* field, auto& ref) {
      if (key != field) return;
      key_found = true;
      using T = std::decay_t<decltype(ref)>;
      T parsed = ref;
      double number = 0.0;
      if (!parse_value(value, parsed, number))
        throw error(name + " must be " + type_name<T>(name) + ", got '" + value + "'");
      if constexpr (kIsNumber<T>) {
        // Checked as read: "-1" for a count is out of range, never a wrapped value.
        const auto it = ranges().find(name);
        if (it != ranges().end() && !it->second.contains(number))
          throw error(name + " must be " + range_text(it->second) + ", got " + value);
      } else {
        if (const std::string why = invalid(name, parsed); !why.empty()) throw error(why);
      }
      ref = parsed;
    });
  });
  if (!section_found) throw error(unknown_section(section));
  return key_found;
}

// The value of an option as a number (for the ordered pairs).
double number_of(RunOptions& o, const std::string& key) {
  double out = std::numeric_limits<double>::quiet_NaN();
  for_fields(o, [&](const std::string& k, auto& ref) {
    using T = std::decay_t<decltype(ref)>;
    if constexpr (kIsNumber<T>) {
      if (k == key) out = static_cast<double>(ref);
    }
  });
  return out;
}

// Checks every option against its range and names, then the ordered pairs. `set_at` (may be
// null) holds the error of each key set from a file or an override, with its position there; a
// pair is reported where its upper key was set, else its lower one.
void check_all(const RunOptions& options, const std::map<std::string, ErrorAt>* set_at) {
  const auto where = [&](const std::string& key) -> std::optional<ErrorAt> {
    if (set_at == nullptr) return std::nullopt;
    const auto it = set_at->find(key);
    if (it == set_at->end()) return std::nullopt;
    return it->second;
  };
  const ErrorAt plain = [](const std::string& m) { return Error(m); };
  RunOptions o = options;
  for_fields(o, [&](const std::string& key, auto& ref) {
    if (const std::string why = invalid(key, ref); !why.empty())
      throw where(key).value_or(plain)(why);
  });
  for (const Ordered& p : kOrdered) {
    const double lo = number_of(o, p.lower), hi = number_of(o, p.upper);
    if (!(lo < hi)) {
      const ErrorAt error = where(p.upper).value_or(where(p.lower).value_or(plain));
      throw error(std::string(p.lower) + " (" + number_text(lo) + ") must be below " + p.upper +
                  " (" + number_text(hi) + ")");
    }
  }
}

// The shortest decimal text that reads back as the same double, as config.yaml writes it (10 is
// "1e+01": the format of the files written so far).
std::string yaml_number(double v) {
  for (int precision = 1; precision <= 17; ++precision) {
    std::ostringstream os;
    os.precision(precision);
    os << v;
    if (std::stod(os.str()) == v) return os.str();
  }
  return std::to_string(v);
}

// The same for messages, with whole numbers written out (360, not 3.6e+02).
std::string number_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = yaml_number(v);
  if (s.find('e') != std::string::npos && std::abs(v) >= 1.0 && std::abs(v) < 1e15) {
    std::ostringstream os;
    os << std::fixed << std::setprecision(0) << v;
    s = os.str();
  }
  return s;
}

template <class T>
std::string value_text(const T& ref) {
  if constexpr (std::is_same_v<T, bool>) return ref ? "true" : "false";
  if constexpr (std::is_same_v<T, std::string>) return ref;
  if constexpr (std::is_enum_v<T>) return to_string(ref);
  if constexpr (std::is_integral_v<T>) return std::to_string(ref);
  if constexpr (std::is_floating_point_v<T>) return yaml_number(static_cast<double>(ref));
}

}  // namespace

void validate_run_options(const RunOptions& options) { check_all(options, nullptr); }

RunOptions load_run_options(const std::filesystem::path& path,
                            const std::vector<std::string>& overrides, RunOptions base) {
  RunOptions o = std::move(base);
  // Where each key was last set, for the errors found once every value is in.
  std::map<std::string, ErrorAt> set_at;
  if (!path.empty()) {
    const std::string file = path.string();
    std::ifstream in(path);
    if (!in) throw Error::in_file(file, "cannot open the config file");
    YAML::Node root;
    try {
      root = YAML::Load(in);
    } catch (const YAML::ParserException& e) {
      throw Error::at(file, e.mark.line + 1, e.mark.column + 1, e.msg);
    }
    if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
    const auto at = [&](const YAML::Node& n, const std::string& msg) {
      return Error::at(file, n.Mark().line + 1, n.Mark().column + 1, msg);
    };
    if (!root.IsMap()) throw at(root, "a config file is a map of sections");
    const std::vector<std::string> sections = section_names();
    for (const auto& sec : root) {
      const std::string section = sec.first.as<std::string>();
      const YAML::Node& body = sec.second;
      if (std::find(sections.begin(), sections.end(), section) == sections.end())
        throw at(sec.first, unknown_section(section));
      if (body.IsNull()) continue;
      if (!body.IsMap()) throw at(body, "section '" + section + "' must be a map");
      for (const auto& kv : body) {
        const std::string key = kv.first.as<std::string>();
        if (!kv.second.IsScalar()) throw at(kv.second, section + "." + key + " must be a value");
        const YAML::Mark mark = kv.second.Mark();
        const ErrorAt error = [file, mark](const std::string& m) {
          return Error::at(file, mark.line + 1, mark.column + 1, m);
        };
        const bool known = set_field(o, section, key, kv.second.Scalar(), error);
        if (!known) throw at(kv.first, "unknown key '" + key + "' in section '" + section + "'");
        set_at[section + "." + key] = error;
      }
    }
  }
  for (const std::string& ov : overrides) {
    const ErrorAt error = [ov](const std::string& m) { return Error("--set " + ov + ": " + m); };
    const auto eq = ov.find('=');
    const auto dot = ov.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
      throw error("expected section.key=value");
    }
    const std::string section = ov.substr(0, dot), key = ov.substr(dot + 1, eq - dot - 1);
    if (!set_field(o, section, key, ov.substr(eq + 1), error)) {
      throw error("unknown key '" + key + "' in section '" + section + "'");
    }
    set_at[section + "." + key] = error;
  }
  check_all(o, &set_at);
  return o;
}

std::vector<RunOptionInfo> describe_run_options(const RunOptions& options) {
  RunOptions o = options;
  std::vector<RunOptionInfo> out;
  std::map<std::string, bool> ranged;
  for (const auto& [key, range] : ranges()) ranged[key] = false;
  for_fields(o, [&](const std::string& key, auto& ref) {
    using T = std::decay_t<decltype(ref)>;
    RunOptionInfo info;
    info.key = key;
    info.type = type_name<T>(key);
    info.value = value_text(ref);
    if constexpr (kIsNumber<T>) {
      const auto it = ranges().find(key);
      if (it != ranges().end()) {
        info.valid = range_text(it->second);
        ranged[key] = true;
      }
    }
    out.push_back(std::move(info));
  });
  for (const auto& [key, used] : ranged) {
    if (!used) throw std::logic_error("run_config.cpp: the range of '" + key + "' names no option");
  }
  return out;
}

std::string run_options_to_yaml(const RunOptions& options) {
  RunOptions o = options;
  YAML::Emitter out;
  out << YAML::BeginMap;
  for_sections(o, [&](const char* name, auto&& visit) {
    out << YAML::Key << name << YAML::Value << YAML::BeginMap;
    visit([&](const char* field, auto& ref) {
      out << YAML::Key << field << YAML::Value << value_text(ref);
    });
    out << YAML::EndMap;
  });
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace coseek::sim
