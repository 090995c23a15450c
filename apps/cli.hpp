#pragma once
// The coseek command line: every subcommand lives in its own apps/cmd_*.cpp and registers itself
// with a static CommandRegistration, so adding a command touches no other file.
//
//   static const coseek::app::CommandRegistration kReg{
//       "scene validate", "Validate a scene file",
//       [](CLI::App& sub) -> coseek::app::RunFn {
//         auto file = std::make_shared<std::string>();
//         sub.add_option("FILE", *file, "scene file")->required();
//         return [file] { ...; return 0; };
//       }};
//
// A name with a space ("bench sensors") nests under its parent ("bench"), created on demand.
// Run functions return the exit code; they throw coseek::Error for bad input (exit 2) and any
// other exception for internal failures (exit 1).

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace coseek::app {

using RunFn = std::function<int()>;
using SetupFn = std::function<RunFn(CLI::App&)>;

struct CommandRegistration {
  CommandRegistration(std::string name, std::string description, SetupFn setup);
};

enum class Verbosity { kQuiet = 0, kNormal = 1, kVerbose = 2 };

// Global flags (--quiet / --verbose), valid once parsing is done.
[[nodiscard]] Verbosity verbosity();
// Informational output on stderr, silenced by --quiet.
void info(const std::string& line);
// Extra detail on stderr, shown with --verbose.
void detail(const std::string& line);
// One number formatted with a printf format ("%.1f s") for summary lines.
[[nodiscard]] std::string format_number(const char* fmt, double value);
// A number with a fixed count of decimals ("%.*f").
[[nodiscard]] std::string format_fixed(double value, int decimals);

// A progress bar on stderr when it is a terminal and not --quiet; silent otherwise.
class Progress {
 public:
  Progress(std::string label, std::size_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void update(std::size_t done);
  void finish();
  // A callback for library functions that report (done, total).
  [[nodiscard]] std::function<void(std::size_t, std::size_t)> callback();

 private:
  std::string label_;
  std::size_t total_;
  bool enabled_;
  bool finished_ = false;
  double start_s_;
  double last_draw_s_ = -1.0;
};

}  // namespace coseek::app
