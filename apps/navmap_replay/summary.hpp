#pragma once
// What a replay met: per-scan times, statuses, predictions and everything skipped, and the
// final summary printed at the end.

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/json.hpp"
#include "common/loops.hpp"
#include "common/sensor_flags.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/matching/incremental_mapper.hpp"

namespace navmap_replay {

struct ReplayStats {
  long scans = 0;
  long stamps_repaired = 0;                 ///< trajectory stamps set 1 us after the one before
  std::optional<double> last_stamp_s;       ///< the last trajectory stamp
  long empty_scans = 0;                     ///< no valid beam: dead reckoning
  long without_odometry = 0;                ///< scans without odometry (constant velocity)
  std::map<std::string, long> statuses;     ///< match status per scan
  std::map<std::string, long> predictions;  ///< where the prediction came from
  long inserted = 0;
  std::vector<double> total_ms;   ///< segmentation + correlation + map update, per scan
  std::vector<double> search_ms;  ///< correlative searches, per scan that searched
  long searched = 0;              ///< scans whose prediction was uncertain (searched)
  long search_kept = 0;           ///< scans whose kept match the search seeded
  long search_exhausted = 0;      ///< searches stopped at their work bound
  long widened = 0;               ///< scans searched over the largest heading window too
  long widened_kept = 0;          ///< of them, scans whose kept match that search seeded
  std::optional<navmap_apps::ClosedLoops> loops;  ///< what loop closure did (none: off)

  void Add(const navmap::StepResult& s) {
    ++scans;
    ++predictions[navmap::ToString(s.prediction)];
    // The first scan has no match ("first"); it is counted only when it lay on no surface.
    if (const std::string status = navmap::StatusName(s); status != "first") ++statuses[status];
    inserted += s.inserted ? 1 : 0;
    total_ms.push_back(s.t_segment_ms + s.t_match_ms + s.t_map_ms);
    if (s.search.searched || s.search.widened) search_ms.push_back(s.t_search_ms);
    if (s.search.searched) {
      ++searched;
      search_kept += s.search.kept ? 1 : 0;
      search_exhausted += s.search.stats.exhausted ? 1 : 0;
    }
    widened += s.search.widened ? 1 : 0;
    widened_kept += s.search.widened_kept ? 1 : 0;
  }

  [[nodiscard]] double Percentile(double q) const { return Percentile(total_ms, q); }

  [[nodiscard]] static double Percentile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return v[k];
  }
};

/// How often the correlative searches ran, what they gave and what they cost.
inline void PrintSearch(FILE* f, const ReplayStats& s) {
  const double share =
      s.scans > 0 ? 100.0 * static_cast<double>(s.searched) / static_cast<double>(s.scans) : 0.0;
  std::fprintf(f, "correlative search (uncertain predictions): %ld of %ld scans (%.1f %%)",
               s.searched, s.scans, share);
  if (s.searched > 0) std::fprintf(f, ", its match kept on %ld", s.search_kept);
  if (s.search_exhausted > 0)
    std::fprintf(f, "; %ld stopped at the work bound", s.search_exhausted);
  std::fprintf(f, "\n");
  if (s.widened > 0) {
    std::fprintf(f,
                 "  widened to the largest heading window (every match unusable or weak): "
                 "%ld scans, its match kept on %ld\n",
                 s.widened, s.widened_kept);
  }
  if (!s.search_ms.empty()) {
    std::fprintf(f, "  search time per scan searched: median %.3f ms, p95 %.3f ms, max %.3f ms\n",
                 ReplayStats::Percentile(s.search_ms, 0.5),
                 ReplayStats::Percentile(s.search_ms, 0.95),
                 ReplayStats::Percentile(s.search_ms, 1.0));
  }
}

