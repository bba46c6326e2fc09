// navmap_segment: segments every scan of a laser log with SEF, LT or IEPF and prints the
// paper's table row: T; t_pre, t_seg, t_post, t_total (ms per scan); s_min, s_mean, s_max
// (segments per scan); d_mean, d_max (cm).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "navmap/io/log_reader.hpp"
#include "navmap/io/svg.hpp"
#include "navmap/segmentation/segmenter.hpp"
#include "options.hpp"
#include "common/progress.hpp"
#include "common/tool_main.hpp"
#include "report.hpp"

namespace navmap_segment {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

/// The paper's table row, accumulated over the scans of one run.
struct TableRow {
  long scans = 0;
  double t_pre_ms = 0, t_seg_ms = 0, t_post_ms = 0;
  long s_min = 0, s_max = 0, s_sum = 0;
  double d_mean_sum_m = 0, d_max_sum_m = 0;
  navmap::SegmentationDiagnostics diag;

  void Add(const navmap::SegmentationResult& r) {
    const long n = static_cast<long>(r.segments.size());
    s_min = scans == 0 ? n : std::min(s_min, n);
    s_max = std::max(s_max, n);
    s_sum += n;
    double sum = 0, worst = 0;
    long points = 0;
    for (const auto& s : r.segments) {
      sum += s.mean_residual_m * s.num_points;
      points += s.num_points;
      worst = std::max(worst, s.max_residual_m);
    }
    d_mean_sum_m += points > 0 ? sum / static_cast<double>(points) : 0.0;
    d_max_sum_m += worst;
    diag += r.diagnostics;
    ++scans;
  }
  [[nodiscard]] double PerScan(double v) const { return scans > 0 ? v / static_cast<double>(scans) : 0.0; }
  [[nodiscard]] double s_mean() const { return PerScan(static_cast<double>(s_sum)); }
};

void WriteJsonLine(std::ofstream& out, long index, const navmap::Scan& scan,
                   const navmap::SegmentationResult& r) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "{\"index\": %ld, \"stamp\": %.6f, \"segments\": [", index,
                scan.stamp_s);
  out << buf;
  for (std::size_t i = 0; i < r.segments.size(); ++i) {
    const auto& s = r.segments[i];
    std::snprintf(buf, sizeof buf, "%s{\"start\": [%.4f, %.4f], \"end\": [%.4f, %.4f], \"points\": %d}",
                  i ? ", " : "", s.start.x(), s.start.y(), s.end.x(), s.end.y(), s.num_points);
    out << buf;
  }
  out << "]}\n";
}

/// Segments of every scan placed by odometry (or in the sensor frame without it).
class Picture {
 public:
  void Add(const navmap::Scan& scan, const navmap::SegmentationResult& r) {
    const navmap::Pose2 T_odom_sensor =
        scan.T_odom_robot ? *scan.T_odom_robot * scan.T_robot_sensor : navmap::Pose2();
    if (scan.T_odom_robot) trajectory_.push_back(T_odom_sensor.translation());
    for (const auto& s : r.segments) {
      svg_.Line(T_odom_sensor * s.start, T_odom_sensor * s.end,
                "stroke:#1f5fbf;stroke-width:1;stroke-opacity:0.35");
    }
  }
  void Save(const std::string& path, const std::string& caption) {
    if (trajectory_.size() > 1) svg_.Polyline(trajectory_, "stroke:#d04020;stroke-width:1.5");
    svg_.Caption(caption);
    svg_.Save(path);
  }

 private:
  navmap::io::SvgWriter svg_;
  std::vector<Eigen::Vector2d> trajectory_;
};

struct RunOutputs {
  std::ofstream* jsonl = nullptr;
  Picture* picture = nullptr;
};

