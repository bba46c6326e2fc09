/// @file
/// The sensor model of a log, resolved from what the user says, what the log states and what
/// the data shows (OpenLog, OpenCarmenLog, OpenMrptRawlog).
///
/// - No-return codes. Scanners write "no echo" as a fixed reading: 81.91 m (SICK cm mode, which
///   reserves 8183-8191 for error codes), 50.0, 32.767 (an int16 in mm), ... A real echo varies
///   from beam to beam with the noise and the geometry, so a value that repeats exactly, at the
///   very top of the log's readings, many times more often than any value just below it, is a
///   code. A wall that happens to be the farthest thing seen spreads its readings over many
///   values near the top and is no code. When the top lies in SICK's reserved band, the whole
///   band is "no return".
/// - A stated limit (PARAM robot_front_laser_max, a rawlog's maxRange) is the navigation stack's
///   more often than the scanner's: when valid readings beyond it are common, it is reported and
///   not applied.
/// - Range noise not stated: estimated from the scans (navmap/scan/range_noise.hpp), refined as
///   the log streams.
/// The first ReaderOptions::infer_scans scans are read ahead for these decisions; later scans
/// keep refining them (a code first seen later applies from then on, and the report says so).

#include <cmath>
#include <deque>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/limits.hpp"
#include "navmap/scan/range_noise.hpp"
#include "navmap/segmentation/params.hpp"

namespace navmap::io {
namespace {

/// Range noise used when neither the user, the log nor the data gives one: a SICK LMS's.
constexpr double kDefaultRangeNoiseM = 0.01;
/// Readings counted for the code test: those within this fraction below the top reading.
constexpr double kTopWindow = 0.1;
/// A code repeats at least this often, and this many times more often than any single value
/// in the window below it.
constexpr long kMinCodeBeams = 20;
constexpr long kCodeDominance = 10;
/// Distinct values kept in the window (the lowest are dropped beyond).
constexpr std::size_t kMaxTopValues = 20000;
/// Distinct stated limits checked against the data (a log states one or two).
constexpr std::size_t kMaxStatedLimits = 8;
/// A stated limit is contradicted when this fraction of the positive readings (and at least
/// kMinCodeBeams of them) lie beyond it, codes excluded.
constexpr double kContradictionFraction = 0.01;

/// SICK's reserved error-code bands: cm mode 8183-8191 cm, mm mode 8183-8191 mm.
struct Band {
  double low_m, high_m;
};
constexpr Band kSickBands[] = {{81.83, 81.91}, {8.183, 8.191}};

using detail::Num;  // the parameters' number format (segmentation/params.hpp)

/// Statistics of the readings near the top of a log's range, for the no-return code.
class TopReadings {
 public:
  void Observe(const Scan& scan, double stated_max_m) {
    if (stated_max_m <= limits::kMaxRangeM && above_stated_.size() < kMaxStatedLimits) {
      above_stated_.emplace(stated_max_m, 0);
    }
    for (const double r : scan.ranges_m) {
      // Beyond limits::kMaxRangeM a reading is no echo (ClassifyBeam: no return), whatever
      // value it repeats: it neither makes a code nor contradicts a stated limit.
      if (!(r > 0.0 && r <= limits::kMaxRangeM)) continue;
      ++positive_;
      for (auto& [limit, above] : above_stated_) above += r > limit ? 1 : 0;
      if (r > top_) {
        top_ = r;
        const auto end = counts_.lower_bound((1.0 - kTopWindow) * top_);
        for (auto it = counts_.begin(); it != end; ++it) Unhistogram(it->second);
        counts_.erase(counts_.begin(), end);
      }
      if (r >= (1.0 - kTopWindow) * top_) {
        long& count = counts_[r];
        if (count > 0) Unhistogram(count);
        ++histogram_[++count];
        if (counts_.size() > kMaxTopValues) {
          Unhistogram(counts_.begin()->second);
          counts_.erase(counts_.begin());
        }
      }
    }
  }

