#pragma once
/// @file
/// Streaming readers of laser logs: CARMEN text logs (plain or gzip), MRPT rawlogs (both
/// layouts) and ROS bags (ROS 1 `.bag`; ROS 2 with sqlite3 or MCAP storage), read natively. Readers hold one record at a time, so memory is constant for any log length.
/// A corrupt or truncated record is counted, described in the diagnostics and skipped; with
/// ReaderOptions::strict the reader throws ParseError at the first one instead.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/limits.hpp"
#include "navmap/params/table.hpp"
#include "navmap/scan/range_noise.hpp"
#include "navmap/scan/scan.hpp"

namespace navmap::io {

enum class LogFormat { kCarmen, kMrptRawlog, kRos1Bag, kRos2Bag };

/// "carmen", "mrpt-rawlog", "ros1-bag" or "ros2-bag".
const char* ToString(LogFormat format);

/// Sensor-model values the user gives (flags, config keys): each one wins over what the log
/// states and what the data shows. An empty field leaves the value to the log and the data.
struct SensorOverrides {
  std::optional<double> max_range_m;    ///< readings at or above are "no return", > min
  std::optional<double> min_range_m;    ///< readings below are invalid, >= 0
  std::optional<double> range_noise_m;  ///< 1-sigma range noise, > 0
  std::optional<double> range_noise_per_m;  ///< its growth with range [m/m], >= 0
  std::optional<double> fov_rad;        ///< field of view of FLASER/RLASER scans, (0, 2 pi]
  std::optional<Pose2> T_robot_sensor;  ///< mounting of the sensor on the robot

  /// Every broken rule ("SensorOverrides.<field>").
  [[nodiscard]] std::vector<Violation> Validate() const;
};

}  // namespace navmap::io

namespace navmap {
/// The numbers, each checked when given. Validate() adds by hand max_range_m > min_range_m
/// (when both are given) and the limits of T_robot_sensor (a pose, not a number).
template <>
struct params::Table<io::SensorOverrides> {
  static constexpr const char* kName = "SensorOverrides";
  using O = io::SensorOverrides;
  using R = params::Range<O>;
  static constexpr auto kFields = std::make_tuple(
      params::OptionalNumber("max_range_m", &O::max_range_m, "m",
                             R::Gt(0).Le(limits::kMaxRangeM), "readings at or above are no return"),
      params::OptionalNumber("min_range_m", &O::min_range_m, "m",
                             R::Ge(0).Lt(limits::kMaxRangeM), "readings below are invalid"),
      params::OptionalNumber("range_noise_m", &O::range_noise_m, "m",
                             R::Ge(kMinRangeNoiseM).Le(kMaxRangeNoiseM), "1-sigma range noise"),
      params::OptionalNumber("range_noise_per_m", &O::range_noise_per_m, "m/m", R::Ge(0).Le(1),
                             "growth of the range noise per metre of range"),
      params::OptionalNumber("fov_rad", &O::fov_rad, "rad",
                             R::Gt(0).Le(2 * kPi, "2 pi"),
                             "field of view of FLASER/RLASER scans"));
};
}  // namespace navmap

