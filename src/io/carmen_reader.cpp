/// @file
/// Streaming reader of CARMEN text logs, plain or gzip, from a file or from memory.
///
/// Messages read: FLASER and RLASER (`n r_1..r_n x y theta odom_x odom_y odom_theta
/// ipc_timestamp hostname logger_timestamp`), ROBOTLASER1 (its own start angle, resolution and
/// maximum range) and ODOM. PARAM `robot_front_laser_max` / `robot_rear_laser_max` state the
/// maximum range of later FLASER / RLASER scans (OpenCarmenLog checks it against the data). Comments and every other message are counted
/// in ReadDiagnostics::ignored. Numbers are parsed with std::from_chars on the line buffer.
///
/// Every record is held to include/navmap/limits.hpp, a record beyond a limit is corrupt with
/// the limit as its reason: lines of at most kMaxLineBytes (a longer one is skipped unbuffered),
/// 1 to kMaxBeamsPerScan beams, beam geometry within kMinAngularStepRad and kMaxFieldOfViewRad,
/// stated maximum ranges within kMaxRangeM, finite stamps within kMaxStampS, poses within
/// kMaxCoordinateM / kMaxHeadingRad (three NaN: "no pose"). A reading beyond kMaxRangeM is no
/// corrupt record but a no-return beam (ClassifyBeam): no scanner measures it, and the rest of
/// the scan is good.

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "navmap/error.hpp"
#include "carmen_fields.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/limits.hpp"
#include "text_input.hpp"

namespace navmap::io {
namespace {

using detail::CheckPose;
using detail::CheckStamp;
using detail::ParseCount;
using detail::ParseDouble;
using detail::Quote;
using detail::Tokens;

/// What a FLASER line does not state: no range limit (a PARAM may give one), no noise figure.
/// OpenCarmenLog's sensor-model resolution infers both from the data.
constexpr double kNotStatedMaxRangeM = std::numeric_limits<double>::infinity();
constexpr double kNotStatedRangeNoiseM = 0.0;
/// Distinct message names kept in ReadDiagnostics::ignored; any further ones count as "(other)".
constexpr std::size_t kMaxIgnoredNames = 64;
/// Fields of a FLASER/RLASER line besides the readings: name, n and the 9 trailing fields.
constexpr std::size_t kFlaserExtraFields = 11;
/// Fields of a ROBOTLASER1 line besides readings and remissions.
constexpr std::size_t kRobotLaserExtraFields = 24;

/// Moves `ranges` into `scan` (taking the scan's old buffer in exchange, so a reused Scan costs
/// no allocation) and sets evenly spaced angles, beam statuses and the sensor model.
void FillUniformScan(double start_rad, double increment_rad, const SensorModel& sensor,
                     std::vector<double>& ranges, Scan& scan) {
  scan.ranges_m.swap(ranges);
  const std::size_t n = scan.ranges_m.size();
  scan.sensor = sensor;
  scan.angles_rad.resize(n);
  scan.status.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    scan.angles_rad[i] = start_rad + static_cast<double>(i) * increment_rad;
    scan.status[i] = ClassifyBeam(scan.ranges_m[i], sensor);
  }
}

class CarmenReader final : public LogReader {
 public:
  CarmenReader(std::string path, std::unique_ptr<detail::RawInput> input,
               const ReaderOptions& options)
      : path_(std::move(path)),
        options_(options),
        lines_(std::move(input), limits::kMaxLineBytes) {}

  bool Next(Scan& scan) override;
  [[nodiscard]] const ReadDiagnostics& diagnostics() const override { return diagnostics_; }
  [[nodiscard]] LogFormat format() const override { return LogFormat::kCarmen; }
  [[nodiscard]] const std::string& path() const override { return path_; }
  [[nodiscard]] double progress() const override { return lines_.input().Fraction(); }

 private:
  bool ParseLine(Scan& scan);
  bool ParseFlaser(Scan& scan);
  bool ParseRobotLaser1(Scan& scan);
  bool BuildRobotLaser1(const double* head, const double* tail, Scan& scan);
  bool ParseOdom();
  bool ParseParam();
  bool ParseNumbers(std::size_t first, const char* const* names, int count, double* out);
  bool ParseSeries(std::size_t first, std::size_t count, const char* what,
                   std::vector<double>& out);
  bool CheckStampField(std::size_t token, const char* name, double stamp_s);
  bool Undamaged();
  bool CheckPoseFields(std::size_t first, const char* const* names, const double* v);
  void Ignore(std::string_view name);
  bool Fail(std::string what);
  void ReportCorrupt(long line, const std::string& what);
  void Finish();

