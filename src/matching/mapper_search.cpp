// The incremental mapper's correlative searches (incremental_mapper.hpp): the search of an
// uncertain prediction, and the widest heading search of a step whose every match is weak.

#include <algorithm>
#include <cmath>
#include <vector>

#include "mapper_internal.hpp"
#include "navmap/matching/incremental_mapper.hpp"

namespace navmap {

using detail::FromOdometry;
using detail::ScopedTimer;

namespace {

/// RMS range of the scan's valid beams [m] (0 without one).
double RmsRange(const Scan& scan) {
  double sum2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (!scan.valid(i)) continue;
    sum2 += scan.ranges_m[i] * scan.ranges_m[i];
    ++n;
  }
  return n > 0 ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0;
}

/// The search window: window_sigmas of the prediction in x, y (the larger) and theta, within
/// the window bounds (the largest for a covariance that is not finite).
SearchWindow WindowOf(const Eigen::Matrix3d& covariance, const CorrelativeSearchParams& p) {
  const double s_xy = std::sqrt(std::max(covariance(0, 0), covariance(1, 1)));
  const double s_theta = std::sqrt(covariance(2, 2));
  if (!std::isfinite(s_xy) || !std::isfinite(s_theta)) return {p.max_window_m, p.max_window_rad};
  return {std::clamp(p.window_sigmas * s_xy, p.min_window_m, p.max_window_m),
          std::clamp(p.window_sigmas * s_theta, p.min_window_rad, p.max_window_rad)};
}

/// The valid beams' points, sensor frame.
std::vector<Eigen::Vector2d> ValidPoints(const Scan& scan) {
  std::vector<Eigen::Vector2d> points;
  points.reserve(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.valid(i)) points.push_back(scan.Point(i));
  }
  return points;
}

}  // namespace

std::vector<ScoredPose> detail::SearchMap(const NavMap& map, const Scan& scan,
                                          const Pose2& centre, const SearchWindow& window,
                                          const CorrelativeSearchParams& p, SearchStats* stats) {
  const std::vector<Eigen::Vector2d> points = SearchPoints(ValidPoints(scan), p);
  const Eigen::AlignedBox2d region = SearchRegion(points, centre, window);
  std::vector<Eigen::Vector2d> map_points;
  if (!region.isEmpty()) {
    map.PointsNear(region.center(), 0.5 * region.diagonal().norm() + 3.0 * p.sigma_m,
                   map_points);
  }
  const LikelihoodRaster raster(map_points, region, p.resolution_m, p.sigma_m,
                                p.max_cells_per_side, SearchLevels(window, p.resolution_m));
  return SearchPoses(raster, points, centre, window, p, 1, stats);
}

// Whether the prediction needs the wide search: not from the odometry (constant velocity, a
// jump), after an unusable match, with a match from it that is unusable or weak, or with an
// uncertainty whose window_sigmas at the scan's RMS range exceed the first gate (a large step).
bool IncrementalMapper::Uncertain(const Scan& scan, const Predicted& pred, const PosePrior& prior,
                                  const MatchResult& match) const {
  if (!FromOdometry(pred.kind) || !last_usable_ || Weak(match)) return true;
  const Eigen::Matrix3d& cov = prior.covariance;
  const double r = RmsRange(scan);
  const double displacement_sigma_m =
      std::sqrt(std::max(cov(0, 0), cov(1, 1)) + cov(2, 2) * r * r);
  return !(params_.search.window_sigmas * displacement_sigma_m <=
           params_.correlator.initial_gate_m);
}

// The search of an uncertain prediction (Uncertain), over window_sigmas of it.
void IncrementalMapper::SearchIfUncertain(const Scan& scan, const Predicted& predicted,
                                          StepResult& step) const {
  const PosePrior prior = SensorPrior(scan, predicted);
  if (!Uncertain(scan, predicted, prior, step.match)) return;
  SearchAndMatch(scan, prior, WindowOf(prior.covariance, params_.search), false, step.search, step);
}

// The correlative search over `window` around `prior`'s mean, over the map's points within reach
// of the scan; its best pose seeds a match judged against `prior`, kept when it is usable (not
// weak either, with `only_strong`) and has more inliers than step.match (or that one is
// unusable). What it did goes into `search`.
bool IncrementalMapper::SearchAndMatch(const Scan& scan, const PosePrior& prior,
                                       const SearchWindow& window, bool only_strong,
                                       StepSearch& search, StepResult& step) const {
  const CorrelativeSearchParams& p = params_.search;
  search.searched = true;
  search.window = window;
  std::vector<ScoredPose> best;
  {
    const ScopedTimer timer(step.t_search_ms);
    best = detail::SearchMap(map_, scan, prior.T_map_sensor, window, p, &search.stats);
  }
  if (best.empty()) return false;
  search.score = best.front().score;
  MatchResult seeded = correlator_.MatchFrom(map_, scan, segmentation_.segments, prior,
                                             best.front().T_map_sensor, params_.use_prior);
  if (!seeded.usable() || (only_strong && Weak(seeded)) ||
      (step.match.usable() && seeded.inliers <= step.match.inliers)) {
    return false;
  }
  step.match = std::move(seeded);
  search.kept = true;
  return true;
}

// The widest turn, for a step whose every match so far is unusable or weak: a heading error
// beyond the motion model (a slip in a turn). The prediction's window in x and y, the largest in
// heading, and a prediction as uncertain in heading as that window (window_sigmas of it). Its
// match is kept only when it is not weak itself and has more inliers: a usable but weak one is
// dropped even after an unusable match, so that a turn found on little evidence does not go
// into the map. step.search keeps describing the search of the uncertain prediction (if any);
// only its widened fields describe this one.
bool IncrementalMapper::WidenedSearch(const Scan& scan, const Predicted& pred,
                                      StepResult& step) const {
  const CorrelativeSearchParams& p = params_.search;
  SearchWindow widest = step.search.searched ? step.search.window
                                             : WindowOf(SensorPrior(scan, pred).covariance, p);
  // The prediction's own window was the widest in heading already: nothing new to search.
  if (!(widest.angular_rad < p.max_window_rad)) return false;
  widest.angular_rad = p.max_window_rad;
  Predicted wide = pred;
  const double s_theta = p.max_window_rad / p.window_sigmas;
  wide.covariance(2, 2) = std::max(wide.covariance(2, 2), s_theta * s_theta);
  StepSearch search;
  const bool kept = SearchAndMatch(scan, SensorPrior(scan, wide), widest, true, search, step);
  step.search.widened = true;
  step.search.widened_kept = kept;
  step.search.widened_score = search.score;
  return kept;
}

// Unusable, or fewer inliers than retry_below_fraction of the scan points.
bool IncrementalMapper::Weak(const MatchResult& m) const {
  return !m.usable() || m.inlier_fraction() < params_.retry_below_fraction;
}

}  // namespace navmap
