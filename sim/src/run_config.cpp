// The run configuration file (config/default.yaml's format): sections run, dialogue, person and
// robot, each a map of the fields their options structs list in visit_options().

#include <cmath>
#include <fstream>
#include <sstream>
#include <type_traits>

#include <yaml-cpp/yaml.h>

#include "coseek/core/error.hpp"
#include "coseek/sim/search_run.hpp"

namespace coseek::sim {
namespace {

// Parses `text` into a field of type T; false when it does not fit.
template <class T>
bool parse_value(const std::string& text, T& out) {
  std::istringstream is(text);
  if constexpr (std::is_same_v<T, bool>) {
    if (text == "true") return out = true, true;
    if (text == "false") return out = false, true;
    return false;
  } else if constexpr (std::is_integral_v<T>) {
    long long v = 0;
    is >> v;
    if (!is || !is.eof()) return false;
    out = static_cast<T>(v);
    return true;
  } else {
    double v = 0.0;
    is >> v;
    if (!is || !is.eof() || !std::isfinite(v)) return false;
    out = v;
    return true;
  }
}

template <class T>
const char* type_name() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  if constexpr (std::is_integral_v<T>) return "an integer";
  return "a finite number";
}

// Calls f(section, visit) for each section with a visitor over its fields.
template <class F>
void for_sections(RunOptions& o, F&& f) {
  f("run", [&](auto&& v) { visit_run_fields(o, v); });
  f("dialogue", [&](auto&& v) { visit_options(o.dialogue, v); });
  f("person", [&](auto&& v) { visit_options(o.person, v); });
  f("robot", [&](auto&& v) { visit_options(o.robot, v); });
}

// Sets section.key from text; returns false for an unknown section or key, throws for a bad value.
bool set_field(RunOptions& o, const std::string& section, const std::string& key,
               const std::string& value, const std::function<Error(const std::string&)>& error) {
  bool section_found = false, key_found = false;
  for_sections(o, [&](const char* name, auto&& visit) {
    if (section != name) return;
    section_found = true;
    visit([&](const char* field, auto& ref) {
      if (key != field) return;
      key_found = true;
      using T = std::decay_t<decltype(ref)>;
      if (!parse_value(value, ref)) {
        throw error(section + "." + key + " must be " + type_name<T>() + ", got '" + value + "'");
      }
    });
  });
  if (!section_found)
    throw error("unknown section '" + section + "' (expected run, dialogue, person or robot)");
  return key_found;
}

// The shortest decimal text that reads back as the same double.
std::string shortest(double v) {
  for (int precision = 1; precision <= 17; ++precision) {
    std::ostringstream os;
    os.precision(precision);
    os << v;
    if (std::stod(os.str()) == v) return os.str();
  }
  return std::to_string(v);
}

}  // namespace

RunOptions load_run_options(const std::filesystem::path& path,
                            const std::vector<std::string>& overrides, RunOptions base) {
  RunOptions o = std::move(base);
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
    for (const auto& sec : root) {
      const std::string section = sec.first.as<std::string>();
      const YAML::Node& body = sec.second;
      if (section != "run" && section != "dialogue" && section != "person" && section != "robot") {
        throw at(sec.first,
                 "unknown section '" + section + "' (expected run, dialogue, person or robot)");
      }
      if (body.IsNull()) continue;
      if (!body.IsMap()) throw at(body, "section '" + section + "' must be a map");
      for (const auto& kv : body) {
        const std::string key = kv.first.as<std::string>();
        if (!kv.second.IsScalar()) throw at(kv.second, section + "." + key + " must be a value");
        const bool known = set_field(o, section, key, kv.second.Scalar(),
                                     [&](const std::string& m) { return at(kv.second, m); });
        if (!known) throw at(kv.first, "unknown key '" + key + "' in section '" + section + "'");
      }
    }
  }
  for (const std::string& ov : overrides) {
    const auto error = [&](const std::string& m) { return Error("--set " + ov + ": " + m); };
    const auto eq = ov.find('=');
    const auto dot = ov.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
      throw error("expected section.key=value");
    }
    const std::string section = ov.substr(0, dot), key = ov.substr(dot + 1, eq - dot - 1);
    if (!set_field(o, section, key, ov.substr(eq + 1), error)) {
      throw error("unknown key '" + key + "' in section '" + section + "'");
    }
  }
  return o;
}

std::string run_options_to_yaml(const RunOptions& options) {
  RunOptions o = options;
  YAML::Emitter out;
  out << YAML::BeginMap;
  for_sections(o, [&](const char* name, auto&& visit) {
    out << YAML::Key << name << YAML::Value << YAML::BeginMap;
    visit([&](const char* field, auto& ref) {
      using T = std::decay_t<decltype(ref)>;
      out << YAML::Key << field << YAML::Value;
      if constexpr (std::is_same_v<T, bool>) {
        out << (ref ? "true" : "false");
      } else if constexpr (std::is_integral_v<T>) {
        out << static_cast<long long>(ref);
      } else {
        out << shortest(static_cast<double>(ref));
      }
    });
    out << YAML::EndMap;
  });
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace coseek::sim
