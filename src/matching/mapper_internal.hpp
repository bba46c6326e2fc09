#pragma once
// Private to src/matching: what the incremental mapper's two units (incremental_mapper.cpp, the
// step; mapper_search.cpp, its correlative searches) share.

#include <chrono>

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

}  // namespace navmap::detail
