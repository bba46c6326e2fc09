#include "navmap/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

namespace navmap::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Cross(const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
  return u.x() * v.y() - u.y() * v.x();
}

/// Range along the unit ray `d` from the origin to the segment [p, p + e], or +infinity.
double RayHit(const Eigen::Vector2d& d, const Eigen::Vector2d& p, const Eigen::Vector2d& e) {
  const double den = Cross(d, e);
  if (std::abs(den) < 1e-15) return kInf;  // ray parallel to the wall
  const double s = Cross(p, d) / den;      // position along the wall, 0 at p, 1 at p + e
  const double t = Cross(p, e) / den;      // range along the ray
  constexpr double kEps = 1e-12;
  return (s >= -kEps && s <= 1.0 + kEps && t > 0.0) ? t : kInf;
}

/// The neighbour of beam i across the largest depth jump >= min_jump_m, or -1.
int DepthJumpNeighbour(const std::vector<double>& ranges_m, int i, double min_jump_m) {
  int best = -1;
  double best_jump_m = min_jump_m;
  for (const int j : {i - 1, i + 1}) {
    if (j < 0 || j >= static_cast<int>(ranges_m.size()) || !std::isfinite(ranges_m[j])) continue;
    const double jump_m = std::abs(ranges_m[j] - ranges_m[i]);
    if (jump_m >= best_jump_m) {
      best = j;
      best_jump_m = jump_m;
    }
  }
  return best;
}

}  // namespace

std::vector<Violation> SimSensorParams::Validate() const {
  std::vector<Violation> out = params::ValidateFields(*this);
  // Rules on two fields at once, or on one only in some case: beyond the table.
  const auto check = [&out](bool ok, const char* field, double value, const char* rule) {
    if (!ok) out.push_back({std::string("SimSensorParams.") + field, detail::ToText(value), rule});
  };
  check(!(angle_increment_rad * (num_beams - 1) > 2.0 * kPi + 1e-9), "angle_increment_rad",
        angle_increment_rad, "the field of view (num_beams - 1) * increment must be <= 2 pi");
  check(no_echo != NoEchoReading::kCode ||
            (std::isfinite(no_echo_code_m) && no_echo_code_m >= max_range_m),
        "no_echo_code_m", no_echo_code_m,
        "must be finite and >= max_range_m when no_echo is kCode");
  return out;
}

SensorModel SimSensorParams::Model() const {
  SensorModel model;
  model.angular_resolution_rad = angle_increment_rad;
  model.min_range_m = min_range_m;
  model.max_range_m = max_range_m;
  model.range_noise_m = std::max(range_noise_m, 1e-3);
  return model;
}

SimSensorParams SickPls() {
  SimSensorParams p;
  p.name = "SICK PLS 101";
  p.num_beams = 361;
  p.start_angle_rad = -kPi / 2.0;
  p.angle_increment_rad = kPi / 360.0;
  p.min_range_m = 0.07;
  p.max_range_m = 50.0;
  p.range_noise_m = 0.05;
  p.far_range_m = 50.0;
  p.far_range_noise_m = 0.05;
  p.no_echo = NoEchoReading::kMaxRange;
  return p;
}

SimSensorParams HokuyoUtm30lx() {
  SimSensorParams p;
  p.name = "Hokuyo UTM-30LX";
  p.num_beams = 1081;
  p.start_angle_rad = -0.75 * kPi;
  p.angle_increment_rad = kPi / 720.0;
  p.min_range_m = 0.1;
  p.max_range_m = 30.0;
  p.range_noise_m = 0.01;
  p.far_range_m = 10.0;
  p.far_range_noise_m = 0.03;
  p.no_echo = NoEchoReading::kZero;
  return p;
}

Simulator::Simulator(SimSensorParams params) : params_(std::move(params)) {
  ThrowIfInvalid(params_.Validate());
  beam_directions_.resize(static_cast<std::size_t>(params_.num_beams));
  for (std::size_t i = 0; i < beam_directions_.size(); ++i) {
    // The same formula as Scan::FromUniform, so rays and scan angles agree to the last bit.
    const double angle_rad =
        params_.start_angle_rad + static_cast<double>(i) * params_.angle_increment_rad;
    beam_directions_[i] = {std::cos(angle_rad), std::sin(angle_rad)};
  }
}