/// Reads the whole log once with `params`; returns the table row.
TableRow RunOnce(const Options& opt, const navmap::SegmenterParams& params, RunOutputs out,
                 navmap::io::ReadDiagnostics& read_diag, navmap::io::SensorReport& sensor) {
  navmap::io::ReaderOptions ro;
  ro.strict = opt.strict;
  ro.sensor = opt.sensor;
  ro.bag = opt.bag;
  ro.infer_scans = opt.infer_scans;
  auto reader = navmap::io::OpenLog(opt.log, ro);
  navmap::Segmenter segmenter(params);
  navmap::Scan scan;
  navmap::SegmentationResult result;
  std::vector<navmap::BeamRange> ranges;
  TableRow row;
  navmap_apps::Progress progress(opt.progress != 0);
  while (reader->Next(scan)) {
    const auto t0 = Clock::now();
    const navmap::ScanPoints& pts = segmenter.Preprocess(scan);
    const auto t1 = Clock::now();
    segmenter.FindRanges(pts, ranges);
    const auto t2 = Clock::now();
    segmenter.Refit(pts, ranges, result);
    const auto t3 = Clock::now();
    row.t_pre_ms += Ms(t1 - t0);
    row.t_seg_ms += Ms(t2 - t1);
    row.t_post_ms += Ms(t3 - t2);
    if (out.jsonl) WriteJsonLine(*out.jsonl, row.scans, scan, result);
    if (out.picture) out.picture->Add(scan, result);
    row.Add(result);
    progress.Update(reader->progress(), row.scans);
  }
  progress.Finish(row.scans);
  read_diag = reader->diagnostics();
  sensor = reader->sensor_report();
  return row;
}

void PrintRow(const char* alg, double threshold_m, const TableRow& r) {
  const double total = r.t_pre_ms + r.t_seg_ms + r.t_post_ms;
  std::printf("%-5s %6.3f  %8.4f %8.4f %8.4f %8.4f  %5ld %7.2f %5ld  %6.2f %6.2f\n", alg,
              threshold_m, r.PerScan(r.t_pre_ms), r.PerScan(r.t_seg_ms), r.PerScan(r.t_post_ms),
              r.PerScan(total), r.s_min, r.s_mean(), r.s_max, 100.0 * r.PerScan(r.d_mean_sum_m),
              100.0 * r.PerScan(r.d_max_sum_m));
}

void PrintHeader() {
  std::printf("%-5s %6s  %8s %8s %8s %8s  %5s %7s %5s  %6s %6s\n", "alg", "T[m]", "t_pre", "t_seg",
              "t_post", "t_total", "s_min", "s_mean", "s_max", "d_mean", "d_max");
  std::printf("%-5s %6s  %8s %8s %8s %8s  %5s %7s %5s  %6s %6s\n", "", "", "[ms]", "[ms]", "[ms]",
              "[ms]", "", "", "", "[cm]", "[cm]");
}

std::string SummaryJson(const char* alg, double threshold_m, const TableRow& r,
                        const navmap::io::SensorReport& sensor) {
  const double total = r.t_pre_ms + r.t_seg_ms + r.t_post_ms;
  char buf[768];
  std::snprintf(buf, sizeof buf,
                "{\"algorithm\": \"%s\", \"threshold_m\": %.6g, \"scans\": %ld, \"t_pre_ms\": %.6f, "
                "\"t_seg_ms\": %.6f, \"t_post_ms\": %.6f, \"t_total_ms\": %.6f, \"s_min\": %ld, "
                "\"s_mean\": %.4f, \"s_max\": %ld, \"d_mean_cm\": %.4f, \"d_max_cm\": %.4f, "
                "\"sensor\": ",
                alg, threshold_m, r.scans, r.PerScan(r.t_pre_ms), r.PerScan(r.t_seg_ms),
                r.PerScan(r.t_post_ms), r.PerScan(total), r.s_min, r.s_mean(), r.s_max,
                100.0 * r.PerScan(r.d_mean_sum_m), 100.0 * r.PerScan(r.d_max_sum_m));
  return buf + navmap_apps::SensorReportJson(sensor) + "}\n";
}

}  // namespace

