// Scan-to-map correlation with Ceres: association rounds with a shrinking gate, robust scan
// terms, and the odometry prior in the same problem.

#include "navmap/matching/correlator.hpp"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <unordered_map>

#include "cost_functions.hpp"
#include "navmap/geometry/line_fit.hpp"
#include "navmap/limits.hpp"
#include "observability.hpp"
#include "navmap/segmentation/params.hpp"

namespace navmap {

const char* ToString(Matcher m) {
  switch (m) {
    case Matcher::kSegmentSegment: return "segment-segment";
    case Matcher::kSegmentPoint: return "segment-point";
    case Matcher::kPointPoint: return "point-point";
  }
  return "?";
}

std::optional<Matcher> ParseMatcher(const std::string& name) {
  for (Matcher m : {Matcher::kSegmentSegment, Matcher::kSegmentPoint, Matcher::kPointPoint}) {
    if (name == ToString(m)) return m;
  }
  return std::nullopt;
}

const char* ToString(MatchStatus s) {
  switch (s) {
    case MatchStatus::kConverged: return "converged";
    case MatchStatus::kDegenerate: return "degenerate";
    case MatchStatus::kTooFewMatches: return "too-few-matches";
    case MatchStatus::kRejectedByPrior: return "rejected-by-prior";
    case MatchStatus::kEmptyMap: return "empty-map";
    case MatchStatus::kInvalidInput: return "invalid-input";
    case MatchStatus::kNoSurface: return "no-surface";
  }
  return "?";
}

std::vector<Violation> CorrelatorParams::Validate() const {
  return params::ValidateFields(*this);
}

Correlator::Correlator(const CorrelatorParams& params) : params_(params) {
  ThrowIfInvalid(params.Validate());
}

namespace {

/// A scan point with the normal of the segment it belongs to (zero if none), sensor frame.
struct ScanPoint {
  Eigen::Vector2d p;
  Eigen::Vector2d normal;
};

std::vector<ScanPoint> CollectPoints(const Scan& scan, const std::vector<Segment>& segments,
                                     int stride) {
  std::vector<ScanPoint> out;
  std::vector<Eigen::Vector2d> normal_of(scan.size(), Eigen::Vector2d::Zero());
  const long n = static_cast<long>(scan.size());
  for (const Segment& s : segments) {
    // Caller-provided beam ranges are clipped to the scan's beams, never trusted: a segment from
    // elsewhere (or beams -100..2^20) gives its normal to the beams it covers of this scan, none
    // when it covers none (HostileCorrelator.NonFiniteBeamsAndSegmentsOutOfRangeAreNoCrash).
    const long first = std::max(0L, long{s.first_beam});
    const long last = std::min(n - 1, long{s.last_beam});
    for (long i = first; i <= last; ++i) {
      assert(i >= 0 && i < n);
      normal_of[static_cast<std::size_t>(i)] = s.normal();
    }
  }
  for (std::size_t i = 0; i < scan.size(); i += static_cast<std::size_t>(stride)) {
    if (scan.valid(i)) out.push_back({scan.Point(i), normal_of[i]});
  }
  return out;
}

/// One association: its whitened residual, and what it stands for.
struct Term {
  detail::ScanTerm term;
  Eigen::Vector2d p;       ///< scan point (or first endpoint), sensor frame
  Eigen::Vector2d p2;      ///< second endpoint (segment-segment)
  int map_segment = -1;    ///< -1 for point-point
  Eigen::Vector2d q;       ///< map point (point-point)
  double points = 1.0;     ///< scan points the term stands for (a clipped segment: several)
};

detail::ScanTerm PointLine(const Eigen::Vector2d& p, const Line& l, double w) {
  detail::ScanTerm t;
  t.kind = detail::ScanTerm::kPointLine;
  t.px = p.x(), t.py = p.y(), t.a = l.a(), t.b = l.b(), t.c = l.c(), t.w = w;
  return t;
}
detail::ScanTerm SegmentLine(const Eigen::Vector2d& p, const Eigen::Vector2d& p2, const Line& l,
                             double inv_sigma) {
  detail::ScanTerm t = PointLine(p, l, std::sqrt((p2 - p).norm()) * inv_sigma);
  t.kind = detail::ScanTerm::kSegmentLine;
  t.p2x = p2.x(), t.p2y = p2.y();
  return t;
}
detail::ScanTerm PointPoint(const Eigen::Vector2d& p, const Eigen::Vector2d& q, double w) {
  detail::ScanTerm t;
  t.kind = detail::ScanTerm::kPointPoint;
  t.px = p.x(), t.py = p.y(), t.qx = q.x(), t.qy = q.y(), t.w = w;
  return t;
}

class Associator {
 public:
  Associator(const NavMap& map, const CorrelatorParams& params, const std::vector<ScanPoint>& points,
             const std::vector<Segment>& segments, bool map_points)
      : map_(map),
        params_(params),
        points_(points),
        segments_(segments),
        map_points_(map_points),
        cos_max_normal_angle_(std::cos(params.max_normal_angle_rad)) {}