inline void PrintSummary(FILE* f, const std::string& log, const ReplayStats& s,
                         const navmap::io::ReadDiagnostics& r,
                         const navmap::io::SensorReport& sensor, const navmap::NavMap& map,
                         double wall_s) {
  std::fprintf(f, "log: %s: %ld records, %ld scans read, %ld odometry records\n", log.c_str(),
               r.records, r.scans, r.odometry);
  for (const std::string& note : r.notes) std::fprintf(f, "  %s\n", note.c_str());
  navmap_apps::PrintSensorReport(f, sensor);
  std::fprintf(f, "scans: %ld processed, %ld inserted into the map\n", s.scans, s.inserted);
  for (const auto& [k, n] : s.statuses) std::fprintf(f, "  match %s: %ld\n", k.c_str(), n);
  for (const auto& [k, n] : s.predictions) std::fprintf(f, "  prediction %s: %ld\n", k.c_str(), n);
  PrintSearch(f, s);
  navmap_apps::PrintLoops(f, s.loops, "--no-close-loops",
                          "the trajectory and the map are the corrected ones");
  if (s.without_odometry > 0) {
    std::fprintf(f, "without odometry: %ld scans (predicted with constant velocity)\n",
                 s.without_odometry);
  }
  if (s.empty_scans > 0)
    std::fprintf(f, "empty scans (no valid beam): %ld, dead reckoning\n", s.empty_scans);
  if (s.stamps_repaired > 0) {
    std::fprintf(f,
                 "trajectory stamps: %ld of %ld scans had a stamp not after the one before (or not "
                 "finite): written 1 us after it, so that the stamps increase; odometry steps "
                 "without a usable time are judged by their length, not by a speed\n",
                 s.stamps_repaired, s.scans);
  }
  if (r.corrupt > 0 || r.truncated) {
    std::fprintf(f, "skipped: %ld corrupt record(s)%s\n", r.corrupt,
                 r.truncated ? ", the log ends inside a record (truncated)" : "");
    for (const auto& m : r.messages) std::fprintf(f, "  %s\n", m.c_str());
  }
  for (const auto& [name, count] : r.ignored) {
    std::fprintf(f, "ignored: %ld %s record(s) (not laser or odometry)\n", count, name.c_str());
  }
  std::fprintf(f,
               "time per scan (segmentation + correlation + map update): median %.3f ms, "
               "p95 %.3f ms, p99 %.3f ms, max %.3f ms; wall time %.2f s\n",
               s.Percentile(0.5), s.Percentile(0.95), s.Percentile(0.99), s.Percentile(1.0),
               wall_s);
  std::fprintf(f, "map: %zu segments, %zu points, %zu polygons, %.1f KiB\n", map.segments().size(),
               map.num_points(), map.Polygons().size(),
               static_cast<double>(map.MemoryBytes()) / 1024.0);
}

/// The summary as one JSON object (--summary-json): the same facts as PrintSummary, for scripts.
inline std::string SummaryJson(const std::string& log, const ReplayStats& s,
                               const navmap::io::ReadDiagnostics& r,
                               const navmap::io::SensorReport& sensor, const navmap::NavMap& map,
                               double wall_s) {
  using navmap_apps::JsonNumber;
  using navmap_apps::JsonString;
  using navmap_apps::JsonStringArray;
  const auto counts = [](const std::map<std::string, long>& m) {
    std::string out;
    for (const auto& [k, n] : m)
      out += (out.empty() ? "" : ", ") + JsonString(k) + ": " + std::to_string(n);
    return "{" + out + "}";
  };
  const auto n = [](long v) { return std::to_string(v); };
  return "{\"log\": " + JsonString(log) + ", \"records\": " + n(r.records) +
         ", \"scans_read\": " + n(r.scans) + ", \"odometry_records\": " + n(r.odometry) +
         ", \"log_notes\": " + JsonStringArray(r.notes) +
         ", \"sensor\": " + navmap_apps::SensorReportJson(sensor) + ", \"scans\": " + n(s.scans) +
         ", \"inserted\": " + n(s.inserted) + ", \"match\": " + counts(s.statuses) +
         ", \"prediction\": " + counts(s.predictions) +
         ", \"search\": {\"searched\": " + n(s.searched) + ", \"kept\": " + n(s.search_kept) +
         ", \"stopped_at_work_bound\": " + n(s.search_exhausted) +
         ", \"widened\": " + n(s.widened) + ", \"widened_kept\": " + n(s.widened_kept) +
         ", \"median_ms\": " +
         (s.search_ms.empty() ? "null" : JsonNumber(ReplayStats::Percentile(s.search_ms, 0.5))) +
         "}, \"loops\": " + navmap_apps::LoopsJson(s.loops) +
         ", \"without_odometry\": " + n(s.without_odometry) +
         ", \"empty_scans\": " + n(s.empty_scans) +
         ", \"stamps_repaired\": " + n(s.stamps_repaired) +
         ", \"skipped\": {\"corrupt\": " + n(r.corrupt) +
         ", \"truncated\": " + (r.truncated ? "true" : "false") +
         ", \"messages\": " + JsonStringArray(r.messages) +
         "}, \"ignored\": " + counts(r.ignored) +
         ", \"time_per_scan_ms\": {\"median\": " + JsonNumber(s.Percentile(0.5)) +
         ", \"p95\": " + JsonNumber(s.Percentile(0.95)) +
         ", \"p99\": " + JsonNumber(s.Percentile(0.99)) +
         ", \"max\": " + JsonNumber(s.Percentile(1.0)) + "}, \"wall_s\": " + JsonNumber(wall_s) +
         ", \"map\": {\"segments\": " + std::to_string(map.segments().size()) +
         ", \"points\": " + std::to_string(map.num_points()) +
         ", \"polygons\": " + std::to_string(map.Polygons().size()) +
         ", \"visibility_polygons\": " + std::to_string(map.num_visibility_polygons()) +
         ", \"bytes\": " + std::to_string(map.MemoryBytes()) + "}}\n";
}

}  // namespace navmap_replay