namespace navmap::io {

/// Which messages of a ROS bag make the scans and the odometry. An empty field is picked
/// from the bag: the topic when exactly one candidate has the right type, the frames from the
/// messages (see OpenLog).
struct BagOptions {
  std::string scan_topic;   ///< sensor_msgs/LaserScan
  /// nav_msgs/Odometry, or "/tf" for tf2_msgs/TFMessage (odom_frame -> base_frame).
  std::string odom_topic;
  std::string odom_frame;   ///< the odometry's fixed frame (default: the Odometry's header frame, else "odom")
  std::string base_frame;   ///< the robot's frame (default: the Odometry's child frame, else "base_link")
  std::string laser_frame;  ///< the scanner's frame (default: the LaserScan's header frame)
};

struct ReaderOptions {
  /// Throw ParseError at the first corrupt record instead of counting and skipping it.
  bool strict = false;
  /// How many error messages the diagnostics keep (all are counted).
  int max_kept_messages = 20;
  /// What the user says of the sensor (see SensorReport for what is used).
  SensorOverrides sensor;
  /// Scans read ahead before the first one is returned, to infer the sensor model from the
  /// data (no-return codes, range noise), >= 1. The model keeps being refined after them.
  int infer_scans = 100;
  /// ROS bags only.
  BagOptions bag;
};

/// Where a value of the sensor model came from.
enum class ValueSource {
  kDefault,   ///< nothing said it: navmap's default
  kLog,       ///< stated by the log (PARAM, ROBOTLASER1 fields, the rawlog's observation)
  kInferred,  ///< inferred from the data
  kFlag,      ///< given by the user (SensorOverrides)
};
/// "default", "log", "inferred" or "flag".
const char* ToString(ValueSource source);

/// What the log's timestamps look like.
enum class TimestampStatus {
  kIncreasing,  ///< every stamp after the one before
  kZero,        ///< all zero
  kConstant,    ///< all the same non-zero value (e.g. rounded to a few digits)
  kRepeated,    ///< some repeat, none goes back
  kGoingBack,   ///< some go back
  kNotFinite,   ///< some are NaN or infinite
};
/// "increasing", "zero", "constant", "repeated", "going back" or "not finite".
const char* ToString(TimestampStatus status);

/// The sensor model a reader used, and where each value came from. Readings at or above
/// max_range_m (and every reading of a detected no-return code) are "no return"
/// (BeamStatus::kMaxRange): never points, never segments, but they still clear free space.
struct SensorReport {
  double max_range_m = 0.0;  ///< +infinity: no limit
  ValueSource max_range_source = ValueSource::kDefault;
  double min_range_m = 0.0;
  ValueSource min_range_source = ValueSource::kDefault;
  double range_noise_m = 0.0;  ///< the latest value used (an estimate is refined scan by scan)
  ValueSource range_noise_source = ValueSource::kDefault;
  long range_noise_scans = 0;  ///< scans the estimate rests on (kInferred)
  /// How the range noise grows with range (SensorModel::range_noise_per_m); < 0: not known.
  double range_noise_per_m = -1.0;
  ValueSource range_noise_per_m_source = ValueSource::kDefault;
  double fov_rad = 0.0;        ///< field of view of the latest scan
  ValueSource fov_source = ValueSource::kDefault;
  Pose2 T_robot_sensor;        ///< of the latest scan
  ValueSource sensor_pose_source = ValueSource::kDefault;

  /// The reading the log writes for "no return", if one was found in the data.
  std::optional<double> no_return_code_m;
  /// How it was found: "repeated maximum" (a value that repeats exactly at the top of the
  /// log's range, far more often than any value just below it) or "SICK reserved band"
  /// (81.83-81.91 m: SICK's cm mode reserves 8183-8191 for error codes, likewise in mm).
  std::string no_return_rule;
  long no_return_code_from_scan = 0;  ///< the index of the first scan the code applied to
  long no_return_beams = 0;           ///< beams classified "no return" (codes and beyond max)
  /// The limit a log states (PARAM robot_front_laser_max, ...) when the data contradicts it:
  /// then it is not applied. `notes` says why.
  std::optional<double> contradicted_max_range_m;

  TimestampStatus timestamps = TimestampStatus::kIncreasing;
  long stamps_zero = 0;        ///< stamps equal to 0
  long stamps_repeated = 0;    ///< stamps equal to the one before
  long stamps_back = 0;        ///< stamps before the one before
  long stamps_not_finite = 0;  ///< NaN or infinite stamps