  // Builds the terms of one round at the current pose.
  std::vector<Term> Associate(const Pose2& T_map_sensor, double gate) const {
    std::vector<Term> terms;
    terms.reserve(params_.matcher == Matcher::kSegmentSegment ? 2 * segments_.size()
                                                               : points_.size());
    if (params_.matcher == Matcher::kSegmentSegment) {
      for (const Segment& s : segments_) AssociateSegment(T_map_sensor, s, gate, terms);
    } else {
      for (const ScanPoint& sp : points_) AssociatePoint(T_map_sensor, sp, gate, terms);
    }
    return terms;
  }

  // Distance of term t at pose T_map_sensor (for the inlier count).
  double Distance(const Pose2& T_map_sensor, const Term& t) const {
    if (t.term.kind == detail::ScanTerm::kPointPoint) return (T_map_sensor * t.p - t.q).norm();
    if (t.map_segment < 0) {  // a local line of the map's points
      const Eigen::Vector2d q = T_map_sensor * t.p;
      return std::abs(t.term.a * q.x() + t.term.b * q.y() + t.term.c);
    }
    assert(static_cast<std::size_t>(t.map_segment) < map_.segments().size());
    const Line& l = map_.segments()[static_cast<std::size_t>(t.map_segment)].segment.line;
    if (params_.matcher == Matcher::kSegmentSegment) {
      return 0.5 * (l.Distance(T_map_sensor * t.p) + l.Distance(T_map_sensor * t.p2));
    }
    return l.Distance(T_map_sensor * t.p);
  }

 private:
  bool Visible(const MapSegment& m, const Pose2& T_map_sensor) const {
    return m.segment.line.SignedDistance(T_map_sensor.translation()) < 0.0;
  }
  bool NormalsAgree(const Eigen::Vector2d& n_sensor, const Pose2& T_map_sensor, const MapSegment& m) const {
    if (n_sensor.squaredNorm() == 0.0) return true;
    const double c = (T_map_sensor.rotation() * n_sensor).dot(m.segment.normal());
    return c >= cos_max_normal_angle_;
  }

  void AssociatePoint(const Pose2& T_map_sensor, const ScanPoint& sp, double gate,
                      std::vector<Term>& terms) const {
    const Eigen::Vector2d p_map = T_map_sensor * sp.p;
    const double inv_sigma = 1.0 / params_.point_sigma_m;
    if (params_.matcher == Matcher::kPointPoint) {
      if (auto q = map_.NearestPoint(p_map, gate)) {
        terms.push_back({PointPoint(sp.p, *q, inv_sigma), sp.p, sp.p, -1, *q, 1.0});
      }
      return;
    }
    int best = -1;
    double best_d = gate;
    for (int id : CandidatesNear(p_map, gate)) {
      const MapSegment& m = map_.segments()[static_cast<std::size_t>(id)];
      if (!Visible(m, T_map_sensor) || !NormalsAgree(sp.normal, T_map_sensor, m)) continue;
      const double d = m.segment.DistanceTo(p_map);
      if (d <= best_d) {
        best_d = d;
        best = id;
      }
    }
    if (best < 0) {
      // Only points on no scan segment: a point of a scan line that matched no map line is a
      // wall not mapped yet, or one seen from its other side (the visibility gate).
      if (map_points_ && sp.normal.squaredNorm() == 0.0) AssociateMapPoints(sp, p_map, gate, terms);
      return;
    }
    const Line& l = map_.segments()[static_cast<std::size_t>(best)].segment.line;
    terms.push_back({PointLine(sp.p, l, inv_sigma), sp.p, sp.p, best, Eigen::Vector2d::Zero(), 1.0});
  }

