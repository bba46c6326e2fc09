#pragma once
// The summary of what a run skipped and why, and the effective configuration.

#include <cstdio>
#include <string>

#include "navmap/io/log_reader.hpp"
#include "navmap/segmentation/segmenter.hpp"
#include "options.hpp"

namespace navmap_segment {

inline void PrintSummary(FILE* f, const Options& opt, const navmap::SegmentationDiagnostics& d,
                         const navmap::io::ReadDiagnostics& r) {
  std::fprintf(f, "log: %s: %ld records, %ld scans, %ld odometry records\n", opt.log.c_str(),
               r.records, r.scans, r.odometry);
  for (const std::string& note : r.notes) std::fprintf(f, "  %s\n", note.c_str());
  if (r.corrupt > 0 || r.truncated) {
    std::fprintf(f, "skipped: %ld corrupt record(s)%s\n", r.corrupt,
                 r.truncated ? ", the log ends inside a record (truncated)" : "");
    for (const auto& m : r.messages) std::fprintf(f, "  %s\n", m.c_str());
    if (static_cast<long>(r.messages.size()) < r.corrupt) {
      std::fprintf(f, "  ... and %ld more\n", r.corrupt - static_cast<long>(r.messages.size()));
    }
  }
  for (const auto& [name, count] : r.ignored) {
    std::fprintf(f, "ignored: %ld %s record(s) (not laser or odometry)\n", count, name.c_str());
  }
  if (d.beams == 0) return;
  const auto& ib = d.invalid_beams;
  std::fprintf(f,
               "beams: %ld, invalid %ld (no return/max range %ld, NaN/inf %ld, <= 0 %ld, below "
               "min range %ld); a run of them ends a segment only across a gap beyond the "
               "Borges-Aldon bound\n",
               d.beams, ib.total(), ib.max_range, ib.not_finite, ib.non_positive, ib.below_min);
  std::fprintf(f,
               "segments: %ld kept of %ld candidates; dropped %ld with too few points and %ld too "
               "short (%ld points); %ld mixed-pixel end points trimmed\n",
               d.segments, d.candidates, d.dropped_few_points, d.dropped_short, d.points_dropped,
               d.points_trimmed);
}

inline void PrintOutputs(FILE* f, const Options& opt) {
  if (!opt.output.empty()) std::fprintf(f, "wrote segments: %s\n", opt.output.c_str());
  if (!opt.summary_json.empty()) std::fprintf(f, "wrote summary: %s\n", opt.summary_json.c_str());
  if (!opt.svg.empty()) std::fprintf(f, "wrote picture: %s\n", opt.svg.c_str());
}

}  // namespace navmap_segment
