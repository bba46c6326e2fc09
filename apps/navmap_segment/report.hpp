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

inline void PrintThreshold(FILE* f, const char* name, const navmap::RangeThreshold& t) {
  std::fprintf(f, "  %s: base_m %.6g, per_range %.6g, noise_sigmas %.6g\n", name, t.base_m,
               t.per_range, t.noise_sigmas);
}
inline void PrintBreakpoint(FILE* f, const navmap::BreakpointParams& b) {
  std::fprintf(f, "  breakpoint: enabled %d, lambda_rad %.6g, sigma_m %.6g (0: sensor's)\n",
               b.enabled ? 1 : 0, b.lambda_rad, b.sigma_m);
}
inline void PrintPost(FILE* f, const navmap::PostParams& p) {
  std::fprintf(f, "  post: min_points %d, min_length_m %.6g, trim_mixed_pixels %d, trim_sigmas %.6g\n",
               p.min_points, p.min_length_m, p.trim_mixed_pixels ? 1 : 0, p.trim_sigmas);
}

inline void PrintConfig(FILE* f, const Options& opt) {
  const auto& p = opt.params;
  std::fprintf(f, "algorithm: %s\n", navmap::ToString(p.algorithm));
  switch (p.algorithm) {
    case navmap::Algorithm::kSef:
      std::fprintf(f, "  rule: %s\n",
                   p.sef.rule == navmap::JumpRule::kRangeDifference ? "range-difference" : "borges-aldon");
      PrintThreshold(f, "jump", p.sef.jump);
      PrintBreakpoint(f, p.sef.breakpoint);
      PrintPost(f, p.sef.post);
      break;
    case navmap::Algorithm::kLt:
      PrintThreshold(f, "distance", p.lt.distance);
      std::fprintf(f, "  seed_points: %d\n", p.lt.seed_points);
      PrintBreakpoint(f, p.lt.breakpoint);
      PrintPost(f, p.lt.post);
      break;
    case navmap::Algorithm::kIepf:
      PrintThreshold(f, "distance", p.iepf.distance);
      std::fprintf(f, "  merge: %d\n", p.iepf.merge ? 1 : 0);
      PrintThreshold(f, "merge_distance", p.iepf.merge_distance);
      std::fprintf(f, "  noise_alpha: %.6g\n", p.iepf.noise_alpha);
      PrintBreakpoint(f, p.iepf.breakpoint);
      PrintPost(f, p.iepf.post);
      break;
  }
  std::fprintf(f, "strict: %d\n", opt.strict ? 1 : 0);
}

}  // namespace navmap_segment