  // A scan point on no scan segment and no map line (a trunk, a pole, clutter, a curved wall)
  // against the map's points. The nearest one makes a term only where the map samples its
  // surface densely: at least kMinNeighbourhood map points within local_line_radius_m of it.
  // Sparser map points (a wall seen at grazing incidence, the frontier of what the map has seen)
  // cannot say where on their surface the scan point lies; a nearest-neighbour term there would
  // pull the scan along the surface, along a corridor's axis. The term is point-to-line when
  // those map points lie along a line (their RMS distance to it at most kLineLike of their
  // spread), else point-to-point with the nearest. Each is weighted by the scan term's sigma and
  // the map point's quantisation to its cell (uniform: cell / sqrt(12) per axis).
  void AssociateMapPoints(const ScanPoint& sp, const Eigen::Vector2d& p_map, double gate,
                          std::vector<Term>& terms) const {
    constexpr std::size_t kMinNeighbourhood = 3;  // the nearest map point and two more
    const std::optional<Eigen::Vector2d> q = map_.NearestPoint(p_map, gate);
    if (!q) return;
    map_.PointsNear(*q, params_.local_line_radius_m, near_points_);
    if (near_points_.size() < kMinNeighbourhood) return;
    const double cell_m = map_.params().point_cell_m;
    const double inv_sigma = 1.0 / std::hypot(params_.point_sigma_m, cell_m / std::sqrt(12.0));
    constexpr double kLineLike = 0.25;
    const auto n = static_cast<long>(near_points_.size());
    const LineMoments m = LineMoments::Of(near_points_.data(), n);
    const Line l = m.Fit();
    const double spread2 = (m.sxx() + m.syy()) / static_cast<double>(n);
    const double residual2 = m.SquaredResidualSum(l) / static_cast<double>(n);
    if (residual2 <= kLineLike * kLineLike * spread2) {
      terms.push_back({PointLine(sp.p, l, inv_sigma), sp.p, sp.p, -1, *q, 1.0});
      return;
    }
    terms.push_back({PointPoint(sp.p, *q, inv_sigma), sp.p, sp.p, -1, *q, 1.0});
  }

  // A scan segment matches every visible map segment of similar direction that it overlaps
  // within the gate; each match uses the part of the scan segment over the map segment.
  void AssociateSegment(const Pose2& T_map_sensor, const Segment& s, double gate,
                        std::vector<Term>& terms) const {
    const Eigen::Vector2d a = T_map_sensor * s.start, b = T_map_sensor * s.end;
    map_.SegmentsNear(0.5 * (a + b), gate + 0.5 * s.length(), near_);
    for (int id : near_) {
      const MapSegment& m = map_.segments()[static_cast<std::size_t>(id)];
      if (!Visible(m, T_map_sensor) || !NormalsAgree(s.normal(), T_map_sensor, m)) continue;
      const Eigen::Vector2d d = m.segment.end - m.segment.start;
      const double len2 = d.squaredNorm();
      if (len2 <= 0.0) continue;
      const double ta = (a - m.segment.start).dot(d) / len2, tb = (b - m.segment.start).dot(d) / len2;
      const double lo = std::max(0.0, std::min(ta, tb)), hi = std::min(1.0, std::max(ta, tb));
      if (hi - lo <= 0.0 || std::abs(tb - ta) <= 0.0) continue;
      // Clip the scan segment to the overlap, in the sensor frame.
      const Eigen::Vector2d c1 = s.start + (lo - ta) / (tb - ta) * (s.end - s.start);
      const Eigen::Vector2d c2 = s.start + (hi - ta) / (tb - ta) * (s.end - s.start);
      const Line& l = m.segment.line;
      if (0.5 * (l.Distance(T_map_sensor * c1) + l.Distance(T_map_sensor * c2)) > gate) continue;
      terms.push_back({SegmentLine(c1, c2, l, 1.0 / params_.point_sigma_m), c1, c2, id,
                       Eigen::Vector2d::Zero(), (hi - lo) / std::abs(tb - ta) * s.num_points});
    }
  }

