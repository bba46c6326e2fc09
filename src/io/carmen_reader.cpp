/// @file
/// Streaming reader of CARMEN text logs, plain or gzip (both read through zlib).
///
/// Messages read: FLASER and RLASER (`n r_1..r_n x y theta odom_x odom_y odom_theta
/// ipc_timestamp hostname logger_timestamp`), ROBOTLASER1 (its own start angle, resolution and
/// maximum range) and ODOM. PARAM `robot_front_laser_max` / `robot_rear_laser_max` state the
/// maximum range of later FLASER / RLASER scans (OpenCarmenLog checks it against the data). Comments and every other message are counted
/// in ReadDiagnostics::ignored. Numbers are parsed with std::from_chars on the line buffer.

#include <algorithm>
#include <zlib.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"

namespace navmap::io {
namespace {

constexpr double kPi = 3.14159265358979323846;
/// What a FLASER line does not state: no range limit (a PARAM may give one), no noise figure.
/// OpenCarmenLog's sensor-model resolution infers both from the data.
constexpr double kNotStatedMaxRangeM = std::numeric_limits<double>::infinity();
constexpr double kNotStatedRangeNoiseM = 0.0;
constexpr unsigned kChunkBytes = 1u << 16;
/// Distinct message names kept in ReadDiagnostics::ignored; any further ones count as "(other)".
constexpr std::size_t kMaxIgnoredNames = 64;
/// Fields of a FLASER/RLASER line besides the readings: name, n and the 9 trailing fields.
constexpr std::size_t kFlaserExtraFields = 11;
/// Fields of a ROBOTLASER1 line besides readings and remissions.
constexpr std::size_t kRobotLaserExtraFields = 24;

using Tokens = std::vector<std::string_view>;

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// Splits `line` at blanks into `tokens` (views into `line`).
void Tokenize(std::string_view line, Tokens& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (true) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    if (i == line.size()) return;
    const std::size_t begin = i;
    while (i < line.size() && !IsBlank(line[i])) ++i;
    tokens.push_back(line.substr(begin, i - begin));
  }
}

/// Parses a whole token as a double: fixed or exponent notation, `nan`/`inf` in any case and an
/// optional sign. Magnitudes beyond double become +-inf or 0, as with strtod.
bool ParseDouble(std::string_view token, double& value) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  if (begin != end && *begin == '+') ++begin;
  if (begin == end || *begin == '+' || (token.front() == '+' && *begin == '-')) return false;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ptr != end) return false;
  if (ec == std::errc::result_out_of_range) {
    value = std::strtod(std::string(begin, end).c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

/// Parses a whole token as a count >= 0.
bool ParseCount(std::string_view token, long& value) {
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && ptr == token.data() + token.size() && value >= 0;
}

/// `token` quoted for a message: at most 32 characters, unprintable bytes as '?'.
std::string Quote(std::string_view token) {
  constexpr std::size_t kMaxShown = 32;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < kMaxShown; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (token.size() > kMaxShown) out += "...";
  return out + "'";
}

/// CARMEN message names are identifiers such as FLASER, ROBOTLASER1, NEFF.
bool IsMessageName(std::string_view name) {
  if (name.size() > 64 || !(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_')) {
    return false;
  }
  for (const char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

bool AllFinite(const double* values, int count) {
  for (int i = 0; i < count; ++i) {
    if (!std::isfinite(values[i])) return false;
  }
  return true;
}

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

/// Reads a plain or gzip file line by line through zlib, with no limit on the line length.
class GzLines {
 public:
  explicit GzLines(const std::string& path) : chunk_(kChunkBytes) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw ParseError(path, 0, "is a directory");
    errno = 0;
    file_ = gzopen(path.c_str(), "rb");
    if (file_ == nullptr) {
      throw ParseError(path, 0, std::string("cannot open: ") +
                                    (errno != 0 ? std::strerror(errno) : "out of memory"));
    }
    gzbuffer(file_, kChunkBytes);
    file_bytes_ = static_cast<double>(std::filesystem::file_size(path, ec));
  }
  ~GzLines() { gzclose(file_); }

  /// Fraction of the (compressed) file read so far, or -1 if its size is unknown.
  [[nodiscard]] double Fraction() const {
    if (!(file_bytes_ > 0.0)) return -1.0;
    return std::min(1.0, static_cast<double>(gzoffset(file_)) / file_bytes_);
  }
  GzLines(const GzLines&) = delete;
  GzLines& operator=(const GzLines&) = delete;

  /// Reads the next line, without its '\n', into `line`; `complete` is false when the file ends
  /// before a '\n'. Returns false at the end of the file or at a read error (see error()).
  bool Next(std::string& line, bool& complete) {
    line.clear();
    while (true) {
      if (begin_ == end_ && !Refill()) {
        complete = false;
        return !line.empty();
      }
      const char* start = chunk_.data() + begin_;
      const std::size_t available = end_ - begin_;
      const void* newline = std::memchr(start, '\n', available);
      const std::size_t used =
          newline != nullptr ? static_cast<std::size_t>(static_cast<const char*>(newline) - start)
                             : available;
      line.append(start, used);
      if (newline != nullptr) {
        begin_ += used + 1;
        complete = true;
        return true;
      }
      begin_ = end_;
    }
  }

  /// Empty, or why reading stopped early (e.g. a gzip stream that ends unexpectedly).
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  bool Refill() {
    if (eof_) return false;
    const int size = gzread(file_, chunk_.data(), kChunkBytes);
    if (size > 0) {
      begin_ = 0;
      end_ = static_cast<std::size_t>(size);
      return true;
    }
    const int read_errno = errno;
    eof_ = true;
    int code = Z_OK;
    const char* message = gzerror(file_, &code);
    if (code == Z_ERRNO) {
      error_ = std::strerror(read_errno);
    } else if (code == Z_BUF_ERROR) {
      error_ = "compressed stream ends unexpectedly";
    } else if (code != Z_OK && code != Z_STREAM_END) {
      error_ = message != nullptr ? message : "read error";
    }
    return false;
  }

  gzFile file_ = nullptr;
  double file_bytes_ = 0.0;
  std::vector<char> chunk_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  bool eof_ = false;
  std::string error_;
};

class CarmenReader final : public LogReader {
 public:
  CarmenReader(const std::string& path, const ReaderOptions& options)
      : path_(path), options_(options), lines_(path) {}

  bool Next(Scan& scan) override;
  [[nodiscard]] const ReadDiagnostics& diagnostics() const override { return diagnostics_; }
  [[nodiscard]] LogFormat format() const override { return LogFormat::kCarmen; }
  [[nodiscard]] const std::string& path() const override { return path_; }
  [[nodiscard]] double progress() const override { return lines_.Fraction(); }

 private:
  bool ParseLine(Scan& scan);
  bool ParseFlaser(Scan& scan);
  bool ParseRobotLaser1(Scan& scan);
  bool BuildRobotLaser1(const double* head, const double* tail, Scan& scan);
  void ParseOdom();
  void ParseParam();
  bool ParseNumbers(std::size_t first, const char* const* names, int count, double* out);
  bool ParseSeries(std::size_t first, std::size_t count, const char* what,
                   std::vector<double>& out);
  void Ignore(std::string_view name);
  bool Fail(std::string what);
  void ReportCorrupt(long line, const std::string& what);
  void Finish();

  std::string path_;
  ReaderOptions options_;
  GzLines lines_;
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
  bool complete = true;
  while (!finished_ && lines_.Next(line_, complete)) {
    ++line_number_;
    ++diagnostics_.records;
    error_.clear();
    if (ParseLine(scan)) {
      ++diagnostics_.scans;
      return true;
    }
    if (error_.empty()) continue;
    if (!complete) {
      diagnostics_.truncated = true;
      last_line_truncated_ = true;
      error_ = "truncated last line: " + error_;
    }
    ReportCorrupt(line_number_, error_);
  }
  if (!finished_) Finish();
  return false;
}

/// Returns true if the line was a scan, now in `scan`; otherwise error_ tells if it was corrupt.
bool CarmenReader::ParseLine(Scan& scan) {
  Tokenize(line_, tokens_);
  if (tokens_.empty()) return false;
  const std::string_view name = tokens_[0];
  if (name.front() == '#') {
    Ignore("#");
    return false;
  }
  if (name == "FLASER" || name == "RLASER") return ParseFlaser(scan);
  if (name == "ROBOTLASER1") return ParseRobotLaser1(scan);
  if (name == "ODOM") {
    ParseOdom();
    return false;
  }
  if (!IsMessageName(name)) return Fail("not a CARMEN message: " + Quote(name));
  if (name == "PARAM") ParseParam();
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
  return n > 1 ? kPi / static_cast<double>(n - 1) : kPi;  // 0: empty
}

bool CarmenReader::ParseFlaser(Scan& scan) {
  static const char* const kTail[] = {"x",      "y",          "theta",        "odom_x",
                                      "odom_y", "odom_theta", "ipc_timestamp"};
  const std::string name(tokens_[0]);
  long n = 0;
  if (tokens_.size() < 2 || !ParseCount(tokens_[1], n)) {
    return Fail(name + ": bad reading count " + Quote(tokens_.size() < 2 ? "" : tokens_[1]));
  }
  const auto count = static_cast<std::size_t>(n);
  if (tokens_.size() != count + kFlaserExtraFields) {
    return Fail(name + ": " + std::to_string(n) + " readings need " +
                std::to_string(count + kFlaserExtraFields) + " fields, found " +
                std::to_string(tokens_.size()));
  }
  if (count == 1) return Fail(name + ": a single reading has no beam spacing");
  double tail[7];
  if (!ParseSeries(2, count, "reading", ranges_) || !ParseNumbers(2 + count, kTail, 7, tail)) {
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
  if (AllFinite(tail + 3, 3)) {
    scan.T_odom_robot = Pose2(tail[3], tail[4], tail[5]);
  } else {
    scan.T_odom_robot = latest_odom_;  // no usable odometry in the line
  }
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
  return ParseNumbers(1, kHead, 7, head) && ParseSeries(9, count, "reading", ranges_) &&
         ParseSeries(10 + count, remissions, "remission", remissions_) &&
         ParseNumbers(10 + count + remissions, kTail, 12, tail) &&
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
  SensorModel sensor;
  sensor.angular_resolution_rad = increment;
  sensor.min_range_m = 0.0;
  sensor.max_range_m = std::isfinite(head[4]) && head[4] > 0.0 ? head[4] : front_max_range_m_;
  sensor.range_noise_m = std::isfinite(head[5]) && head[5] > 0.0 ? head[5] : kNotStatedRangeNoiseM;
  FillUniformScan(head[1], increment, sensor, ranges_, scan);
  const bool laser_ok = AllFinite(tail, 3);
  const bool robot_ok = AllFinite(tail + 3, 3);
  const Pose2 T_odom_laser(tail[0], tail[1], tail[2]);
  const Pose2 T_odom_robot(tail[3], tail[4], tail[5]);
  scan.stamp_s = tail[11];
  scan.T_odom_robot = robot_ok ? std::optional<Pose2>(T_odom_robot) : latest_odom_;
  scan.T_robot_sensor = laser_ok && robot_ok ? T_odom_robot.Inverse() * T_odom_laser : Pose2();
  scan.source = "ROBOTLASER1";
  return true;
}

// ODOM x y theta tv rv accel timestamp hostname logger_timestamp
void CarmenReader::ParseOdom() {
  static const char* const kFields[] = {"x", "y", "theta", "tv", "rv", "accel", "timestamp"};
  constexpr std::size_t kOdomFields = 10;
  if (tokens_.size() != kOdomFields) {
    Fail("ODOM: expected " + std::to_string(kOdomFields) + " fields, found " +
         std::to_string(tokens_.size()));
    return;
  }
  double values[7];
  if (!ParseNumbers(1, kFields, 7, values)) return;
  if (!AllFinite(values, 3)) return;
  latest_odom_ = Pose2(values[0], values[1], values[2]);
  ++diagnostics_.odometry;
}

// PARAM name value [hostname timestamp]: only the laser maximum ranges matter here.
void CarmenReader::ParseParam() {
  if (tokens_.size() < 3) return;
  double value = 0.0;
  if (!ParseDouble(tokens_[2], value) || !std::isfinite(value) || value <= 0.0) return;
  if (tokens_[1] == "robot_front_laser_max") front_max_range_m_ = value;
  if (tokens_[1] == "robot_rear_laser_max") rear_max_range_m_ = value;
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
    diagnostics_.messages.push_back(path_ + ":" + std::to_string(line) + ": " + what);
  }
}

/// At the end of the file: a read error (e.g. a cut gzip stream) means the log is truncated.
void CarmenReader::Finish() {
  finished_ = true;
  if (lines_.error().empty()) return;
  diagnostics_.truncated = true;
  if (!last_line_truncated_) ReportCorrupt(line_number_ + 1, lines_.error());
}

}  // namespace

std::unique_ptr<LogReader> OpenRawCarmenLog(const std::string& path, const ReaderOptions& options) {
  if (options.max_kept_messages < 0) {
    ThrowIfInvalid({{"ReaderOptions.max_kept_messages", std::to_string(options.max_kept_messages),
                     "must be >= 0"}});
  }
  return std::make_unique<CarmenReader>(path, options);
}

}  // namespace navmap::io