  /// The no-return code the readings show so far, with its rule, if any. The code is the
  /// lowest reading that is "no return" (everything at or above it is).
  [[nodiscard]] std::optional<std::pair<double, const char*>> Code() const {
    if (counts_.empty()) return std::nullopt;
    for (const Band& band : kSickBands) {
      if (top_ >= band.low_m - 1e-9 && top_ <= band.high_m + 1e-9) {
        return std::make_pair(band.low_m, "SICK reserved band");
      }
    }
    // The largest count of a value below the top: the largest count of all, unless only the
    // top has it, then the next largest.
    const long at_top = counts_.rbegin()->second;
    const auto most = histogram_.rbegin();
    long below = most->first;
    if (most->first == at_top && most->second == 1) {
      below = std::next(most) != histogram_.rend() ? std::next(most)->first : 0;
    }
    if (at_top >= kMinCodeBeams && at_top >= kCodeDominance * std::max(1L, below)) {
      return std::make_pair(top_, "repeated maximum");
    }
    return std::nullopt;
  }

  /// Readings at or above `value` (only meaningful within the top window).
  [[nodiscard]] long CountFrom(double value) const {
    long n = 0;
    for (auto it = counts_.lower_bound(value - 1e-9); it != counts_.end(); ++it) n += it->second;
    return n;
  }
  /// Whether the stated limit `limit_m` is contradicted by the data, codes at or above `code`
  /// excluded.
  [[nodiscard]] bool Contradicts(double limit_m, std::optional<double> code) const {
    const auto it = above_stated_.find(limit_m);
    if (it == above_stated_.end()) return false;
    long above = it->second;
    if (code && *code > limit_m) above -= CountFrom(*code);
    const double share = positive_ > 0 ? static_cast<double>(above) / static_cast<double>(positive_) : 0.0;
    return above >= kMinCodeBeams && share >= kContradictionFraction;
  }
  [[nodiscard]] long Above(double limit_m) const {
    const auto it = above_stated_.find(limit_m);
    return it == above_stated_.end() ? 0 : it->second;
  }
  [[nodiscard]] double top() const { return top_; }
  [[nodiscard]] long positive() const { return positive_; }

 private:
  /// One value's count leaves the histogram.
  void Unhistogram(long count) {
    const auto it = histogram_.find(count);
    if (--it->second == 0) histogram_.erase(it);
  }

  std::map<double, long> counts_;  ///< exact values in [(1 - kTopWindow) top, top]
  std::map<long, long> histogram_;  ///< how many values of counts_ have each count
  double top_ = 0.0;
  long positive_ = 0;
  std::map<double, long> above_stated_;  ///< readings beyond each stated limit seen
};

/// Counts what the stamps look like.
class StampCheck {
 public:
  void Add(double stamp_s, SensorReport& r) {
    ++count_;
    if (!std::isfinite(stamp_s)) {
      ++r.stamps_not_finite;
    } else {
      if (stamp_s == 0.0) ++r.stamps_zero;
      if (has_last_ && stamp_s == last_) ++r.stamps_repeated;
      if (has_last_ && stamp_s < last_) ++r.stamps_back;
      if (!has_first_) first_ = stamp_s;
      has_first_ = true;
      all_same_ = all_same_ && stamp_s == first_;
      last_ = stamp_s;
      has_last_ = true;
    }
    r.timestamps = Status(r);
  }

 private:
  [[nodiscard]] TimestampStatus Status(const SensorReport& r) const {
    if (r.stamps_not_finite > 0) return TimestampStatus::kNotFinite;
    if (count_ > 1 && r.stamps_zero == count_) return TimestampStatus::kZero;
    if (count_ > 1 && all_same_) return TimestampStatus::kConstant;
    if (r.stamps_back > 0) return TimestampStatus::kGoingBack;
    if (r.stamps_repeated > 0) return TimestampStatus::kRepeated;
    return TimestampStatus::kIncreasing;
  }