  std::string path_;
  ReaderOptions options_;
  detail::TextLines lines_;
  ReadDiagnostics diagnostics_;
  std::string line_;
  Tokens tokens_;
  std::vector<double> ranges_;      ///< readings of the current line
  std::vector<double> remissions_;  ///< parsed for validation, not kept in the Scan
  std::string error_;  ///< why the current line is corrupt; empty if it is not
  long line_number_ = 0;
  bool finished_ = false;
  bool last_line_truncated_ = false;
  double front_max_range_m_ = kNotStatedMaxRangeM;
  double rear_max_range_m_ = kNotStatedMaxRangeM;
  std::optional<Pose2> latest_odom_;  ///< the last ODOM pose, for scans without odometry
};

bool CarmenReader::Next(Scan& scan) {
  detail::LineEnd end = detail::LineEnd::kNewline;
  double skipped_bytes = 0.0;
  while (!finished_ && lines_.Next(line_, end, skipped_bytes)) {
    ++line_number_;
    ++diagnostics_.records;
    error_.clear();
    if (end == detail::LineEnd::kOverlong) {
      ReportCorrupt(line_number_, "line of " + std::to_string(static_cast<long long>(skipped_bytes)) +
                                      " bytes, longer than limits::kMaxLineBytes (" +
                                      std::to_string(limits::kMaxLineBytes) + "): skipped");
      continue;
    }
    // A line cut by a read or gzip error is not trusted, even if it parses.
    const bool cut = end == detail::LineEnd::kEndOfInput && !lines_.input().error().empty();
    if (!cut && ParseLine(scan) && Undamaged()) {
      ++diagnostics_.scans;
      return true;
    }
    if (cut) error_ = "the line is cut by the error that ends the input";
    if (error_.empty()) continue;
    if (end == detail::LineEnd::kEndOfInput) {
      diagnostics_.truncated = true;
      last_line_truncated_ = true;  // its message names the input's error, if any
      error_ = (cut ? "truncated last line (" + lines_.input().error() + "): "
                    : std::string("truncated last line: ")) +
               error_;
    }
    ReportCorrupt(line_number_, error_);
  }
  if (!finished_) Finish();
  return false;
}

/// Returns true if the line was a scan, now in `scan`; otherwise error_ tells if it was corrupt.
bool CarmenReader::ParseLine(Scan& scan) {
  detail::Tokenize(line_, tokens_);
  if (tokens_.empty()) return false;
  const std::string_view name = tokens_[0];
  if (name.front() == '#') {
    Ignore("#");
    return false;
  }
  if (name == "FLASER" || name == "RLASER") return ParseFlaser(scan);
  if (name == "ROBOTLASER1") return ParseRobotLaser1(scan);
  if (name == "ODOM") {
    if (ParseOdom()) ++diagnostics_.odometry;
    return false;
  }
  if (!detail::IsMessageName(name)) return Fail("not a CARMEN message: " + Quote(name));
  if (name == "PARAM" && !ParseParam()) return false;
  Ignore(name);
  return false;
}

// FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_timestamp hostname logger_timestamp
// Beams run counter-clockwise from -90 deg at FlaserIncrement(n). The laser pose fields are not a
// reliable mounting, so T_robot_sensor stays identity.
// The beam spacing of a FLASER/RLASER line of n readings, as CARMEN's own tools take it
// (carmen_laser_get_fov / carmen_laser_get_angle_increment, also GMapping's reader): a SICK
// scanner gives 181 beams at 1 deg or 361 at 0.5 deg over 180 deg; a line of 180 or 360 readings
// is such a scan with its last beam dropped, so it keeps the 1 / 0.5 deg spacing and covers
// -90 .. +89 / +89.5 deg, not 180 deg. Any other count covers 180 deg: pi / (n - 1).
double FlaserIncrement(std::size_t n) {
  if (n == 180) return kPi / 180.0;
  if (n == 360) return kPi / 360.0;
  return n > 1 ? kPi / static_cast<double>(n - 1) : kPi;
}

bool CarmenReader::ParseFlaser(Scan& scan) {
  static const char* const kTail[] = {"x",      "y",          "theta",        "odom_x",
                                      "odom_y", "odom_theta", "ipc_timestamp"};
  const std::string name(tokens_[0]);
  long n = 0;
  if (tokens_.size() < 2 || !ParseCount(tokens_[1], n)) {
    return Fail(name + ": bad reading count " + Quote(tokens_.size() < 2 ? "" : tokens_[1]));
  }
  if (std::string why = detail::CheckBeamCount(n); !why.empty()) return Fail(name + ": " + why);
  const auto count = static_cast<std::size_t>(n);
  if (tokens_.size() != count + kFlaserExtraFields) {
    return Fail(name + ": " + std::to_string(n) + " readings need " +
                std::to_string(count + kFlaserExtraFields) + " fields, found " +
                std::to_string(tokens_.size()));
  }
  if (count == 1) return Fail(name + ": a single reading has no beam spacing");
  double tail[7];
  const std::size_t t = 2 + count;
  if (!ParseSeries(2, count, "reading", ranges_) || !ParseNumbers(t, kTail, 7, tail) ||
      !CheckPoseFields(t, kTail, tail) || !CheckPoseFields(t + 3, kTail + 3, tail + 3) ||
      !CheckStampField(t + 6, kTail[6], tail[6])) {
    return false;
  }
  SensorModel sensor;
  sensor.max_range_m = name == "RLASER" ? rear_max_range_m_ : front_max_range_m_;
  sensor.min_range_m = 0.0;
  sensor.range_noise_m = kNotStatedRangeNoiseM;
  const double increment = FlaserIncrement(count);
  sensor.angular_resolution_rad = increment;
  FillUniformScan(-kPi / 2.0, increment, sensor, ranges_, scan);
  scan.stamp_s = tail[6];
  scan.T_odom_robot = detail::PoseStated(tail + 3) ? std::optional<Pose2>(Pose2(tail[3], tail[4], tail[5]))
                                                   : latest_odom_;  // no odometry in the line
  scan.T_robot_sensor = Pose2();
  scan.source = name;
  return true;
}

// ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range accuracy
//   remission_mode num_readings r... num_remissions rem... laser_pose_x laser_pose_y
//   laser_pose_theta robot_pose_x robot_pose_y robot_pose_theta laser_tv laser_rv
//   forward_safety_dist side_safty_dist turn_axis timestamp hostname logger_timestamp
bool CarmenReader::ParseRobotLaser1(Scan& scan) {
  static const char* const kHead[] = {"laser_type",         "start_angle",   "field_of_view",
                                      "angular_resolution", "maximum_range", "accuracy",
                                      "remission_mode"};
  static const char* const kTail[] = {
      "laser_pose_x", "laser_pose_y", "laser_pose_theta",    "robot_pose_x",
      "robot_pose_y", "robot_pose_theta", "laser_tv",        "laser_rv",
      "forward_safety_dist", "side_safty_dist", "turn_axis", "timestamp"};
  long n = 0;
  long m = 0;
  if (tokens_.size() < 9 || !ParseCount(tokens_[8], n)) {
    return Fail("ROBOTLASER1: bad reading count " + Quote(tokens_.size() < 9 ? "" : tokens_[8]));
  }
  if (std::string why = detail::CheckBeamCount(n); !why.empty()) return Fail("ROBOTLASER1: " + why);
  const auto count = static_cast<std::size_t>(n);
  if (tokens_.size() < count + 10 || !ParseCount(tokens_[9 + count], m)) {
    return Fail("ROBOTLASER1: bad remission count after " + std::to_string(n) + " readings");
  }
  const auto remissions = static_cast<std::size_t>(m);
  const std::size_t expected = count + remissions + kRobotLaserExtraFields;
  if (tokens_.size() != expected) {
    return Fail("ROBOTLASER1: " + std::to_string(n) + " readings and " + std::to_string(m) +
                " remissions need " + std::to_string(expected) + " fields, found " +
                std::to_string(tokens_.size()));
  }
  double head[7];
  double tail[12];
  const std::size_t t = 10 + count + remissions;
  return ParseNumbers(1, kHead, 7, head) && ParseSeries(9, count, "reading", ranges_) &&
         ParseSeries(10 + count, remissions, "remission", remissions_) &&
         ParseNumbers(t, kTail, 12, tail) && CheckPoseFields(t, kTail, tail) &&
         CheckPoseFields(t + 3, kTail + 3, tail + 3) && CheckStampField(t + 11, kTail[11], tail[11]) &&
         BuildRobotLaser1(head, tail, scan);
}

/// The scan of a ROBOTLASER1 line from its parsed header (laser_type .. remission_mode) and
/// trailing fields (laser pose .. timestamp); the readings are in ranges_.
bool CarmenReader::BuildRobotLaser1(const double* head, const double* tail, Scan& scan) {
  const std::size_t count = ranges_.size();
  double increment = head[3];
  if (!(std::isfinite(increment) && increment > 0.0) && count > 1) {
    increment = head[2] / static_cast<double>(count - 1);  // fall back on the field of view
  }
  if (!(std::isfinite(increment) && increment > 0.0) || !std::isfinite(head[1])) {
    return Fail("ROBOTLASER1: no usable beam spacing (start_angle " + Quote(tokens_[2]) +
                ", field_of_view " + Quote(tokens_[3]) + ", angular_resolution " +
                Quote(tokens_[4]) + ")");
  }
  if (std::string why = detail::CheckBeamGeometry(head[1], increment, count); !why.empty()) {
    return Fail("ROBOTLASER1: " + why);
  }
  if (std::isfinite(head[4]) && head[4] > limits::kMaxRangeM) {
    return Fail("ROBOTLASER1: " + detail::CheckMaxRange("maximum_range", tokens_[5], head[4]));
  }
  SensorModel sensor;
  sensor.angular_resolution_rad = increment;
  sensor.min_range_m = 0.0;
  sensor.max_range_m = std::isfinite(head[4]) && head[4] > 0.0 ? head[4] : front_max_range_m_;
  const bool accuracy_ok = std::isfinite(head[5]) && head[5] > 0.0 && head[5] <= limits::kMaxRangeM;
  sensor.range_noise_m = accuracy_ok ? head[5] : kNotStatedRangeNoiseM;
  FillUniformScan(head[1], increment, sensor, ranges_, scan);
  const bool laser_ok = detail::PoseStated(tail);
  const bool robot_ok = detail::PoseStated(tail + 3);
  const Pose2 T_odom_laser = laser_ok ? Pose2(tail[0], tail[1], tail[2]) : Pose2();
  const Pose2 T_odom_robot = robot_ok ? Pose2(tail[3], tail[4], tail[5]) : Pose2();
  scan.stamp_s = tail[11];
  scan.T_odom_robot = robot_ok ? std::optional<Pose2>(T_odom_robot) : latest_odom_;
  scan.T_robot_sensor = laser_ok && robot_ok ? T_odom_robot.Inverse() * T_odom_laser : Pose2();
  scan.source = "ROBOTLASER1";
  return true;
}

// ODOM x y theta tv rv accel timestamp hostname logger_timestamp
bool CarmenReader::ParseOdom() {
  static const char* const kFields[] = {"x", "y", "theta", "tv", "rv", "accel", "timestamp"};
  constexpr std::size_t kOdomFields = 10;
  if (tokens_.size() != kOdomFields) {
    return Fail("ODOM: expected " + std::to_string(kOdomFields) + " fields, found " +
                std::to_string(tokens_.size()));
  }
  double values[7];
  if (!ParseNumbers(1, kFields, 7, values) || !CheckPoseFields(1, kFields, values) ||
      !CheckStampField(7, kFields[6], values[6])) {
    return false;
  }
  if (!detail::PoseStated(values) || !Undamaged()) return false;
  latest_odom_ = Pose2(values[0], values[1], values[2]);
  return true;
}

// PARAM name value [hostname timestamp]: only the laser maximum ranges matter here; a value
// of theirs that is no range within limits::kMaxRangeM makes the record corrupt.
bool CarmenReader::ParseParam() {
  if (tokens_.size() < 3) return true;
  const bool front = tokens_[1] == "robot_front_laser_max";
  if (!front && tokens_[1] != "robot_rear_laser_max") return true;
  const std::string field(tokens_[1]);
  double value = 0.0;
  if (!ParseDouble(tokens_[2], value)) {
    return Fail("PARAM " + field + ": not a number: " + Quote(tokens_[2]));
  }
  if (std::string why = detail::CheckMaxRange(field.c_str(), tokens_[2], value); !why.empty()) {
    return Fail("PARAM " + why);
  }
  (front ? front_max_range_m_ : rear_max_range_m_) = value;
  return true;
}

/// A line that parsed may still hold a control byte in a field the reader does not parse (the
/// hostname, the logger timestamp): no CARMEN writer puts one there, so the line is damaged.
bool CarmenReader::Undamaged() {
  for (std::size_t i = 0; i < line_.size(); ++i) {
    const auto c = static_cast<unsigned char>(line_[i]);
    if ((c < 0x20 && !detail::IsBlank(static_cast<char>(c))) || c == 0x7f) {
      char what[80];
      std::snprintf(what, sizeof what, "control byte 0x%02x at column %zu: a damaged line", c,
                    i + 1);
      return Fail(std::string(tokens_[0]) + ": " + what);
    }
  }
  return true;
}

bool CarmenReader::CheckStampField(std::size_t token, const char* name, double stamp_s) {
  std::string why = CheckStamp(name, tokens_[token], stamp_s);
  return why.empty() || Fail(std::string(tokens_[0]) + ": " + why);
}

/// A pose of three NaN is "not stated"; any other must be within the limits.
bool CarmenReader::CheckPoseFields(std::size_t first, const char* const* names, const double* v) {
  if (!detail::PoseStated(v)) return true;
  std::string why = CheckPose(names, tokens_.data() + first, v);
  return why.empty() || Fail(std::string(tokens_[0]) + ": " + why);
}

bool CarmenReader::ParseNumbers(std::size_t first, const char* const* names, int count,
                                double* out) {
  for (int k = 0; k < count; ++k) {
    const std::string_view token = tokens_[first + static_cast<std::size_t>(k)];
    if (!ParseDouble(token, out[k])) {
      return Fail(std::string(tokens_[0]) + ": " + names[k] + " is not a number: " + Quote(token));
    }
  }
  return true;
}

/// Parses `count` values from token `first` on into `out` (NaN and inf are values too).
bool CarmenReader::ParseSeries(std::size_t first, std::size_t count, const char* what,
                               std::vector<double>& out) {
  out.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    if (!ParseDouble(tokens_[first + i], out[i])) {
      return Fail(std::string(tokens_[0]) + ": " + what + " " + std::to_string(i) +
                  " is not a number: " + Quote(tokens_[first + i]));
    }
  }
  return true;
}

