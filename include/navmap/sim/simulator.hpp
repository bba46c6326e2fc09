#pragma once
/// @file
/// A 2D laser scan simulator with exact ground truth. Every beam is ray cast against the walls
/// of a World (nearest hit); Gaussian range noise, dropouts and mixed pixels are drawn from a
/// seeded std::mt19937_64, so the same parameters, world, pose and seed give the same scan.
/// The result carries, per beam, the wall hit and the true range, and, per scan, the visible
/// portions of the walls (the ground truth for line extraction).

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/geometry/line.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/params/table.hpp"
#include "navmap/scan/scan.hpp"
#include "navmap/sim/world.hpp"

namespace navmap::sim {

/// The reading a scanner reports for a beam without echo (no wall within range, or a dropout).
enum class NoEchoReading : std::uint8_t {
  kMaxRange,  ///< range = max_range_m (classified BeamStatus::kMaxRange), as SICK scanners do
  kZero,      ///< range = 0 (classified BeamStatus::kNonPositive), as Hokuyo error codes do
  /// range = SimSensorParams::no_echo_code_m, a code beyond the measuring range, as SICK
  /// LMS2xx outdoor scanners write 81.91 m. Model() states max_range_m, so the code is
  /// classified BeamStatus::kMaxRange; a log that does not state it (SensorModel::max_range_m
  /// = +infinity) hands it on as a reading.
  kCode,
};

/// The simulated scanner. Beam i points at start_angle_rad + i * angle_increment_rad in the
/// sensor frame (x forward, y left).
struct SimSensorParams {
  std::string name = "custom";         ///< written into Scan::source as "sim:<name>"
  int num_beams = 361;                 ///< beams per scan, >= 1
  double start_angle_rad = -kPi / 2;   ///< angle of beam 0 [rad], in [-2 pi, 2 pi]
  double angle_increment_rad = kPi / 360;  ///< angle between beams [rad], > 0; FOV <= 2 pi
  double min_range_m = 0.07;           ///< readings below are invalid [m], >= 0
  double max_range_m = 50.0;           ///< farthest echo [m], > min_range_m
  double range_noise_m = 0.05;         ///< 1-sigma range noise up to far_range_m [m], >= 0
  double far_range_m = 1e9;            ///< range beyond which far_range_noise_m applies [m], > 0
  double far_range_noise_m = 0.05;     ///< 1-sigma range noise beyond far_range_m [m], >= 0
  double dropout_probability = 0.0;    ///< chance that a beam on a wall returns no echo, [0, 1]
  double mixed_pixel_probability = 0.0;  ///< chance that a beam at a depth jump blends, [0, 1]
  double mixed_pixel_min_jump_m = 0.3;   ///< true-range jump that makes a depth jump [m], > 0
  NoEchoReading no_echo = NoEchoReading::kMaxRange;  ///< what a beam without echo reads
  /// The reading of a beam without echo when no_echo is kCode [m]; then finite and
  /// >= max_range_m (a code inside the measuring range would pass for an echo). Unused otherwise.
  double no_echo_code_m = 81.91;

  /// Every broken rule, one Violation per field ("SimSensorParams.<field>").
  [[nodiscard]] std::vector<Violation> Validate() const;
  /// The SensorModel of the produced scans: range_noise_m as here, at least 1 mm
  /// (SensorModel wants > 0, also for noise-free simulation).
  [[nodiscard]] SensorModel Model() const;
  /// The 1-sigma range noise at true range `range_m`.
  [[nodiscard]] double SigmaAt(double range_m) const {
    return range_m > far_range_m ? far_range_noise_m : range_noise_m;
  }
};

}  // namespace navmap::sim

namespace navmap {
/// The numbers; Validate() adds the field of view of angle_increment_rad and no_echo_code_m
/// (checked only when no_echo is kCode) by hand.
template <>
struct params::Table<sim::SimSensorParams> {
  static constexpr const char* kName = "SimSensorParams";
  using P = sim::SimSensorParams;
  using R = params::Range<P>;
  static constexpr auto kFields = std::make_tuple(
      params::Number("num_beams", &P::num_beams, "count", R::Ge(1), "beams per scan"),
      params::Number("start_angle_rad", &P::start_angle_rad, "rad",
                     R::Ge(-2 * kPi, "-2 pi").Le(2 * kPi, "2 pi"), "angle of beam 0"),
      params::Number("angle_increment_rad", &P::angle_increment_rad, "rad", R::Gt(0),
                     "angle between beams"),
      params::Number("min_range_m", &P::min_range_m, "m", R::Ge(0), "readings below are invalid"),
      params::Number("max_range_m", &P::max_range_m, "m", R::GtField(&P::min_range_m, "min_range_m"),
                     "farthest echo"),
      params::Number("range_noise_m", &P::range_noise_m, "m", R::Ge(0),
                     "1-sigma range noise up to far_range_m"),
      params::Number("far_range_m", &P::far_range_m, "m", R::Gt(0),
                     "range beyond which far_range_noise_m applies"),
      params::Number("far_range_noise_m", &P::far_range_noise_m, "m", R::Ge(0),
                     "1-sigma range noise beyond far_range_m"),
      params::Number("dropout_probability", &P::dropout_probability, "1", R::Ge(0).Le(1),
                     "chance that a beam on a wall returns no echo"),
      params::Number("mixed_pixel_probability", &P::mixed_pixel_probability, "1", R::Ge(0).Le(1),
                     "chance that a beam at a depth jump blends"),
      params::Number("mixed_pixel_min_jump_m", &P::mixed_pixel_min_jump_m, "m", R::Gt(0),
                     "true-range jump that makes a depth jump"));
};
}  // namespace navmap

