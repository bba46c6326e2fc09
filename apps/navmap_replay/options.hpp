#pragma once
// Command-line options of navmap_replay.

#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/cli.hpp"
#include "common/mapper_config.hpp"
#include "common/sensor_flags.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "navmap/matching/loop_closure.hpp"

namespace navmap_replay {

/// The shared flags navmap_replay has.
constexpr unsigned kCommonFlags = navmap_apps::kStrictFlag | navmap_apps::kProgressFlag |
                                  navmap_apps::kConfigFlag | navmap_apps::kPrintConfigFlag |
                                  navmap_apps::kMapFlag | navmap_apps::kSvgFlag |
                                  navmap_apps::kTrajectoryFlag;

struct Options : navmap_apps::CommonFlags {
  std::string log;
  navmap::MapperParams params;
  navmap::LoopClosureParams loops;  ///< --no-close-loops, and the --config keys loops.*
  navmap::io::SensorOverrides sensor;
  navmap::io::BagOptions bag;  ///< ROS bags: topics and frames
  int infer_scans = navmap::io::ReaderOptions{}.infer_scans;  ///< --infer-scans
  std::string report;
  std::string summary_json;  ///< the summary as JSON, written at the end
};

inline void Usage(FILE* f) {
  std::fprintf(f,
      "usage: navmap_replay LOG [--matcher segment-segment|segment-point|point-point]\n"
      "                     [--algorithm sef|lt|iepf] [--trajectory out.tum] [--map map.json]\n"
      "                     [--svg map.svg] [--report report.csv] [--summary-json s.json]\n"
      "                     [--config file]\n"
      "                     [--no-close-loops] [--no-odometry] [--strict]\n"
      "                     [--progress|--no-progress] [--print-config]\n"
      "                     [--max-range-m M] [--min-range-m M] [--range-noise-m S]\n"
      "                     [--range-noise-per-m G] [--sensor-pose X,Y,YAW] [--fov-deg F]\n"
      "                     [--infer-scans N] [--scan-topic T]\n"
      "                     [--odom-topic T] [--odom-frame F] [--base-frame F] [--laser-frame F]\n"
      "Builds the incremental polygonal navigation map of a CARMEN log (plain or .gz), an MRPT\n"
      "rawlog or a ROS bag (ROS 1 .bag; ROS 2 directory, .db3 or .mcap): each scan is segmented,\n"
      "correlated with the map (Ceres, odometry prior) and merged.\n"
      "  --matcher       scan-to-map correlation (default segment-point)\n"
      "  --algorithm     segmenter (default iepf)\n"
      "  --trajectory    TUM file, one line per scan: stamp x y z qx qy qz qw (robot pose)\n"
      "  --map           the map as JSON (format in docs/map_format.md)\n"
      "  --svg           picture: map, seen-free area, trajectory and odometry\n"
      "  --report        CSV with per-scan timings, status, inliers and map size\n"
      "  --summary-json  the summary as JSON: sensor model and sources, stamps, matches, skips,\n"
      "                  times, map size\n"
      "  --config        key = value file overriding parameters (see --print-config)\n"
      "  --no-close-loops  keep the tracked poses (by default, at the end of the log, the\n"
      "                  scans where the robot came back are matched with the earlier ones,\n"
      "                  and a pose graph corrects the trajectory and the map)\n"
      "  --no-odometry   ignore the log's odometry (constant-velocity prediction)\n"
      "  --strict        stop at the first corrupt record (exit 4)\n");
  std::fputs(navmap_apps::SensorFlagsUsage(), f);
  std::fputs(navmap_apps::BagFlagsUsage(), f);
}

inline Options ParseArgs(int argc, char** argv) {
  Options o;
  navmap_apps::ArgParser args("navmap_replay", Usage, argc, argv);
  while (args.Next()) {
    const std::string& a = args.arg();
    if (a == "--matcher") {
      o.params.correlator.matcher = args.Matcher();
    } else if (a == "--algorithm") {
      o.params.segmenter.algorithm = args.Algorithm();
    } else if (a == "--report") {
      o.report = args.Value();
    } else if (a == "--summary-json") {
      o.summary_json = args.Value();
    } else if (a == "--no-close-loops") {
      o.loops.enabled = false;
    } else if (a == "--no-odometry") {
      o.params.use_odometry = false;
    } else if (args.Common(o, kCommonFlags)) {
    } else if (navmap_apps::TakeSensorFlag(args, o.sensor)) {
    } else if (navmap_apps::TakeInferScansFlag(args, o.infer_scans)) {
    } else if (navmap_apps::TakeBagFlag(args, o.bag)) {
    } else {
      args.TakeLog(o.log);
    }
  }
  if (o.log.empty() && !o.print_config) args.Fail("no LOG given");
  o.ResolveProgress();
  return o;
}

}  // namespace navmap_replay
