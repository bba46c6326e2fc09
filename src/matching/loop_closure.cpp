// Loop closure over a replayed trajectory (loop_closure.hpp).

#include "navmap/matching/loop_closure.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#include "mapper_internal.hpp"
#include "navmap/matching/correlative_search.hpp"

namespace navmap {

namespace {

/// An angle in [-pi, pi) for Ceres' Jets too (navmap::WrapAngle takes doubles).
template <typename T>
T WrapJetAngle(const T& a) {
  using std::floor;
  const T two_pi = T(2.0 * kPi);
  return a - two_pi * floor((a + T(kPi)) / two_pi);
}

/// The residual of an edge a -> b against its measurement Z_a_b, in sigmas: b's position in
/// a's frame, and the turn from a to b.
struct EdgeCost {
  EdgeCost(const Pose2& z, const Eigen::Vector3d& sigma)
      : z_(z), inv_sigma_(sigma.cwiseInverse()) {}

  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    using std::cos;
    using std::sin;
    const T c = cos(a[2]), s = sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    r[0] = (c * dx + s * dy - T(z_.x())) * T(inv_sigma_.x());
    r[1] = (-s * dx + c * dy - T(z_.y())) * T(inv_sigma_.y());
    r[2] = WrapJetAngle(b[2] - a[2] - T(z_.theta())) * T(inv_sigma_.z());
    return true;
  }

  Pose2 z_;
  Eigen::Vector3d inv_sigma_;
};

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

const MapperParams& Checked(const MapperParams& mapper, const LoopClosureParams& params) {
  std::vector<Violation> v = mapper.Validate();
  std::vector<Violation> w = params.Validate();
  v.insert(v.end(), w.begin(), w.end());
  ThrowIfInvalid(std::move(v));
  return mapper;
}

}  // namespace

LoopCloser::LoopCloser(const MapperParams& mapper, const LoopClosureParams& params)
    : mapper_(Checked(mapper, params)),
      params_(params),
      segmenter_(mapper.segmenter),
      correlator_(mapper.correlator) {}

void LoopCloser::AddScan(const Scan& scan, const Pose2& T_map_robot, bool observed,
                         const std::vector<Segment>* segments) {
  // A pose beyond navmap/limits.hpp (the mapper gives none; a caller may) is the one before, and
  // its scan only a node: Ceres is never handed a value it would log about. A scan that is not
  // Consistent() (the mapper tracked a sanitized copy) keeps its pose but is not kept.
  const bool finite = Scan::PoseWithinLimits(T_map_robot);
  const Pose2 pose = finite ? T_map_robot : poses_.empty() ? Pose2() : poses_.back();
  observed_.push_back(observed && finite);
  const double step =
      poses_.empty() ? 0.0 : (pose.translation() - poses_.back().translation()).norm();
  travel_.push_back(travel_.empty() ? 0.0 : travel_.back() + step);
  poses_.push_back(pose);
  if (!finite || !scan.Consistent() || kept_beams_ + scan.size() > params_.max_kept_beams) {
    slot_.push_back(-1);
    return;
  }
  slot_.push_back(static_cast<int>(scans_.size()));
  kept_beams_ += scan.size();
  scans_.push_back(scan);
  segments_.push_back(segments ? *segments : segmenter_.Run(scan).segments);
}

void LoopCloser::InsertScan(NavMap& map, int k, const Pose2& T_map_robot) const {
  if (slot_[k] >= 0) map.Insert(SegmentsOf(k), ScanOf(k), T_map_robot * ScanOf(k).T_robot_sensor);
}

