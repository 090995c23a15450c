#include "cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "coseek/core/error.hpp"

namespace coseek::app {
namespace {

struct Entry {
  std::string name;
  std::string description;
  SetupFn setup;
};

std::vector<Entry>& registry() {
  static std::vector<Entry> entries;
  return entries;
}

Verbosity g_verbosity = Verbosity::kNormal;

double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::vector<std::string> split_words(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ' ') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// Descriptions of parent commands that only group others.
std::string group_description(const std::string& name) {
  if (name == "bench") return "Measure speed (prints JSON)";
  if (name == "scene") return "Validate, render and generate scene files";
  if (name == "experiment") return "Run trials x conditions with statistics";
  return "Commands for " + name;
}

}  // namespace

CommandRegistration::CommandRegistration(std::string name, std::string description, SetupFn setup) {
  registry().push_back({std::move(name), std::move(description), std::move(setup)});
}

Verbosity verbosity() { return g_verbosity; }

std::string format_number(const char* fmt, double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, value);
  return buf;
}

std::string format_fixed(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, value);
  return buf;
}

void info(const std::string& line) {
  if (g_verbosity != Verbosity::kQuiet) std::cerr << line << '\n';
}
void detail(const std::string& line) {
  if (g_verbosity == Verbosity::kVerbose) std::cerr << line << '\n';
}

Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)),
      total_(total),
      enabled_(g_verbosity != Verbosity::kQuiet && ::isatty(STDERR_FILENO) == 1),
      start_s_(now_s()) {}

Progress::~Progress() { finish(); }

void Progress::update(std::size_t done) {
  if (!enabled_ || finished_) return;
  const double t = now_s();
  if (done < total_ && t - last_draw_s_ < 0.1) return;
  last_draw_s_ = t;
  const double frac = total_ == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total_);
  const int width = 30;
  const int filled = static_cast<int>(frac * width + 0.5);
  const double elapsed = t - start_s_;
  const double eta = frac > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
  std::fprintf(stderr, "\r%s [%s%s] %zu/%zu %3.0f%% %5.1fs ETA %5.1fs", label_.c_str(),
               std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total_,
               frac * 100.0, elapsed, eta);
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  std::fprintf(stderr, "\n");
}

std::function<void(std::size_t, std::size_t)> Progress::callback() {
  return [this](std::size_t done, std::size_t total) {
    total_ = total;
    update(done);
  };
}

// A command word that names no command ("coseek frobnicate", "coseek bench frob"): CLI11 would
// only say that a subcommand is required. Returns the message, or nothing when the words are known.
std::optional<std::string> unknown_command(CLI::App& app, int argc, char** argv) {
  CLI::App* node = &app;
  std::string path;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') {
      if (node == &app) continue;  // global flags before the command
      return std::nullopt;         // the command's own options: CLI11 checks them
    }
    const std::vector<CLI::App*> subs = node->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty()) return std::nullopt;  // a command's positional argument
    CLI::App* next = nullptr;
    std::string known;
    for (CLI::App* s : subs) {
      if (s->get_name() == word) next = s;
      known += (known.empty() ? "" : ", ") + s->get_name();
    }
    if (next == nullptr) return "unknown command '" + path + word + "' (commands: " + known + ")";
    node = next;
    path += word + " ";
  }
  return std::nullopt;
}

// Every unsigned option refuses a negative value (CLI11 would wrap -1 to the largest value).
void refuse_negative_unsigned(CLI::App& app) {
  for (CLI::Option* o : app.get_options()) {
    if (o->get_type_name().rfind("UINT", 0) != 0) continue;
    o->check(CLI::Validator(
        [](std::string& value) {
          return !value.empty() && value[0] == '-' ? "must not be negative, got " + value
                                                   : std::string();
        },
        "", "non-negative"));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    refuse_negative_unsigned(*sub);
}

// Builds the CLI11 tree from the registry, parses, runs the chosen command. Exit codes: 0 success,
// 2 bad input or arguments, 1 internal failure.
int run_main(int argc, char** argv) {
  CLI::App app{"coseek: human-robot collaborative object search in unknown indoor environments"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Show help for every subcommand");
  bool quiet = false, verbose = false;
  app.add_flag("-q,--quiet", quiet, "Print nothing but results and errors");
  app.add_flag("-v,--verbose", verbose, "Print more detail");
  app.fallthrough();

  std::map<std::string, CLI::App*> nodes;
  std::vector<std::pair<CLI::App*, RunFn>> runs;
  auto node_for = [&](const std::vector<std::string>& path, const std::string& description) {
    CLI::App* parent = &app;
    std::string key;
    for (std::size_t i = 0; i < path.size(); ++i) {
      key += (i ? " " : "") + path[i];
      auto it = nodes.find(key);
      if (it == nodes.end()) {
        const bool leaf = i + 1 == path.size();
        CLI::App* sub =
            parent->add_subcommand(path[i], leaf ? description : group_description(key));
        sub->fallthrough();
        it = nodes.emplace(key, sub).first;
      } else if (i + 1 == path.size()) {
        it->second->description(description);
      }
      parent = it->second;
    }
    return parent;
  };
  // Sorted by name so --help lists commands the same way whatever the link order.
  std::vector<Entry> entries = registry();
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.name < b.name; });
  for (const Entry& e : entries) {
    CLI::App* sub = node_for(split_words(e.name), e.description);
    runs.emplace_back(sub, e.setup(*sub));
  }
  // Groups need one of their subcommands.
  for (auto& [key, sub] : nodes) {
    bool has_run = false;
    for (auto& r : runs) has_run |= r.first == sub;
    if (!has_run) sub->require_subcommand(1);
  }

  refuse_negative_unsigned(app);
  if (const std::optional<std::string> unknown = unknown_command(app, argc, argv)) {
    std::cerr << "coseek: error: " << *unknown << "\n(run with --help for usage)\n";
    return 2;
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "coseek: error: " << e.what() << "\n(run with --help for usage)\n";
    return 2;
  }
  g_verbosity = quiet ? Verbosity::kQuiet : verbose ? Verbosity::kVerbose : Verbosity::kNormal;

  for (auto& [sub, run] : runs) {
    if (!sub->parsed()) continue;
    // The deepest parsed command wins ("bench sensors" rather than "bench").
    bool child_parsed = false;
    for (CLI::App* c : sub->get_subcommands()) child_parsed |= c->parsed();
    if (child_parsed) continue;
    try {
      return run();
    } catch (const coseek::Error& e) {
      std::cerr << "coseek: error: " << e.what() << '\n';
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "coseek: internal error: " << e.what() << '\n';
      return 1;
    }
  }
  std::cerr << "coseek: error: no command given (run with --help for usage)\n";
  return 2;
}

}  // namespace coseek::app
