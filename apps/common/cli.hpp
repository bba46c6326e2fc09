#pragma once
// Command-line parsing shared by the tools: walks argv, takes flag values, and turns every
// mistake into `tool: error: <what>`, the usage text on stderr and exit code 2.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/exit_codes.hpp"
#include "navmap/matching/correlator.hpp"
#include "navmap/segmentation/segmenter.hpp"

namespace navmap_apps {

/// The flags several tools share, each declared once; a tool takes the ones it has (Flag).
struct CommonFlags {
  std::string config;      ///< --config FILE: key = value parameters
  std::string map_json;    ///< --map FILE: the map as JSON
  std::string svg;         ///< --svg FILE: a picture
  std::string trajectory;  ///< --trajectory FILE: TUM poses
  bool strict = false;     ///< --strict: stop at the first corrupt record
  bool print_config = false;  ///< --print-config: print the effective parameters and exit
  int progress = -1;  ///< --progress 1, --no-progress 0; -1: when stderr is a terminal

  /// --progress when neither flag was given: whether stderr is a terminal.
  void ResolveProgress() {
    if (progress < 0) progress = isatty(STDERR_FILENO) ? 1 : 0;
  }
};

/// The shared flags, to combine with |.
enum Flag : unsigned {
  kStrictFlag = 1u << 0,
  kProgressFlag = 1u << 1,  ///< --progress and --no-progress
  kConfigFlag = 1u << 2,
  kPrintConfigFlag = 1u << 3,
  kMapFlag = 1u << 4,
  kSvgFlag = 1u << 5,
  kTrajectoryFlag = 1u << 6,
};

class ArgParser {
 public:
  using UsageFn = void (*)(FILE*);

  ArgParser(const char* tool, UsageFn usage, int argc, char** argv)
      : tool_(tool), usage_(usage), argc_(argc), argv_(argv) {}

  /// Moves to the next argument; false when there is none. `-h`/`--help` prints the usage and
  /// exits 0.
  bool Next() {
    if (++i_ >= argc_) return false;
    arg_ = argv_[i_];
    if (arg_ == "-h" || arg_ == "--help") {
      usage_(stdout);
      std::exit(0);
    }
    return true;
  }
  [[nodiscard]] const std::string& arg() const { return arg_; }
  [[nodiscard]] bool IsFlag() const { return !arg_.empty() && arg_[0] == '-'; }

  /// The value of the current flag (the next argument).
  std::string Value() {
    if (i_ + 1 >= argc_) Fail(arg_ + " needs a value");
    return argv_[++i_];
  }
  /// The value of the current flag as a finite number.
  double Number() {
    const std::string flag = arg_, text = Value();
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) {
      Fail(flag + ": not a number: '" + text + "'");
    }
    return v;
  }

  /// The value of the current flag as a segmenter name (sef, lt or iepf).
  navmap::Algorithm Algorithm() {
    const std::string flag = arg_, name = Value();
    const auto alg = navmap::ParseAlgorithm(name);
    if (!alg) Fail(flag + ": unknown algorithm '" + name + "' (sef, lt or iepf)");
    return *alg;
  }
  /// The value of the current flag as a matcher name.
  navmap::Matcher Matcher() {
    const std::string flag = arg_, name = Value();
    const auto m = navmap::ParseMatcher(name);
    if (!m) Fail(flag + ": unknown matcher '" + name + "'");
    return *m;
  }
  /// Takes the current argument if it is one of the shared flags in `which` (Flag bits);
  /// false if it is not one.
  bool Common(CommonFlags& f, unsigned which) {
    const auto has = [which](Flag flag) { return (which & flag) != 0; };
    std::string* value = has(kConfigFlag) && arg_ == "--config"           ? &f.config
                         : has(kMapFlag) && arg_ == "--map"                ? &f.map_json
                         : has(kSvgFlag) && arg_ == "--svg"                ? &f.svg
                         : has(kTrajectoryFlag) && arg_ == "--trajectory" ? &f.trajectory
                                                                           : nullptr;
    if (value != nullptr) {
      *value = Value();
    } else if (has(kStrictFlag) && arg_ == "--strict") {
      f.strict = true;
    } else if (has(kPrintConfigFlag) && arg_ == "--print-config") {
      f.print_config = true;
    } else if (has(kProgressFlag) && (arg_ == "--progress" || arg_ == "--no-progress")) {
      f.progress = arg_ == "--progress" ? 1 : 0;
    } else {
      return false;
    }
    return true;
  }

  /// The current argument, which no flag claimed, as the tool's one LOG: an unknown flag, or a
  /// second LOG, is an error.
  void TakeLog(std::string& log) const {
    if (IsFlag()) Fail("unknown option " + arg_);
    if (!log.empty()) Fail("more than one LOG given: " + log + ", " + arg_);
    log = arg_;
  }

  [[noreturn]] void Fail(const std::string& what) const {
    std::fprintf(stderr, "%s: error: %s\n", tool_, what.c_str());
    usage_(stderr);
    std::exit(kExitUsage);
  }

 private:
  const char* tool_;
  UsageFn usage_;
  int argc_;
  char** argv_;
  int i_ = 0;
  std::string arg_;
};

}  // namespace navmap_apps