// The earlier scan nearest to scan i (a metre of distance as bad as a radian of turn) among
// those at least min_travel_m of path back, facing within the turn at which the two fields of
// view still overlap by a quarter turn (90 degrees for a 180-degree scanner, any turn from 270
// degrees on), and within the window:
// max_distance_m plus window_per_m of the path since the last loop (or since that scan, if
// less), at most max_window_m. -1 when there is none; `window_m` is the chosen one's window.
int LoopCloser::Candidate(int i, const std::vector<Pose2>& est, double since_loop_m,
                          double& window_m) const {
  const LoopClosureParams& p = params_;
  const Scan& scan = ScanOf(i);
  const double fov =
      scan.size() > 1 ? std::abs(scan.angles_rad.back() - scan.angles_rad.front()) : 0.0;
  const double max_turn = std::clamp(fov - 0.5 * kPi, 0.0, kPi);
  int best = -1;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int j = 0; j < i && travel_[i] - travel_[j] >= p.min_travel_m; ++j) {
    if (slot_[j] < 0) continue;
    const double d = (est[i].translation() - est[j].translation()).norm();
    const double turn = std::abs(WrapAngle(est[i].theta() - est[j].theta()));
    const double drift = p.window_per_m * std::min(travel_[i] - travel_[j], since_loop_m);
    const double window = std::min(p.max_window_m, p.max_distance_m + drift);
    if (d > window || turn > max_turn) continue;
    if (d + turn < best_cost) {
      best_cost = d + turn;
      best = j;
      window_m = window;
    }
  }
  return best;
}

// The scans within submap_travel_m of path around scan j, at their corrected poses, that lie at
// least min_travel_m of path before scan i.
NavMap LoopCloser::Submap(int j, int i, const std::vector<Pose2>& est) const {
  const LoopClosureParams& p = params_;
  NavMap submap(mapper_.map);
  for (int k = j; k >= 0 && travel_[j] - travel_[k] <= p.submap_travel_m; --k) {
    InsertScan(submap, k, est[k]);
  }
  for (int k = j + 1; k < i && travel_[k] - travel_[j] <= p.submap_travel_m &&
                      travel_[i] - travel_[k] >= p.min_travel_m;
       ++k) {
    InsertScan(submap, k, est[k]);
  }
  return submap;
}

// Scan i against the submap of scan j: the correlative search over `window_m` (and
// max_heading_rad) around i's corrected pose seeds the correlator's match, without a prior. A
// match that converged (every direction observed) with min_inlier_fraction of the scan's points
// is the loop edge j -> i.
bool LoopCloser::MatchLoop(int j, int i, const std::vector<Pose2>& est, double window_m,
                           Edge& edge) const {
  const LoopClosureParams& p = params_;
  const CorrelativeSearchParams& sp = mapper_.search;
  const Scan& scan = ScanOf(i);
  const NavMap submap = Submap(j, i, est);
  const Pose2 centre = est[i] * scan.T_robot_sensor;
  const std::vector<ScoredPose> seeds =
      detail::SearchMap(submap, scan, centre, {window_m, p.max_heading_rad}, sp);
  if (seeds.empty()) return false;
  PosePrior prior;
  prior.T_map_sensor = centre;
  prior.covariance =
      Eigen::Vector3d(window_m * window_m, window_m * window_m,
                      p.max_heading_rad * p.max_heading_rad).asDiagonal();
  const MatchResult m = correlator_.MatchFrom(submap, scan, SegmentsOf(i), prior,
                                              seeds.front().T_map_sensor, false);
  if (m.status != MatchStatus::kConverged || m.inlier_fraction() < p.min_inlier_fraction) {
    return false;
  }
  const Pose2 T_map_robot = m.T_map_sensor * scan.T_robot_sensor.Inverse();
  edge = {j, i, est[j].Between(T_map_robot),
          Eigen::Vector3d(p.loop_sigma_m, p.loop_sigma_m, p.loop_sigma_rad), true};
  return true;
}

