#pragma once
// Loop closure in the tools: navmap_replay's (on by default) and navmap_live's (--close-loops,
// at exit). Runs LoopCloser over the tracked scans, and prints and writes what it did.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "common/json.hpp"
#include "navmap/map/nav_map.hpp"
#include "navmap/matching/loop_closure.hpp"

namespace navmap_apps {

/// What the loop closure of a run gave: the corrected poses, the map rebuilt at them (when a loop
/// was found) and its counts and times.
struct ClosedLoops {
  std::vector<navmap::Pose2> poses;
  std::optional<navmap::NavMap> map;  ///< none when no loop was found: the tracked map stands
  navmap::LoopClosureStats stats;
  double rebuild_s = 0.0;  ///< rebuilding the map [s]
};

inline ClosedLoops CloseLoops(const navmap::LoopCloser& closer,
                              const std::atomic<bool>* stop = nullptr) {
  ClosedLoops out;
  out.poses = closer.Close(&out.stats, stop);
  if (out.stats.loops > 0) {
    const auto start = std::chrono::steady_clock::now();
    out.map = closer.RebuildMap(out.poses);
    out.rebuild_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return out;
}

/// The summary line; `off` is printed when the run closed no loops (`loops` empty), `outputs`
/// (which outputs are corrected) when it found some.
inline void PrintLoops(FILE* f, const std::optional<ClosedLoops>& loops, const char* off,
                       const char* outputs) {
  if (!loops) {
    std::fprintf(f, "loop closure: off (%s)\n", off);
    return;
  }
  const navmap::LoopClosureStats& l = loops->stats;
  std::fprintf(f,
               "loop closure: %ld scans looked for a loop, %ld had an earlier scan near enough, "
               "%ld loops found; the pose graph solved %ld times; %.2f s matching, %.2f s "
               "solving",
               l.queries, l.candidates, l.loops, l.solves, l.t_search_s, l.t_solve_s);
  if (l.loops > 0) std::fprintf(f, ", %.2f s rebuilding the map; %s", loops->rebuild_s, outputs);
  std::fprintf(f, "\n");
  if (l.stopped) {
    std::fprintf(f, "  stopped by an interrupt: the loops found until then are closed\n");
  }
  if (l.unkept_scans > 0) {
    std::fprintf(f,
                 "  %ld scans were not kept (past loops.max_kept_beams, or beyond the limits): "
                 "their poses follow the corrected ones, but they close no loop\n",
                 l.unkept_scans);
  }
}

/// The same as JSON, null when no loops were closed.
inline std::string LoopsJson(const std::optional<ClosedLoops>& loops) {
  if (!loops) return "null";
  const navmap::LoopClosureStats& l = loops->stats;
  const auto n = [](long v) { return std::to_string(v); };
  return "{\"queries\": " + n(l.queries) + ", \"candidates\": " + n(l.candidates) +
         ", \"loops\": " + n(l.loops) + ", \"solves\": " + n(l.solves) +
         ", \"unkept_scans\": " + n(l.unkept_scans) +
         ", \"stopped\": " + (l.stopped ? "true" : "false") + ", \"search_s\": " +
         JsonNumber(l.t_search_s) + ", \"solve_s\": " + JsonNumber(l.t_solve_s) +
         ", \"rebuild_s\": " + JsonNumber(loops->rebuild_s) + "}";
}

}  // namespace navmap_apps