namespace navmap::sim {

/// SICK PLS 101 (the paper's sensor): 361 beams over 180 deg (0.5 deg, from -90 deg),
/// 0.07 m to 50 m, sigma 5 cm; no echo reads max range.
SimSensorParams SickPls();
/// Hokuyo UTM-30LX: 1081 beams over 270 deg (0.25 deg, from -135 deg), 0.1 m to 30 m,
/// sigma 1 cm up to 10 m and 3 cm beyond; no echo reads 0.
SimSensorParams HokuyoUtm30lx();

/// Ground truth of one beam.
struct BeamTruth {
  /// The wall the beam's ray hits first within max range, or -1. Dropouts keep it: the wall
  /// is still there; `echo` tells whether the scanner saw it.
  int wall_id = -1;
  /// Distance to that hit [m]; +infinity when wall_id == -1.
  double true_range_m = 0.0;
  bool echo = false;         ///< the beam returned an echo (wall_id != -1 and no dropout)
  bool dropout = false;      ///< the beam hit a wall but returned no echo
  bool mixed_pixel = false;  ///< the reading blends this range with a neighbour's (off the wall)

  /// The wall that returned the echo, -1 for no hit or a dropout.
  [[nodiscard]] int echo_wall_id() const { return echo ? wall_id : -1; }
};

/// A maximal run of consecutive beams whose ray hits the same wall (BeamTruth::wall_id), so a
/// wall occluded in the middle gives two portions. Dropouts and mixed pixels do not split runs.
struct VisibleWall {
  int wall_id = -1;
  int first_beam = 0;  ///< first beam of the run
  int last_beam = 0;   ///< last beam of the run (inclusive)
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  ///< true hit of first_beam, sensor frame [m]
  Eigen::Vector2d end = Eigen::Vector2d::Zero();    ///< true hit of last_beam, sensor frame [m]
  Line line;  ///< the wall's line in the sensor frame, normal facing away from the sensor
  int num_beams = 0;        ///< last_beam - first_beam + 1
  int num_valid_beams = 0;  ///< beams of the run with a valid reading on the wall (no dropout,
                            ///< no mixed pixel, not below min range)

  [[nodiscard]] double length() const { return (end - start).norm(); }
};

/// One simulated scan and its ground truth.
struct SimulatedScan {
  Scan scan;                       ///< T_odom_robot empty, T_robot_sensor identity
  std::vector<BeamTruth> truth;    ///< one per beam
  std::vector<VisibleWall> visible_walls;  ///< in beam order
  Pose2 T_world_sensor;            ///< where the scan was taken

  /// The true hit point of beam i in the sensor frame (only when truth[i].wall_id != -1).
  [[nodiscard]] Eigen::Vector2d TruePoint(std::size_t i) const {
    return truth[i].true_range_m *
           Eigen::Vector2d(std::cos(scan.angles_rad[i]), std::sin(scan.angles_rad[i]));
  }
};

/// Ray casts scans of a World. Stateless apart from its parameters: Simulate is const and may
/// be called from several threads.
class Simulator {
 public:
  /// Throws InvalidArgument listing every violation of params.Validate().
  explicit Simulator(SimSensorParams params);

  /// A scan taken from `T_world_sensor`, with noise, dropouts and mixed pixels drawn from a
  /// std::mt19937_64 seeded with `seed`.
  [[nodiscard]] SimulatedScan Simulate(const World& world, const Pose2& T_world_sensor,
                                       std::uint64_t seed) const;

  /// Only the nearest hits: wall id (or -1) and range (or +infinity) of every beam.
  void CastRays(const World& world, const Pose2& T_world_sensor, std::vector<int>& wall_ids,
                std::vector<double>& ranges_m) const;

  [[nodiscard]] const SimSensorParams& params() const { return params_; }

 private:
  SimSensorParams params_;
  std::vector<Eigen::Vector2d> beam_directions_;  ///< unit ray of each beam, sensor frame
};

}  // namespace navmap::sim
