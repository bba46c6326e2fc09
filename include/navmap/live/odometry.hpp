#pragma once
/// @file
/// Odometry in live mode: a time-ordered buffer of (stamp, T_odom_robot) samples that the robot
/// stack pushes as they arrive, queried at scan stamps by interpolation, and a byte-fed reader
/// of the text stream `stamp x y theta` (one sample per line, '#' comments) that navmap_live
/// reads from `--odometry tcp://HOST:PORT`.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/params/table.hpp"

namespace navmap::live {

struct OdometrySample {
  double stamp_s = 0.0;  ///< same clock as the scans' stamp_s
  Pose2 T_odom_robot;
};

struct OdometryBufferParams {
  /// Samples older than the last query's stamp minus this are dropped (queries come in stamp
  /// order: scans are processed in order), > 0.
  double horizon_s = 10.0;
  std::size_t max_samples = 100000;  ///< the oldest samples beyond this are dropped, >= 2
  double max_gap_s = 1.0;            ///< no interpolation across a larger gap between samples, > 0
  /// Beyond the newest sample (or before the oldest), at most this far, >= 0.
  double max_extrapolation_s = 0.05;

  [[nodiscard]] std::vector<Violation> Validate() const;
};

}  // namespace navmap::live

namespace navmap {
template <>
struct params::Table<live::OdometryBufferParams> {
  static constexpr const char* kName = "OdometryBufferParams";
  using O = live::OdometryBufferParams;
  using R = params::Range<O>;
  static constexpr auto kFields = std::make_tuple(
      params::Number("horizon_s", &O::horizon_s, "s", R::Gt(0),
                     "samples older than the last query's stamp minus this are dropped"),
      params::Number("max_samples", &O::max_samples, "count", R::Ge(2),
                     "the oldest samples beyond this are dropped"),
      params::Number("max_gap_s", &O::max_gap_s, "s", R::Gt(0),
                     "no interpolation across a larger gap between samples"),
      params::Number("max_extrapolation_s", &O::max_extrapolation_s, "s", R::Ge(0),
                     "beyond the newest sample (or before the oldest), at most this far"));
};
}  // namespace navmap

namespace navmap::live {

inline std::vector<Violation> OdometryBufferParams::Validate() const {
  return params::ValidateFields(*this);
}

/// What the buffer was given and asked.
struct OdometryBufferStats {
  long pushed = 0;        ///< samples accepted
  long out_of_order = 0;  ///< samples whose stamp did not increase: dropped
  long interpolated = 0;  ///< queries answered between two samples (or on one)
  long extrapolated = 0;  ///< queries answered past the newest sample or before the oldest
  long misses = 0;        ///< queries with no answer (in a gap, too far before or ahead)
};

/// Samples in increasing stamp order. Queries interpolate linearly in x, y and along the
/// shortest arc in theta, which is exact for the constant-velocity arcs between two samples of
/// a high-rate odometry to first order.
class OdometryBuffer {
 public:
  /// Throws InvalidArgument for bad params.
  explicit OdometryBuffer(const OdometryBufferParams& params = {});

  /// False (and counted) when `stamp_s` is not after the newest sample, or not finite.
  bool Push(double stamp_s, const Pose2& T_odom_robot);
  /// T_odom_robot at `stamp_s`, or nothing when the buffer cannot say (see the params).
  std::optional<Pose2> At(double stamp_s);
  /// A sample within this of a stamp is at the stamp [s]: the resolution of the scanners'
  /// clocks and of the odometry lines (a scan and the sample sent with it, one stamp written in
  /// text, the other counted in microseconds).
  static constexpr double kSameInstantS = 1e-6;

  /// A sample at or after `stamp_s` (within kSameInstantS) has arrived: At(stamp_s) needs no
  /// extrapolation.
  [[nodiscard]] bool Covers(double stamp_s) const {
    return !samples_.empty() && samples_.back().stamp_s >= stamp_s - kSameInstantS;
  }
  [[nodiscard]] bool empty() const { return samples_.empty(); }
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  [[nodiscard]] const OdometrySample& newest() const { return samples_.back(); }
  [[nodiscard]] const OdometryBufferStats& stats() const { return stats_; }
  [[nodiscard]] const OdometryBufferParams& params() const { return params_; }

 private:
  OdometryBufferParams params_;
  std::deque<OdometrySample> samples_;
  OdometryBufferStats stats_;
};

/// Parses one line `stamp x y theta` (whitespace separated, finite numbers, theta in radians;
/// |stamp| <= limits::kMaxStampS, |x|, |y|, |theta| <= limits::kMaxCoordinateM). Returns false
/// and says why in `error` for anything else.
bool ParseOdometryLine(std::string_view line, OdometrySample& out, std::string& error);

/// Formats a sample as the line ParseOdometryLine reads (µs stamps; the pose to the last bit:
/// it reads back as the same doubles), with the newline.
std::string FormatOdometryLine(const OdometrySample& sample);

/// Splits a byte stream into lines and parses them. Empty lines and lines starting with '#' are
/// skipped; bad lines are counted and the first few messages kept, never thrown.
class OdometryLineReader {
 public:
  struct Stats {
    long lines = 0;  ///< lines parsed into samples
    /// Lines that are not `stamp x y theta` (non-finite or out-of-limit values included), or
    /// longer than 4 KiB.
    long bad_lines = 0;
    long truncated = 0;  ///< a partial line dropped by Reset() (lost connection)
  };

  /// Returns the samples completed by these bytes, in order.
  std::vector<OdometrySample> Feed(const std::uint8_t* data, std::size_t size);
  std::vector<OdometrySample> Feed(std::string_view bytes) {
    return Feed(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  /// The stream was cut: a partial line is dropped and counted.
  void Reset();

  [[nodiscard]] const Stats& stats() const { return stats_; }
  /// Up to 10 messages "line N: why" about bad lines (N counts from the first byte fed).
  [[nodiscard]] const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::string line_;
  bool overlong_ = false;
  long line_number_ = 0;
  Stats stats_;
  std::vector<std::string> errors_;
};

}  // namespace navmap::live