// Walls first: each wall is intersected only with the beams inside its angular span, so the
// cost is O(walls + sum of spans) instead of O(walls * beams).
void Simulator::CastRays(const World& world, const Pose2& T_world_sensor,
                         std::vector<int>& wall_ids, std::vector<double>& ranges_m) const {
  const int n = params_.num_beams;
  const double inc = params_.angle_increment_rad;
  wall_ids.assign(static_cast<std::size_t>(n), -1);
  ranges_m.assign(static_cast<std::size_t>(n), kInf);
  const Pose2 T_sensor_world = T_world_sensor.Inverse();
  for (const Wall& wall : world.walls()) {
    Eigen::Vector2d p = T_sensor_world * wall.start;
    Eigen::Vector2d q = T_sensor_world * wall.end;
    const double nearest_m = detail::PointSegmentDistance(Eigen::Vector2d::Zero(), p, q);
    if (nearest_m >= params_.max_range_m) continue;
    if (Cross(p, q) < 0.0) std::swap(p, q);  // counter-clockwise from p to q
    const double span_rad = std::atan2(Cross(p, q), p.dot(q));  // in [0, pi]
    const double p_rad = std::atan2(p.y(), p.x());
    const Eigen::Vector2d e = q - p;
    for (int k = -2; k <= 2; ++k) {
      const double lo = (p_rad + 2.0 * kPi * k - params_.start_angle_rad) / inc;
      const double hi = lo + span_rad / inc;
      if (hi < -1.0 || lo > n) continue;
      const int first = std::max(0, static_cast<int>(std::floor(lo)) - 1);
      const int last = std::min(n - 1, static_cast<int>(std::ceil(hi)) + 1);
      for (int i = first; i <= last; ++i) {
        const auto b = static_cast<std::size_t>(i);
        const double t = RayHit(beam_directions_[b], p, e);
        if (t < ranges_m[b] && t < params_.max_range_m) {
          ranges_m[b] = t;
          wall_ids[b] = wall.id;
        }
      }
    }
  }
}

namespace {

/// What a beam without echo reads.
double NoEchoRange(const SimSensorParams& params) {
  switch (params.no_echo) {
    case NoEchoReading::kMaxRange: return params.max_range_m;
    case NoEchoReading::kZero: return 0.0;
    case NoEchoReading::kCode: return params.no_echo_code_m;
  }
  return 0.0;
}

/// Readings and per-beam truth from the true ranges: dropouts, mixed pixels, then noise.
void DrawReadings(const SimSensorParams& params, const std::vector<int>& wall_ids,
                  const std::vector<double>& true_ranges_m, std::uint64_t seed,
                  std::vector<double>& readings_m, std::vector<BeamTruth>& truth) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double no_echo_m = NoEchoRange(params);
  const int n = static_cast<int>(wall_ids.size());
  readings_m.assign(wall_ids.size(), no_echo_m);
  truth.assign(wall_ids.size(), BeamTruth{});
  for (int i = 0; i < n; ++i) {
    const auto b = static_cast<std::size_t>(i);
    BeamTruth& t = truth[b];
    t.wall_id = wall_ids[b];
    t.true_range_m = true_ranges_m[b];
    if (t.wall_id < 0) continue;
    if (u01(rng) < params.dropout_probability) {
      t.dropout = true;
      continue;
    }
    t.echo = true;
    double range_m = t.true_range_m;
    const int j = DepthJumpNeighbour(true_ranges_m, i, params.mixed_pixel_min_jump_m);
    if (j >= 0 && u01(rng) < params.mixed_pixel_probability) {
      // The spot straddles the edge: the reading lies between the two surfaces.
      const double w = 0.1 + 0.8 * u01(rng);
      range_m = w * range_m + (1.0 - w) * true_ranges_m[static_cast<std::size_t>(j)];
      t.mixed_pixel = true;
    }
    readings_m[b] = range_m + params.SigmaAt(range_m) * gauss(rng);
  }
}

/// Maximal runs of consecutive beams on the same wall.
std::vector<VisibleWall> FindVisibleWalls(const World& world, const SimulatedScan& sim) {
  std::vector<VisibleWall> out;
  const Pose2 T_sensor_world = sim.T_world_sensor.Inverse();
  const int n = static_cast<int>(sim.truth.size());
  for (int first = 0; first < n;) {
    const int id = sim.truth[static_cast<std::size_t>(first)].wall_id;
    int last = first;
    while (last + 1 < n && sim.truth[static_cast<std::size_t>(last + 1)].wall_id == id) ++last;
    if (id >= 0) {
      VisibleWall v;
      v.wall_id = id;
      v.first_beam = first;
      v.last_beam = last;
      v.start = sim.TruePoint(static_cast<std::size_t>(first));
      v.end = sim.TruePoint(static_cast<std::size_t>(last));
      const Wall& wall = world.walls()[static_cast<std::size_t>(id)];
      v.line = Line::Through(T_sensor_world * wall.start, T_sensor_world * wall.end);
      v.num_beams = last - first + 1;
      for (int i = first; i <= last; ++i) {
        const auto b = static_cast<std::size_t>(i);
        v.num_valid_beams += sim.scan.valid(b) && sim.truth[b].echo && !sim.truth[b].mixed_pixel;
      }
      out.push_back(v);
    }
    first = last + 1;
  }
  return out;
}

}  // namespace

SimulatedScan Simulator::Simulate(const World& world, const Pose2& T_world_sensor,
                                  std::uint64_t seed) const {
  std::vector<int> wall_ids;
  std::vector<double> true_ranges_m;
  CastRays(world, T_world_sensor, wall_ids, true_ranges_m);
  SimulatedScan sim;
  sim.T_world_sensor = T_world_sensor;
  std::vector<double> readings_m;
  DrawReadings(params_, wall_ids, true_ranges_m, seed, readings_m, sim.truth);
  sim.scan = Scan::FromUniform(params_.start_angle_rad, params_.angle_increment_rad,
                               std::move(readings_m), params_.Model());
  sim.scan.source = "sim:" + params_.name;
  sim.visible_walls = FindVisibleWalls(world, sim);
  return sim;
}

}  // namespace navmap::sim