  long count_ = 0;
  bool has_first_ = false, has_last_ = false, all_same_ = true;
  double first_ = 0.0, last_ = 0.0;
};

bool IsFlaserScan(const Scan& scan) { return scan.source == "FLASER" || scan.source == "RLASER"; }

class ResolvedReader final : public LogReader {
 public:
  ResolvedReader(std::unique_ptr<LogReader> raw, const ReaderOptions& options)
      : raw_(std::move(raw)), options_(options) {}

  bool Next(Scan& scan) override {
    if (!primed_) Prime();
    if (ahead_.empty() && pending_error_) {
      // A strict reader's error met while reading ahead, after the scans before it.
      std::exception_ptr error = pending_error_;
      pending_error_ = nullptr;
      std::rethrow_exception(error);
    }
    if (!ahead_.empty()) {
      scan = std::move(ahead_.front());
      ahead_.pop_front();
    } else {
      if (!raw_->Next(scan)) return false;
      Observe(scan);
      Resolve(scan);
    }
    ApplyNoise(scan);
    CountNoReturn(scan);
    stamps_.Add(scan.stamp_s, report_);
    ++returned_;
    return true;
  }
  [[nodiscard]] const ReadDiagnostics& diagnostics() const override { return raw_->diagnostics(); }
  [[nodiscard]] LogFormat format() const override { return raw_->format(); }
  [[nodiscard]] const std::string& path() const override { return raw_->path(); }
  [[nodiscard]] double progress() const override { return raw_->progress(); }
  [[nodiscard]] const SensorReport& sensor_report() const override { return report_; }

 private:
  // Reads the first scans ahead and decides the model from them.
  void Prime() {
    Scan scan;
    try {
      while (static_cast<int>(ahead_.size()) < options_.infer_scans && raw_->Next(scan)) {
        Observe(scan);
        ahead_.push_back(std::move(scan));
        scan = Scan();
      }
    } catch (const ParseError&) {
      pending_error_ = std::current_exception();  // thrown once the scans before it are out
    }
    primed_ = true;
    for (Scan& s : ahead_) Resolve(s);
  }

  // The raw scan's readings and stated limit enter the statistics.
  void Observe(const Scan& scan) {
    top_.Observe(scan, scan.sensor.max_range_m);
    if (!code_) {
      if (const auto code = top_.Code()) {
        code_ = code->first;
        report_.no_return_code_m = code->first;
        report_.no_return_rule = code->second;
        report_.no_return_code_from_scan = primed_ ? returned_ : 0;
        report_.notes.push_back("no-return code " + Num(code->first) + " m (" + code->second +
                                ": " + std::to_string(top_.CountFrom(code->first)) +
                                " readings)" +
                                (report_.no_return_code_from_scan > 0
                                     ? ", from scan " + std::to_string(report_.no_return_code_from_scan)
                                     : std::string()));
      }
    }
  }

  // The geometry and the range limits of one scan; its beams reclassified; the noise estimate
  // refined with it.
  void Resolve(Scan& scan) {
    const SensorOverrides& o = options_.sensor;
    SensorModel& m = scan.sensor;
    if (o.fov_rad && IsFlaserScan(scan) && scan.size() > 1) SetFieldOfView(*o.fov_rad, scan);
    report_.fov_rad = scan.size() > 1 ? std::abs(scan.angles_rad.back() - scan.angles_rad.front()) : 0.0;
    report_.fov_source = o.fov_rad && IsFlaserScan(scan)
                             ? ValueSource::kFlag
                             : (IsFlaserScan(scan) ? ValueSource::kDefault : ValueSource::kLog);
    if (o.T_robot_sensor) scan.T_robot_sensor = *o.T_robot_sensor;
    report_.T_robot_sensor = scan.T_robot_sensor;
    report_.sensor_pose_source = o.T_robot_sensor ? ValueSource::kFlag
                                 : IsFlaserScan(scan) ? ValueSource::kDefault
                                                      : ValueSource::kLog;
    const bool contradicted = ResolveMaxRange(m);
    if (o.min_range_m) {
      m.min_range_m = *o.min_range_m;
      report_.min_range_source = ValueSource::kFlag;
    } else {
      report_.min_range_source = m.min_range_m > 0.0 ? ValueSource::kLog : ValueSource::kDefault;
    }
    report_.min_range_m = m.min_range_m;
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const BeamStatus s = scan.status[i];
      if (s == BeamStatus::kValid || s == BeamStatus::kBelowMin ||
          (s == BeamStatus::kMaxRange && contradicted)) {
        scan.status[i] = ClassifyBeam(scan.ranges_m[i], m);
      }
    }
    // The noise, or its growth with range, not stated: estimated from the data.
    if ((!o.range_noise_m && !(m.range_noise_m > 0.0)) ||
        (!o.range_noise_per_m && m.range_noise_per_m < 0.0)) {
      noise_.Add(scan);
    }
  }

