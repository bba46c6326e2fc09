// navmap_replay: builds the incremental polygonal navigation map of a laser log and writes the
// trajectory (TUM), the map (JSON, SVG) and a per-scan report.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/progress.hpp"
#include "common/tool_main.hpp"
#include "navmap/eval/trajectory.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/map/map_io.hpp"
#include "navmap/matching/incremental_mapper.hpp"
#include "options.hpp"
#include "summary.hpp"

namespace navmap_replay {
namespace {

struct Outputs {
  std::unique_ptr<navmap::eval::TumWriter> tum;
  std::ofstream report;
  std::optional<navmap_apps::SummaryFile> summary;  ///< --summary-json, opened first
  std::vector<navmap::Pose2> trajectory, odometry;
  std::unique_ptr<navmap::LoopCloser> closer;  ///< unless --no-close-loops
  std::vector<double> stamps;                  ///< the TUM stamps, written after the closure
};

void OpenOutputs(const Options& opt, Outputs& out) {
  if (!opt.summary_json.empty()) out.summary.emplace(opt.summary_json);
  if (!opt.trajectory.empty()) out.tum = std::make_unique<navmap::eval::TumWriter>(opt.trajectory);
  if (!opt.report.empty()) {
    out.report.open(opt.report);
    if (!out.report) throw navmap::Error("cannot write " + opt.report);
    out.report << "index,stamp,prediction,status,inserted,segments,matches,inliers,iterations,"
                  "t_segment_ms,t_match_ms,t_map_ms,map_segments,scan_points,search,widened,"
                  "t_search_ms,surface_fraction\n";
  }
}

void WriteReportLine(std::ofstream& out, long index, const navmap::Scan& scan,
                     const navmap::StepResult& s, std::size_t map_segments) {
  const navmap::StepSearch& q = s.search;
  const char* search = !q.searched ? "none" : q.kept ? "kept" : "searched";
  const char* widened = !q.widened ? "none" : q.widened_kept ? "kept" : "tried";
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%ld,%.6f,%s,%s,%d,%d,%d,%d,%d,%.4f,%.4f,%.4f,%zu,%d,%s,%s,%.4f,%.4f\n", index,
                scan.stamp_s, navmap::ToString(s.prediction), navmap::StatusName(s),
                s.inserted ? 1 : 0, s.segments, s.match.matches, s.match.inliers,
                s.match.iterations, s.t_segment_ms, s.t_match_ms, s.t_map_ms, map_segments,
                s.match.scan_points, search, widened, s.t_search_ms, s.surface_fraction);
  out << buf;
}

bool HasValidBeam(const navmap::Scan& scan) {
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.valid(i)) return true;
  }
  return false;
}

// The trajectory's stamp of a scan: its own when it is finite and after the one before, else
// 1 us after the one before, so that the TUM output increases strictly (counted).
double TrajectoryStamp(double stamp_s, ReplayStats& stats) {
  double out = stamp_s;
  if (stats.last_stamp_s && !(std::isfinite(stamp_s) && stamp_s > *stats.last_stamp_s)) {
    out = *stats.last_stamp_s + 1e-6;
    ++stats.stamps_repaired;
  } else if (!std::isfinite(stamp_s)) {
    out = 0.0;
    ++stats.stamps_repaired;
  }
  stats.last_stamp_s = out;
  return out;
}

void ProcessScan(const navmap::Scan& scan, navmap::IncrementalMapper& mapper, Outputs& out,
                 ReplayStats& stats) {
  if (!scan.T_odom_robot) ++stats.without_odometry;
  if (!HasValidBeam(scan)) ++stats.empty_scans;
  const navmap::StepResult step = mapper.Process(scan);
  const double stamp_s = TrajectoryStamp(scan.stamp_s, stats);
  if (out.closer) {
    out.closer->Add(scan, step, &mapper.segments());
    out.stamps.push_back(stamp_s);
  } else if (out.tum) {
    out.tum->Write(stamp_s, step.T_map_robot);
  }
  if (out.report.is_open())
    WriteReportLine(out.report, stats.scans, scan, step, mapper.map().segments().size());
  out.trajectory.push_back(step.T_map_robot);
  if (scan.T_odom_robot) out.odometry.push_back(*scan.T_odom_robot);
  stats.Add(step);
}

void WriteMapOutputs(const Options& opt, const navmap::IncrementalMapper& mapper,
                     const navmap::NavMap& map, const Outputs& out) {
  if (!opt.map_json.empty()) navmap::SaveMap(map, opt.map_json);
  if (!opt.svg.empty()) {
    navmap::MapSvgOptions svg;
    svg.caption = "navmap_replay " + opt.log;
    const std::vector<navmap::Pose2> none;
    navmap::SaveMapSvg(map, opt.svg, out.trajectory,
                       mapper.params().use_odometry ? out.odometry : none, svg);
  }
}

int Replay(const Options& opt) {
  const auto start = std::chrono::steady_clock::now();
  navmap::io::ReaderOptions ro;
  ro.strict = opt.strict;
  ro.sensor = opt.sensor;
  ro.bag = opt.bag;
  ro.infer_scans = opt.infer_scans;
  auto reader = navmap::io::OpenLog(opt.log, ro);
  navmap::IncrementalMapper mapper(opt.params);
  Outputs out;
  OpenOutputs(opt, out);
  if (opt.loops.enabled) out.closer = std::make_unique<navmap::LoopCloser>(opt.params, opt.loops);
  ReplayStats stats;
  navmap_apps::Progress progress(opt.progress != 0);
  navmap::Scan scan;
  long index = 0;
  while (reader->Next(scan)) {
    ProcessScan(scan, mapper, out, stats);
    ++index;
    progress.Update(reader->progress(), index);
  }
  progress.Finish(index);
  if (out.closer) {
    stats.loops = navmap_apps::CloseLoops(*out.closer);
    out.trajectory = stats.loops->poses;
    for (std::size_t k = 0; out.tum && k < out.stamps.size(); ++k) {
      out.tum->Write(out.stamps[k], out.trajectory[k]);
    }
  }
  if (out.tum) out.tum->Close();
  const navmap::NavMap& map =
      stats.loops && stats.loops->map ? *stats.loops->map : mapper.map();
  WriteMapOutputs(opt, mapper, map, out);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  PrintSummary(stdout, opt.log, stats, reader->diagnostics(), reader->sensor_report(), map,
               wall_s);
  if (out.summary) {
    out.summary->Write(SummaryJson(opt.log, stats, reader->diagnostics(), reader->sensor_report(),
                                   map, wall_s));
  }
  for (const std::string* f :
       {&opt.trajectory, &opt.map_json, &opt.svg, &opt.report, &opt.summary_json}) {
    if (!f->empty()) std::printf("wrote %s\n", f->c_str());
  }
  return navmap_apps::kExitOk;
}

}  // namespace

int Run(int argc, char** argv) {
  Options opt = ParseArgs(argc, argv);
  navmap_apps::ConfigKeys keys;
  keys.Add("", opt.params);
  keys.Add("loops.", opt.loops);
  navmap_apps::AddMapperAliases(keys);
  navmap_apps::AddSensorKeys(keys, opt.sensor);
  if (!navmap_apps::Configure("navmap_replay", keys, opt, opt.params, opt.loops, opt.sensor)) {
    return navmap_apps::kExitOk;
  }
  return navmap_apps::StopAtFirstCorruptRecord(opt.strict, [&opt] { return Replay(opt); });
}

}  // namespace navmap_replay

int main(int argc, char** argv) {
  return navmap_apps::Main("navmap_replay", argc, argv, navmap_replay::Run);
}