  const NavMap& map_;
  const CorrelatorParams& params_;
  const std::vector<ScanPoint>& points_;
  const std::vector<Segment>& segments_;
  const bool map_points_;  ///< points on no line are matched to the map's points
  const double cos_max_normal_angle_;
  // Map segments near the cell of p: every segment within `gate` of any point of the cell (the
  // exact distance is checked per point). Queried once per cell and match: the map does not
  // change during a match and the gate only shrinks, so a list found for a larger gate still
  // holds every candidate, in the same (ascending) order.
  const std::vector<int>& CandidatesNear(const Eigen::Vector2d& p, double gate) const {
    const double kCell = params_.candidate_cell_m;
    const long long cx = static_cast<long long>(std::floor(p.x() / kCell));
    const long long cy = static_cast<long long>(std::floor(p.y() / kCell));
    const long long key = cx * 73856093LL ^ cy * 19349663LL;
    auto it = cell_cache_.find(key);
    if (it != cell_cache_.end() && it->second.cx == cx && it->second.cy == cy &&
        it->second.gate >= gate) {
      return it->second.ids;
    }
    CachedCell& cell = cell_cache_[key];
    cell.cx = cx;
    cell.cy = cy;
    cell.gate = gate;
    const Eigen::Vector2d centre((static_cast<double>(cx) + 0.5) * kCell,
                                 (static_cast<double>(cy) + 0.5) * kCell);
    map_.SegmentsNear(centre, gate + kCell * 0.7072, cell.ids);
    return cell.ids;
  }

  struct CachedCell {
    long long cx = 0, cy = 0;
    double gate = 0.0;
    std::vector<int> ids;
  };
  mutable std::vector<int> near_;
  mutable std::vector<Eigen::Vector2d> near_points_;
  mutable std::unordered_map<long long, CachedCell> cell_cache_;
};

Eigen::Matrix3d SqrtInformation(const PoseCovariance& cov) {
  const Eigen::Matrix3d info = cov.inverse();
  Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (info + info.transpose()));
  return llt.matrixU();  // U^T U = info
}

/// Largest magnitude of a term's values (points, line coefficients, weights) that keeps its
/// residuals and Jacobian, products of at most three of them, far from overflow. Sane values
/// stay below limits::kMaxCoordinateM (1e7) times a weight of 1e4 (0.1 mm sigma).
constexpr double kMaxTermValue = 1e15;

/// Whether every value of `t` is finite and within kMaxTermValue.
bool Bounded(const detail::ScanTerm& t) {
  for (const double v : {t.px, t.py, t.p2x, t.p2y, t.a, t.b, t.c, t.qx, t.qy, t.w}) {
    if (!(std::fabs(v) <= kMaxTermValue)) return false;
  }
  return true;
}

/// Whether a pose can start a solve: finite and within the limits of a pose.
bool PoseWithinLimits(const double* pose) {
  return limits::Within(pose[0], limits::kMaxCoordinateM) &&
         limits::Within(pose[1], limits::kMaxCoordinateM) &&
         limits::Within(pose[2], limits::kMaxHeadingRad);
}

/// The square root of the prior's information, if it is finite and bounded (a covariance that
/// is singular, non-finite or absurd gives no usable prior).
std::optional<Eigen::Matrix3d> UsableSqrtInformation(const PosePrior& prior) {
  if (!prior.covariance.allFinite()) return std::nullopt;
  const Eigen::Matrix3d L = SqrtInformation(prior.covariance);
  if (!L.allFinite() || L.cwiseAbs().maxCoeff() > kMaxTermValue) return std::nullopt;
  return L;
}

double Mahalanobis(const Pose2& T_map_sensor, const PosePrior& prior) {
  const Eigen::Vector3d d(T_map_sensor.x() - prior.T_map_sensor.x(), T_map_sensor.y() - prior.T_map_sensor.y(),
                          WrapAngle(T_map_sensor.theta() - prior.T_map_sensor.theta()));
  return std::sqrt(d.dot(prior.covariance.inverse() * d));
}

/// J^T J of a cost function with one 3-parameter block at `pose`.
Eigen::Matrix3d Information(const ceres::CostFunction& cost, const double* pose) {
  const auto m = static_cast<std::size_t>(cost.num_residuals());
  std::vector<double> r(m), J(3 * m);
  const double* params[1] = {pose};
  double* jac[1] = {J.data()};
  if (!cost.Evaluate(params, r.data(), jac)) return Eigen::Matrix3d::Zero();
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> Jm(
      J.data(), static_cast<Eigen::Index>(m), 3);
  return Jm.transpose() * Jm;
}

struct RoundOutcome {
  std::vector<Term> terms;
  int iterations = 0;
  int rejected = 0;  ///< terms dropped and evaluations refused for non-finite values
  double cost = 0.0;
  Eigen::Matrix3d scan_information = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
};

}  // namespace