  // Returns whether the stated limit was dropped.
  bool ResolveMaxRange(SensorModel& m) {
    const SensorOverrides& o = options_.sensor;
    // A stated limit beyond limits::kMaxRangeM (a rawlog's maxRange of 1e300) states nothing.
    const double stated = m.max_range_m <= limits::kMaxRangeM
                              ? m.max_range_m
                              : std::numeric_limits<double>::infinity();
    if (o.max_range_m) {
      m.max_range_m = *o.max_range_m;
      report_.max_range_source = ValueSource::kFlag;
      report_.max_range_m = m.max_range_m;
      return stated > m.max_range_m;
    }
    bool contradicted = false;
    if (std::isfinite(stated) && top_.Contradicts(stated, code_)) {
      contradicted = true;
      if (!report_.contradicted_max_range_m) {
        report_.contradicted_max_range_m = stated;
        report_.notes.push_back("the log states a maximum range of " + Num(stated) + " m, but " +
                                std::to_string(top_.Above(stated)) + " of " +
                                std::to_string(top_.positive()) + " readings lie beyond it (up to " +
                                Num(top_.top()) + " m): not applied");
      }
    }
    const double limit = std::isfinite(stated) && !contradicted ? stated
                                                                : std::numeric_limits<double>::infinity();
    if (code_ && *code_ < limit) {
      m.max_range_m = *code_;
      report_.max_range_source = ValueSource::kInferred;
    } else {
      m.max_range_m = limit;
      report_.max_range_source = std::isfinite(limit) ? ValueSource::kLog : ValueSource::kDefault;
    }
    report_.max_range_m = m.max_range_m;
    return contradicted;
  }

  void ApplyNoise(Scan& scan) { ResolveRangeNoise(options_.sensor, noise_, scan.sensor, report_); }

  void CountNoReturn(const Scan& scan) {
    for (const BeamStatus s : scan.status) report_.no_return_beams += s == BeamStatus::kMaxRange ? 1 : 0;
  }

  // Beams evenly over `fov_rad`, about the middle of the current ones.
  static void SetFieldOfView(double fov_rad, Scan& scan) {
    const std::size_t n = scan.size();
    const double middle = 0.5 * (scan.angles_rad.front() + scan.angles_rad.back());
    const double step = fov_rad / static_cast<double>(n - 1);
    for (std::size_t i = 0; i < n; ++i) {
      scan.angles_rad[i] = middle - 0.5 * fov_rad + static_cast<double>(i) * step;
    }
    scan.sensor.angular_resolution_rad = step;
  }

  std::unique_ptr<LogReader> raw_;
  ReaderOptions options_;
  SensorReport report_;
  std::deque<Scan> ahead_;
  std::exception_ptr pending_error_;
  bool primed_ = false;
  long returned_ = 0;
  TopReadings top_;
  std::optional<double> code_;
  RangeNoiseEstimator noise_;
  StampCheck stamps_;
};

void Check(std::vector<Violation>& out, bool ok, const char* field, double value, const char* rule) {
  detail::Check(out, ok, std::string("SensorOverrides.") + field, value, rule);
}

}  // namespace