  std::vector<std::string> notes;  ///< what was inferred or refused, in words
};

/// The range noise of a scan and its growth with range, into `m`, and where each came from, into
/// `report`: the user's value (`given`); else the one `m` states (the log's; growth >= 0); else
/// the estimate from the scans so far; else the default (0.01 m, and the paper's growth).
/// OpenLog's readers and navmap_live (whose telegrams state neither) resolve them so.
void ResolveRangeNoise(const SensorOverrides& given, const RangeNoiseEstimator& estimate,
                       SensorModel& m, SensorReport& report);

/// What a reader met on its way through the log.
struct ReadDiagnostics {
  long records = 0;        ///< lines (CARMEN) or entries (rawlog) read, including skipped ones
  long scans = 0;          ///< scans returned
  long odometry = 0;       ///< odometry records used (ODOM lines, odometry actions/observations)
  long corrupt = 0;        ///< records that could not be parsed, skipped
  bool truncated = false;  ///< the log ends inside a record
  /// Records that are not laser or odometry, by message or class name (skipped, not errors).
  std::map<std::string, long> ignored;
  /// The first ReaderOptions::max_kept_messages error messages, "file:line: what", or
  /// "file: what" for an error of the input as a whole (e.g. a gzip CRC mismatch at its end).
  std::vector<std::string> messages;
  /// Facts about the log that are not errors, in words: for a bag, the topics and frames the
  /// scans and the odometry come from, the topics not read, a missing index.
  std::vector<std::string> notes;
};

class LogReader {
 public:
  virtual ~LogReader() = default;
  /// Reads the next scan into `scan`; returns false at the end of the log.
  virtual bool Next(Scan& scan) = 0;
  [[nodiscard]] virtual const ReadDiagnostics& diagnostics() const = 0;
  [[nodiscard]] virtual LogFormat format() const = 0;
  [[nodiscard]] virtual const std::string& path() const = 0;
  /// Fraction of the file consumed so far, in [0, 1], or a negative value if unknown.
  [[nodiscard]] virtual double progress() const { return -1.0; }
  /// The sensor model used so far and where each value came from (OpenLog's readers).
  [[nodiscard]] virtual const SensorReport& sensor_report() const;
};

/// Detects the format from the first 64 KiB of the (decompressed) content: an MRPT object
/// header, or binary data without good CARMEN lines, is a rawlog; anything else is CARMEN text,
/// so a text log with a stray control byte stays one. Throws ParseError if the file cannot be
/// opened or is empty.
LogFormat DetectFormat(const std::string& path);

/// Opens a log of the detected format. Throws ParseError if it cannot be opened, and
/// InvalidArgument for bad options. The scans come with the sensor model resolved: the user's
/// overrides first, then what the log states unless the data contradicts it, then what the data
/// shows (no-return codes, range noise), then defaults; sensor_report() tells which.
std::unique_ptr<LogReader> OpenLog(const std::string& path, const ReaderOptions& options = {});
/// The same for a known format.
std::unique_ptr<LogReader> OpenCarmenLog(const std::string& path, const ReaderOptions& options = {});
std::unique_ptr<LogReader> OpenMrptRawlog(const std::string& path, const ReaderOptions& options = {});
/// A ROS 1 bag file, a ROS 2 bag directory, or a ROS 2 storage file (.db3, .mcap).
std::unique_ptr<LogReader> OpenRosBag(const std::string& path, const ReaderOptions& options = {});

/// A reader of scans as the log states them: no sensor-model resolution. A value the log does
/// not state is left "not stated": max_range_m = +infinity, range_noise_m = 0.
std::unique_ptr<LogReader> OpenRawCarmenLog(const std::string& path, const ReaderOptions& options = {});
/// The same for a CARMEN log in memory (plain text or gzip bytes), e.g. received or fuzzed.
/// `data` must outlive the reader; `name` stands for the file in messages.
std::unique_ptr<LogReader> OpenRawCarmenBuffer(std::string_view data, const std::string& name,
                                               const ReaderOptions& options = {});
std::unique_ptr<LogReader> OpenRawMrptRawlog(const std::string& path, const ReaderOptions& options = {});
std::unique_ptr<LogReader> OpenRawRosBag(const std::string& path, const ReaderOptions& options = {});
/// The same for a ROS 1 bag or an MCAP file in memory; `data` must outlive the reader.
std::unique_ptr<LogReader> OpenRawRosBagBuffer(std::string_view data, const std::string& name,
                                               const ReaderOptions& options = {});
/// Wraps a raw reader with the sensor-model resolution of OpenLog.
std::unique_ptr<LogReader> ResolveSensorModel(std::unique_ptr<LogReader> raw,
                                              const ReaderOptions& options = {});

}  // namespace navmap::io