// One association + solve round on `pose` (x, y, theta), in place. All scan terms form one
// residual block (robust per residual); the prior is a second block. Ceres only ever sees a pose
// within limits, bounded terms and a finite prior, so that its first evaluation is finite:
// a failed one would be printed (trust_region_minimizer.cc logs it whatever logging_type says).
static RoundOutcome SolveRound(const Associator& assoc, const CorrelatorParams& params,
                               const PosePrior* prior, double gate, bool information,
                               double* pose) {
  RoundOutcome out;
  if (!PoseWithinLimits(pose)) return out;
  out.terms = assoc.Associate(Pose2(pose[0], pose[1], pose[2]), gate);
  const auto unbounded = std::remove_if(out.terms.begin(), out.terms.end(),
                                        [](const Term& t) { return !Bounded(t.term); });
  out.rejected += static_cast<int>(out.terms.end() - unbounded);
  out.terms.erase(unbounded, out.terms.end());
  std::vector<detail::ScanTerm> scan_terms;
  scan_terms.reserve(out.terms.size());
  for (const Term& t : out.terms) scan_terms.push_back(t.term);
  ceres::Problem problem;
  auto* scan_cost = new detail::ScanTermsCost(std::move(scan_terms), params.huber_sigmas);
  if (scan_cost->num_residuals() > 0) {
    problem.AddResidualBlock(scan_cost, nullptr, pose);
  } else {
    delete scan_cost;
    scan_cost = nullptr;
  }
  Eigen::Matrix3d prior_information = Eigen::Matrix3d::Zero();
  int prior_rejected = 0;
  if (prior != nullptr) {
    const Eigen::Vector3d mean(prior->T_map_sensor.x(), prior->T_map_sensor.y(),
                               prior->T_map_sensor.theta());
    prior_information = prior->covariance.inverse();
    problem.AddResidualBlock(
        detail::PosePriorCost::Create(mean, *UsableSqrtInformation(*prior), &prior_rejected),
        nullptr, pose);
  }
  if (problem.NumResidualBlocks() == 0) return out;
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  options.max_num_iterations = params.max_iterations;
  options.logging_type = ceres::SILENT;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.cost = summary.final_cost;
  if (information) {  // only rounds that may be the last need it
    if (scan_cost != nullptr) out.scan_information = Information(*scan_cost, pose);
    out.information = out.scan_information + prior_information;
  }
  out.rejected += prior_rejected + (scan_cost != nullptr ? scan_cost->rejected() : 0);
  return out;
}

// What the scan terms of the last round observe (observability.hpp): their information in
// commensurate units, from the matched points and their RMS range.
static detail::Observability ObserveTerms(const RoundOutcome& last, const CorrelatorParams& params) {
  double matched = 0.0, weighted = 0.0, range2 = 0.0;
  for (const Term& t : last.terms) {
    matched += t.points;
    // A point-point term constrains both directions: half its information per direction.
    weighted += t.points * (t.term.kind == detail::ScanTerm::kPointPoint ? 2.0 : 1.0);
    range2 += t.points * (0.5 * (t.p + t.p2)).squaredNorm();
  }
  return detail::Observe(last.scan_information, weighted,
                         matched > 0.0 ? std::sqrt(range2 / matched) : 0.0,
                         params.min_observed_points);
}

