#pragma once
// Private to src/matching: what the incremental mapper's two units (incremental_mapper.cpp, the
// step; mapper_search.cpp, its correlative searches) and the loop closure (loop_closure.cpp)
// share.

#include <chrono>
#include <vector>

#include "navmap/matching/correlative_search.hpp"
#include "navmap/matching/incremental_mapper.hpp"

namespace navmap::detail {

/// Adds the milliseconds of its lifetime to a StepResult field: one timer per timed phase.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total_ms) : total_ms_(total_ms), start_(Clock::now()) {}
  ~ScopedTimer() {
    total_ms_ += std::chrono::duration<double, std::milli>(Clock::now() - start_).count();
  }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  using Clock = std::chrono::steady_clock;
  double& total_ms_;
  Clock::time_point start_;
};

/// The prediction is the odometry's step (timed or not).
inline bool FromOdometry(Prediction p) {
  return p == Prediction::kOdometry || p == Prediction::kOdometryStep;
}

/// The correlative search of `scan` (its valid beams' points, SearchPoints of them) over
/// `window` around `centre` (the map-frame sensor pose), on a raster of the map's points within
/// reach: the best pose, or none when no pose scores params.min_score (mapper_search.cpp).
std::vector<ScoredPose> SearchMap(const NavMap& map, const Scan& scan, const Pose2& centre,
                                  const SearchWindow& window,
                                  const CorrelativeSearchParams& params,
                                  SearchStats* stats = nullptr);

}  // namespace navmap::detail
