#pragma once
// Command-line options of navmap_replay.

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "config.hpp"
#include "navmap/matching/incremental_mapper.hpp"

namespace navmap_replay {

constexpr int kExitOk = 0, kExitRuntime = 1, kExitUsage = 2, kExitInput = 3, kExitStrict = 4;

struct Options {
  std::string log;
  navmap::MapperParams params;
  std::string trajectory, map_json, svg, report, config;
  bool strict = false, print_config = false;
  int progress = -1;  // -1: when stderr is a terminal
};

inline void Usage(FILE* f) {
  std::fprintf(f,
      "usage: navmap_replay LOG [--matcher segment-segment|segment-point|point-point]\n"
      "                     [--algorithm sef|lt|iepf] [--trajectory out.tum] [--map map.json]\n"
      "                     [--svg map.svg] [--report report.csv] [--config file]\n"
      "                     [--no-odometry] [--strict] [--progress|--no-progress] [--print-config]\n"
      "Builds the incremental polygonal navigation map of a CARMEN log (plain or .gz) or an MRPT\n"
      "rawlog: each scan is segmented, correlated with the map (Ceres, odometry prior) and merged.\n"
      "  --matcher       scan-to-map correlation (default segment-point)\n"
      "  --algorithm     segmenter (default iepf)\n"
      "  --trajectory    TUM file, one line per scan: stamp x y z qx qy qz qw (robot pose)\n"
      "  --map           the map as JSON (format in docs/map_format.md)\n"
      "  --svg           picture: map, seen-free area, trajectory and odometry\n"
      "  --report        CSV with per-scan timings, status, inliers and map size\n"
      "  --config        key = value file overriding parameters (see --print-config)\n"
      "  --no-odometry   ignore the log's odometry (constant-velocity prediction)\n"
      "  --strict        stop at the first corrupt record (exit 4)\n");
}

[[noreturn]] inline void UsageError(const std::string& what) {
  std::fprintf(stderr, "navmap_replay: error: %s\n", what.c_str());
  Usage(stderr);
  std::exit(kExitUsage);
}

inline Options ParseArgs(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) UsageError(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      Usage(stdout);
      std::exit(kExitOk);
    } else if (a == "--matcher") {
      const std::string name = value();
      const auto m = navmap::ParseMatcher(name);
      if (!m) UsageError("--matcher: unknown matcher '" + name + "'");
      o.params.correlator.matcher = *m;
    } else if (a == "--algorithm") {
      const std::string name = value();
      const auto alg = navmap::ParseAlgorithm(name);
      if (!alg) UsageError("--algorithm: unknown algorithm '" + name + "' (sef, lt or iepf)");
      o.params.segmenter.algorithm = *alg;
    } else if (a == "--trajectory") {
      o.trajectory = value();
    } else if (a == "--map") {
      o.map_json = value();
    } else if (a == "--svg") {
      o.svg = value();
    } else if (a == "--report") {
      o.report = value();
    } else if (a == "--config") {
      o.config = value();
    } else if (a == "--no-odometry") {
      o.params.use_odometry = false;
    } else if (a == "--strict") {
      o.strict = true;
    } else if (a == "--progress") {
      o.progress = 1;
    } else if (a == "--no-progress") {
      o.progress = 0;
    } else if (a == "--print-config") {
      o.print_config = true;
    } else if (!a.empty() && a[0] == '-') {
      UsageError("unknown option " + a);
    } else if (o.log.empty()) {
      o.log = a;
    } else {
      UsageError("more than one LOG given: " + o.log + ", " + a);
    }
  }
  if (o.log.empty() && !o.print_config) UsageError("no LOG given");
  if (o.progress < 0) o.progress = isatty(STDERR_FILENO) ? 1 : 0;
  return o;
}

}  // namespace navmap_replay