// Status, inliers and covariance from the last round. In a direction the scan does not observe
// the pose keeps the prediction and its uncertainty, however many inliers there are; only the
// observed part of the correction is judged against the prior.
static MatchResult Finish(const RoundOutcome& last, const Pose2& solved, const PosePrior& prior,
                          bool use_prior, bool prior_in_solve, const Associator& assoc,
                          const CorrelatorParams& params, MatchResult result) {
  const detail::Observability seen = ObserveTerms(last, params);
  const Pose2 T_map_sensor = detail::Remap(solved, prior.T_map_sensor, seen);
  // Counted in scan points, so that a segment term counts for the points it covers.
  double matched = 0.0, inliers = 0.0;
  for (const Term& t : last.terms) {
    matched += t.points;
    if (assoc.Distance(T_map_sensor, t) <= params.final_gate_m) inliers += t.points;
  }
  result.matches = static_cast<int>(matched);
  result.inliers = static_cast<int>(inliers);
  result.final_cost = last.cost;
  result.observed_directions = seen.observed;
  result.prior_mahalanobis = Mahalanobis(T_map_sensor, prior);
  if (result.inliers < params.min_matches) {
    result.status = MatchStatus::kTooFewMatches;
    result.message = std::to_string(result.inliers) + " inliers, fewer than " +
                     std::to_string(params.min_matches);
    return result;
  }
  if (use_prior && result.prior_mahalanobis > params.max_prior_mahalanobis) {
    result.status = MatchStatus::kRejectedByPrior;
    result.message = "correction of " + std::to_string(result.prior_mahalanobis) +
                     " sigmas from the prior";
    return result;
  }
  result.T_map_sensor = T_map_sensor;
  if (seen.observed < 3) {
    result.covariance = detail::RemappedCovariance(seen, prior.covariance, prior_in_solve);
    result.status = MatchStatus::kDegenerate;
    const Eigen::Vector3d v = seen.directions.col(0).cwiseQuotient(seen.scale).normalized();
    char text[160];
    std::snprintf(text, sizeof text,
                  "%d of 3 directions observed; kept from the prediction: (%.2f, %.2f, %.2f) "
                  "in (x, y, theta)%s",
                  seen.observed, v.x(), v.y(), v.z(), seen.observed < 2 ? " and more" : "");
    result.message = text;
  } else {
    result.status = MatchStatus::kConverged;
    if (std::abs(last.information.determinant()) > 0.0) {
      result.covariance = last.information.inverse();
    }
  }
  return result;
}

// Association + solve rounds from `pose` (in place); the gate shrinks over `gate_rounds`,
// starting at round `first_round` of that schedule.
static RoundOutcome Rounds(const Associator& assoc, const CorrelatorParams& params,
                           const PosePrior* prior, int first_round, double* pose, int& iterations,
                           int& rejected) {
  RoundOutcome last;
  for (int round = first_round; round < params.rounds; ++round) {
    const double f = params.gate_rounds > 1
                         ? std::min(1.0, static_cast<double>(round) / (params.gate_rounds - 1))
                         : 1.0;
    const double gate = params.initial_gate_m * std::pow(params.final_gate_m / params.initial_gate_m, f);
    const Pose2 before(pose[0], pose[1], pose[2]);
    const bool final_gate = round >= params.gate_rounds - 1 || round + 1 == params.rounds;
    last = SolveRound(assoc, params, prior, gate, final_gate, pose);
    iterations += last.iterations;
    rejected += last.rejected;
    const Pose2 step = before.Between(Pose2(pose[0], pose[1], pose[2]));
    if (round > first_round && gate <= params.final_gate_m * 1.0001 &&
        step.translation().norm() < params.stop_step_m && std::abs(step.theta()) < params.stop_step_rad) {
      break;
    }
  }
  return last;
}