const char* ToString(ValueSource source) {
  switch (source) {
    case ValueSource::kDefault: return "default";
    case ValueSource::kLog: return "log";
    case ValueSource::kInferred: return "inferred";
    case ValueSource::kFlag: return "flag";
  }
  return "?";
}

const char* ToString(TimestampStatus status) {
  switch (status) {
    case TimestampStatus::kIncreasing: return "increasing";
    case TimestampStatus::kZero: return "zero";
    case TimestampStatus::kConstant: return "constant";
    case TimestampStatus::kRepeated: return "repeated";
    case TimestampStatus::kGoingBack: return "going back";
    case TimestampStatus::kNotFinite: return "not finite";
  }
  return "?";
}

std::vector<Violation> SensorOverrides::Validate() const {
  std::vector<Violation> out = params::ValidateFields(*this);
  // Beyond the table: a rule on two optional fields, and a pose.
  if (max_range_m && min_range_m && *max_range_m > 0.0) {
    Check(out, *max_range_m > *min_range_m, "max_range_m", *max_range_m,
          "must be > min_range_m");
  }
  if (T_robot_sensor) {
    Check(out, Scan::PoseWithinLimits(*T_robot_sensor), "T_robot_sensor", T_robot_sensor->x(),
          "must be finite and within limits::kMaxCoordinateM");
  }
  return out;
}

const SensorReport& LogReader::sensor_report() const {
  static const SensorReport kNone;
  return kNone;
}

namespace {
const ReaderOptions& Validated(const ReaderOptions& options) {
  std::vector<Violation> violations = options.sensor.Validate();
  if (options.infer_scans < 1) {
    violations.push_back(
        {"ReaderOptions.infer_scans", std::to_string(options.infer_scans), "must be >= 1"});
  }
  ThrowIfInvalid(violations);
  return options;
}
}  // namespace

std::unique_ptr<LogReader> ResolveSensorModel(std::unique_ptr<LogReader> raw,
                                              const ReaderOptions& options) {
  return std::make_unique<ResolvedReader>(std::move(raw), Validated(options));
}

std::unique_ptr<LogReader> OpenCarmenLog(const std::string& path, const ReaderOptions& options) {
  return ResolveSensorModel(OpenRawCarmenLog(path, Validated(options)), options);
}

std::unique_ptr<LogReader> OpenMrptRawlog(const std::string& path, const ReaderOptions& options) {
  return ResolveSensorModel(OpenRawMrptRawlog(path, Validated(options)), options);
}

void ResolveRangeNoise(const SensorOverrides& given, const RangeNoiseEstimator& estimate,
                       SensorModel& m, SensorReport& report) {
  if (given.range_noise_m) {
    m.range_noise_m = *given.range_noise_m;
    report.range_noise_source = ValueSource::kFlag;
  } else if (m.range_noise_m > 0.0) {
    report.range_noise_source = ValueSource::kLog;
  } else if (estimate.estimate() > 0.0) {
    m.range_noise_m = estimate.estimate();
    report.range_noise_source = ValueSource::kInferred;
    report.range_noise_scans = static_cast<long>(estimate.scans());
  } else {
    m.range_noise_m = kDefaultRangeNoiseM;
    report.range_noise_source = ValueSource::kDefault;
  }
  report.range_noise_m = m.range_noise_m;
  if (given.range_noise_per_m) {
    m.range_noise_per_m = *given.range_noise_per_m;
    report.range_noise_per_m_source = ValueSource::kFlag;
  } else if (m.range_noise_per_m >= 0.0) {
    report.range_noise_per_m_source = ValueSource::kLog;
  } else if (estimate.estimate_per_m() >= 0.0) {
    m.range_noise_per_m = estimate.estimate_per_m();
    report.range_noise_per_m_source = ValueSource::kInferred;
  } else {
    report.range_noise_per_m_source = ValueSource::kDefault;
  }
  report.range_noise_per_m = m.range_noise_per_m;
}

}  // namespace navmap::io
