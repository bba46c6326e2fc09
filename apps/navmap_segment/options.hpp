#pragma once
// Command-line options of navmap_segment.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/io/svg.hpp"
#include "common/cli.hpp"
#include "common/mapper_config.hpp"
#include "common/sensor_flags.hpp"
#include "navmap/segmentation/segmenter.hpp"

namespace navmap_segment {

using navmap::Algorithm;
using navmap::Scan;
using navmap::SegmentationResult;

/// The shared flags navmap_segment has.
constexpr unsigned kCommonFlags = navmap_apps::kStrictFlag | navmap_apps::kProgressFlag |
                                  navmap_apps::kConfigFlag | navmap_apps::kPrintConfigFlag |
                                  navmap_apps::kSvgFlag;

struct Options : navmap_apps::CommonFlags {
  std::string log;
  navmap::SegmenterParams params;
  navmap::io::SensorOverrides sensor;
  navmap::io::BagOptions bag;  ///< ROS bags: topics and frames
  int infer_scans = navmap::io::ReaderOptions{}.infer_scans;  ///< --infer-scans
  std::string output, summary_json;
  bool sweep = false;
};

inline void Usage(FILE* f) {
  std::fprintf(f,
      "usage: navmap_segment LOG [--algorithm sef|lt|iepf] [--threshold-m T]\n"
      "                      [--threshold-per-m K] [--output segments.jsonl]\n"
      "                      [--summary-json summary.json] [--svg picture.svg] [--sweep]\n"
      "                      [--strict] [--progress|--no-progress] [--config FILE]\n"
      "                      [--print-config]\n"
      "                      [--max-range-m M] [--min-range-m M] [--range-noise-m S]\n"
      "                      [--range-noise-per-m G] [--sensor-pose X,Y,YAW] [--fov-deg F]\n"
      "                      [--infer-scans N] [--scan-topic T]\n"
      "                      [--odom-topic T] [--odom-frame F] [--base-frame F] [--laser-frame F]\n"
      "LOG is a CARMEN log (plain or .gz), an MRPT rawlog or a ROS bag (ROS 1 .bag; ROS 2\n"
      "directory, .db3 or .mcap), detected from the content.\n"
      "  --algorithm       segmenter (default iepf)\n"
      "  --threshold-m     main threshold at range 0 [m]: SEF range jump, LT/IEPF distance;\n"
      "                    given, it is used as is (no 3-sigma noise floor)\n"
      "  --threshold-per-m growth of that threshold per metre of range [m/m]\n"
      "  --output          JSON Lines, one line per scan, sensor frame, metres\n"
      "  --summary-json    the table row as one JSON object\n"
      "  --svg             picture of all segmented scans placed by odometry\n"
      "  --sweep           vary the threshold (x0.5 .. x2) and report segment-count stability\n"
      "  --strict          stop at the first corrupt record (exit 4)\n"
      "  --config          key = value file of segmenter and sensor parameters (see --print-config)\n"
      "  --print-config    print the effective parameters, defaults included, and exit\n");
  std::fputs(navmap_apps::SensorFlagsUsage(), f);
  std::fputs(navmap_apps::BagFlagsUsage(), f);
}

inline void SetThresholdSlope(navmap::SegmenterParams& p, double k) {
  switch (p.algorithm) {
    case Algorithm::kSef: p.sef.jump.per_range = k; break;
    case Algorithm::kLt: p.lt.distance.per_range = k; break;
    case Algorithm::kIepf: p.iepf.distance.per_range = p.iepf.merge_distance.per_range = k; break;
  }
}

inline Options ParseArgs(int argc, char** argv) {
  Options o;
  double threshold = -1.0, slope = -1.0;
  navmap_apps::ArgParser args("navmap_segment", Usage, argc, argv);
  while (args.Next()) {
    const std::string& a = args.arg();
    if (a == "--algorithm") {
      o.params.algorithm = args.Algorithm();
    } else if (a == "--threshold-m") {
      threshold = args.Number();
    } else if (a == "--threshold-per-m") {
      slope = args.Number();
    } else if (a == "--output") {
      o.output = args.Value();
    } else if (a == "--summary-json") {
      o.summary_json = args.Value();
    } else if (a == "--sweep") {
      o.sweep = true;
    } else if (args.Common(o, kCommonFlags)) {
    } else if (navmap_apps::TakeSensorFlag(args, o.sensor)) {
    } else if (navmap_apps::TakeInferScansFlag(args, o.infer_scans)) {
    } else if (navmap_apps::TakeBagFlag(args, o.bag)) {
    } else {
      args.TakeLog(o.log);
    }
  }
  if (o.log.empty() && !o.print_config) args.Fail("no LOG given");
  if (threshold >= 0.0) o.params.set_main_threshold_m(threshold);
  if (slope >= 0.0) SetThresholdSlope(o.params, slope);
  o.ResolveProgress();
  return o;
}

}  // namespace navmap_segment