int RunMain(const Options& opt) {
  std::ofstream jsonl;
  if (!opt.output.empty()) {
    jsonl.open(opt.output);
    if (!jsonl) throw navmap::Error("cannot write " + opt.output);
  }
  // Opened now, as navmap_replay's and navmap_live's: a path that cannot be written fails at
  // once, not after the whole log.
  std::optional<navmap_apps::SummaryFile> summary_json;
  if (!opt.summary_json.empty()) summary_json.emplace(opt.summary_json);
  Picture picture;
  RunOutputs outputs{opt.output.empty() ? nullptr : &jsonl, opt.svg.empty() ? nullptr : &picture};
  navmap::io::ReadDiagnostics read_diag;
  navmap::io::SensorReport sensor;
  const TableRow row = RunOnce(opt, opt.params, outputs, read_diag, sensor);
  const char* alg = navmap::ToString(opt.params.algorithm);
  const double t = opt.params.main_threshold_m();
  PrintHeader();
  PrintRow(alg, t, row);
  PrintSummary(stdout, opt, row.diag, read_diag);
  navmap_apps::PrintSensorReport(stdout, sensor);
  if (summary_json) summary_json->Write(SummaryJson(alg, t, row, sensor));
  if (!opt.svg.empty()) {
    char caption[200];
    std::snprintf(caption, sizeof caption, "navmap_segment %s T=%.3f m: %ld scans, %.1f segments/scan",
                  alg, t, row.scans, row.s_mean());
    picture.Save(opt.svg, caption);
  }
  if (jsonl.is_open()) {
    jsonl.close();
    if (!jsonl) throw navmap::Error("cannot write " + opt.output);
  }
  PrintOutputs(stdout, opt);
  return navmap_apps::kExitOk;
}

int RunSweep(const Options& opt) {
  const double base = opt.params.main_threshold_m();
  const double factors[] = {0.5, 0.75, 1.0, 1.5, 2.0};
  std::vector<double> means;
  PrintHeader();
  navmap::io::ReadDiagnostics read_diag;
  navmap::io::SensorReport sensor;
  Options quiet = opt;
  quiet.progress = 0;
  for (double f : factors) {
    navmap::SegmenterParams p = opt.params;
    p.set_main_threshold_m(base * f);
    const TableRow row = RunOnce(quiet, p, RunOutputs{}, read_diag, sensor);
    PrintRow(navmap::ToString(p.algorithm), base * f, row);
    means.push_back(row.s_mean());
  }
  double mean = 0, var = 0;
  for (double m : means) mean += m / static_cast<double>(means.size());
  for (double m : means) var += (m - mean) * (m - mean) / static_cast<double>(means.size());
  std::printf("stability: s_mean varies by %.1f%% (coefficient of variation) over T x0.5 .. x2; "
              "s_mean(x2) / s_mean(x0.5) = %.2f\n",
              mean > 0 ? 100.0 * std::sqrt(var) / mean : 0.0,
              means.front() > 0 ? means.back() / means.front() : 0.0);
  PrintSummary(stdout, opt, navmap::SegmentationDiagnostics{}, read_diag);
  navmap_apps::PrintSensorReport(stdout, sensor);
  return navmap_apps::kExitOk;
}

int Run(int argc, char** argv) {
  Options opt = ParseArgs(argc, argv);
  navmap_apps::ConfigKeys keys;
  keys.Add("segmenter.", opt.params);
  navmap_apps::AddSensorKeys(keys, opt.sensor);
  if (!navmap_apps::Configure("navmap_segment", keys, opt, opt.params, opt.sensor)) {
    return navmap_apps::kExitOk;
  }
  return navmap_apps::StopAtFirstCorruptRecord(
      opt.strict, [&opt] { return opt.sweep ? RunSweep(opt) : RunMain(opt); });
}

}  // namespace navmap_segment

int main(int argc, char** argv) {
  return navmap_apps::Main("navmap_segment", argc, argv, navmap_segment::Run);
}