// The rounds of one association from `start`, with the prior, then, when the prior rejects the
// match, on the scan alone from where they ended: a strong scan match wins over the odometry.
static MatchResult Solve(const Associator& assoc, const CorrelatorParams& params,
                         const PosePrior& prior, bool use_prior, const Pose2& start,
                         MatchResult result) {
  double pose[3] = {start.x(), start.y(), start.theta()};
  RoundOutcome last = Rounds(assoc, params, use_prior ? &prior : nullptr, 0, pose,
                             result.iterations, result.rejected_values);
  MatchResult with_prior = Finish(last, Pose2(pose[0], pose[1], pose[2]), prior, use_prior,
                                  use_prior, assoc, params, result);
  if (with_prior.status != MatchStatus::kRejectedByPrior || result.scan_points == 0) {
    return with_prior;
  }
  // The odometry disagrees (slip, a frozen or jumping odometer).
  last = Rounds(assoc, params, nullptr, params.gate_rounds - 1, pose, with_prior.iterations,
                with_prior.rejected_values);
  MatchResult scan_only = Finish(last, Pose2(pose[0], pose[1], pose[2]), prior, false, false,
                                 assoc, params, with_prior);
  if (scan_only.usable() && scan_only.inlier_fraction() >= params.strong_match_fraction) {
    scan_only.message = "odometry disagrees by " + std::to_string(scan_only.prior_mahalanobis) +
                        " sigmas; the scan match (" + std::to_string(scan_only.inliers) +
                        " inliers) is kept";
    return scan_only;
  }
  return with_prior;
}

MatchResult Correlator::Match(const NavMap& map, const Scan& scan,
                              const std::vector<Segment>& segments, const PosePrior& prior,
                              bool use_prior) const {
  return MatchFrom(map, scan, segments, prior, prior.T_map_sensor, use_prior);
}

MatchResult Correlator::MatchFrom(const NavMap& map, const Scan& scan,
                                  const std::vector<Segment>& segments, const PosePrior& prior,
                                  const Pose2& T_map_sensor_start, bool use_prior) const {
  MatchResult result;
  result.T_map_sensor = prior.T_map_sensor;
  result.covariance = prior.covariance;
  if (map.empty()) {
    result.message = "the map is empty";
    return result;
  }
  double pose[3] = {T_map_sensor_start.x(), T_map_sensor_start.y(), T_map_sensor_start.theta()};
  if (!PoseWithinLimits(pose)) {
    result.status = MatchStatus::kInvalidInput;
    result.message = "the initial pose is not finite or beyond limits::kMaxCoordinateM";
    return result;
  }
  if (use_prior && !UsableSqrtInformation(prior)) {
    use_prior = false;  // no information: the prior only gives the initial guess
    result.message = "the prior's covariance is not usable (singular or not finite): not used";
  }
  // A scan beyond the limits is matched as its sanitized copy; one whose valid beams' angles do
  // not increase throws InvalidArgument (ConsistentScan, scan.hpp).
  Scan checked;
  long sanitized = 0;
  const Scan& safe = ConsistentScan(scan, checked, sanitized);
  const std::vector<ScanPoint> points = CollectPoints(safe, segments, params_.point_stride);
  result.scan_points = static_cast<int>(points.size());
  const MatchResult lines = Solve(Associator(map, params_, points, segments, false), params_,
                                  prior, use_prior, T_map_sensor_start, result);
  if (!params_.point_terms || params_.matcher != Matcher::kSegmentPoint ||
      (lines.status != MatchStatus::kTooFewMatches && lines.status != MatchStatus::kDegenerate)) {
    return lines;
  }
  // Too few scan points lie on map lines (a sparse scene: trunks, poles, far buildings), or the
  // lines leave a direction of the pose unobserved (a corridor's axis; a sparse scene seen over
  // 180 deg): the points on no line join the same problem, and that match is kept when it is
  // usable and observes more directions with at least the lines' inliers (the point terms add
  // evidence; a solve that loses the lines' own is not better), or as many directions with more
  // inliers. Only map points that sample their surface densely make a term (AssociateMapPoints),
  // so the sparse points of the corridor's own walls seen at grazing incidence do not decide its
  // axis; door frames, trunks and clutter that the map holds densely can.
  MatchResult all = Solve(Associator(map, params_, points, segments, true), params_, prior,
                          use_prior, T_map_sensor_start, result);
  all.iterations += lines.iterations;
  all.rejected_values += lines.rejected_values;
  const bool better = all.usable() && (!lines.usable() ||
                                       (all.observed_directions > lines.observed_directions &&
                                        all.inliers >= lines.inliers) ||
                                       (all.observed_directions == lines.observed_directions &&
                                        all.inliers > lines.inliers));
  return better ? all : lines;
}

}  // namespace navmap