// The graph of scans 0..last: every edge between them, scan 0 fixed, a Cauchy loss on the loop
// edges (one sigma its scale), so that a wrong loop that the others contradict weighs little.
void LoopCloser::Solve(int last, const std::vector<Edge>& edges, std::vector<Pose2>& est,
                       LoopClosureStats& st) const {
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::array<double, 3>> x(static_cast<std::size_t>(last) + 1);
  for (int k = 0; k <= last; ++k) x[k] = {est[k].x(), est[k].y(), est[k].theta()};
  ceres::Problem problem;
  for (const Edge& e : edges) {
    if (e.b > last) continue;
    auto* cost = new ceres::AutoDiffCostFunction<EdgeCost, 3, 3, 3>(new EdgeCost(e.Z_a_b, e.sigma));
    problem.AddResidualBlock(cost, e.loop ? new ceres::CauchyLoss(1.0) : nullptr, x[e.a].data(),
                             x[e.b].data());
  }
  if (problem.HasParameterBlock(x[0].data())) problem.SetParameterBlockConstant(x[0].data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.max_num_iterations = 50;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (int k = 0; k <= last; ++k) est[k] = Pose2(x[k][0], x[k][1], x[k][2]);  // wraps
  ++st.solves;
  st.t_solve_s += Seconds(start);
}

// Scan by scan: the pose follows the previous corrected one by the mapper's step; every
// query_spacing_m of path the scan looks for a loop; a loop that disagrees with the poses so far
// by more than its sigma solves the graph up to that scan. The whole graph is solved at the end.
std::vector<Pose2> LoopCloser::Close(LoopClosureStats* stats,
                                     const std::atomic<bool>* stop) const {
  const LoopClosureParams& p = params_;
  LoopClosureStats st;
  const int n = static_cast<int>(poses_.size());
  std::vector<Edge> edges;
  for (int k = 1; k < n; ++k) {
    const Pose2 z = poses_[k - 1].Between(poses_[k]);
    const double d = z.translation().norm();
    double s_xy = p.step_sigma_m + p.step_sigma_per_m * d;
    double s_th = p.step_sigma_rad + p.step_sigma_rad_per_m * d;
    if (!observed_[k]) {  // the scans left a direction to the prediction: its uncertainty
      const Eigen::Matrix3d c = mapper_.motion.IncrementCovariance(
          z, mapper_.use_odometry ? 1.0 : mapper_.motion.constant_velocity_scale);
      s_xy = std::max(s_xy, std::sqrt(c(0, 0)));
      s_th = std::max(s_th, std::sqrt(c(2, 2)));
    }
    edges.push_back({k - 1, k, z, Eigen::Vector3d(s_xy, s_xy, s_th), false});
  }
  std::vector<Pose2> est = poses_;
  double last_query = -std::numeric_limits<double>::infinity(), last_loop = 0.0;
  for (int i = 1; i < n; ++i) {
    est[i] = est[i - 1] * edges[static_cast<std::size_t>(i - 1)].Z_a_b;
    if (st.stopped || slot_[i] < 0 || travel_[i] - last_query < p.query_spacing_m) continue;
    if (stop && stop->load()) {
      st.stopped = true;
      continue;
    }
    last_query = travel_[i];
    ++st.queries;
    double window_m = 0.0;
    const int j = Candidate(i, est, travel_[i] - last_loop, window_m);
    if (j < 0) continue;
    ++st.candidates;
    const auto start = std::chrono::steady_clock::now();
    Edge loop;
    const bool found = MatchLoop(j, i, est, window_m, loop);
    st.t_search_s += Seconds(start);
    if (!found) continue;
    edges.push_back(loop);
    ++st.loops;
    last_loop = travel_[i];
    const Pose2 err = loop.Z_a_b.Between(est[j].Between(est[i]));
    // Solving as the loops come gives the next windows corrected poses; it stops once it has
    // taken as long as the matching plus a second, so that a long log's closure stays linear.
    const bool off = err.translation().norm() > p.loop_sigma_m ||
                     std::abs(err.theta()) > p.loop_sigma_rad;
    if (off && st.t_solve_s <= st.t_search_s + 1.0) Solve(i, edges, est, st);
  }
  if (st.loops > 0) Solve(n - 1, edges, est, st);
  st.unkept_scans = static_cast<long>(slot_.size() - scans_.size());
  if (stats) *stats = st;
  return est;
}

NavMap LoopCloser::RebuildMap(const std::vector<Pose2>& poses) const {
  NavMap map(mapper_.map);
  const int n = static_cast<int>(std::min(slot_.size(), poses.size()));
  for (int k = 0; k < n; ++k) InsertScan(map, k, poses[k]);
  return map;
}

}  // namespace navmap