void CarmenReader::Ignore(std::string_view name) {
  auto it = diagnostics_.ignored.find(std::string(name));
  if (it == diagnostics_.ignored.end()) {
    const bool full = diagnostics_.ignored.size() >= kMaxIgnoredNames;
    it = diagnostics_.ignored.emplace(full ? "(other)" : std::string(name), 0).first;
  }
  ++it->second;
}

bool CarmenReader::Fail(std::string what) {
  error_ = std::move(what);
  return false;
}

void CarmenReader::ReportCorrupt(long line, const std::string& what) {
  ++diagnostics_.corrupt;
  if (options_.strict) throw ParseError(path_, line, what);
  if (diagnostics_.messages.size() < static_cast<std::size_t>(options_.max_kept_messages)) {
    diagnostics_.messages.push_back(path_ + (line > 0 ? ":" + std::to_string(line) : "") + ": " +
                                    what);
  }
}

/// At the end of the input: a read or gzip error (a CRC mismatch, a cut stream) is reported with
/// the file; the lines before it were all read.
void CarmenReader::Finish() {
  finished_ = true;
  const detail::DecodedInput& input = lines_.input();
  if (input.error().empty()) return;
  diagnostics_.truncated = diagnostics_.truncated || input.truncated();
  if (!last_line_truncated_) ReportCorrupt(0, input.error());
}

}  // namespace

namespace {
void CheckOptions(const ReaderOptions& options) {
  if (options.max_kept_messages < 0) {
    ThrowIfInvalid({{"ReaderOptions.max_kept_messages", std::to_string(options.max_kept_messages),
                     "must be >= 0"}});
  }
}
}  // namespace

std::unique_ptr<LogReader> OpenRawCarmenLog(const std::string& path, const ReaderOptions& options) {
  CheckOptions(options);
  return std::make_unique<CarmenReader>(path, detail::OpenRawFile(path), options);
}

std::unique_ptr<LogReader> OpenRawCarmenBuffer(std::string_view data, const std::string& name,
                                               const ReaderOptions& options) {
  CheckOptions(options);
  return std::make_unique<CarmenReader>(name, detail::MemoryInput(data), options);
}

}  // namespace navmap::io
