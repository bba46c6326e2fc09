/// @file
/// Streaming reader of MRPT rawlogs, both layouts: (CActionCollection, CSensoryFrame) pairs and
/// bare observations, plain or gzip.
///
/// The read loop is CRawlog::getActionObservationPairOrObservation's, written out over
/// CArchive::ReadObject one top-level object ("entry") at a time, because that helper
///  - catches every read error itself, prints it to std::cerr and returns false, so a truncated
///    log would look complete and the library would print;
///  - drops a CSensoryFrame that no CActionCollection precedes (the first frame of the SENA log).
///
/// Beam classification: a beam MRPT flags valid goes through ClassifyBeam; a beam it flags invalid
/// ("no return") is kNotFinite if its range is NaN/inf, kMaxRange if the range is at or beyond
/// maxRange (what MRPT scanners store for no echo), and kNonPositive otherwise: no return, and the
/// stored range says nothing. Ranges are kept as stored.

#include <mrpt/core/Clock.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/serialization/CArchive.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <filesystem>
#include <string>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"

namespace navmap::io {
namespace {

constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
/// An observation that stores stdError = 0 does not state its noise (OpenMrptRawlog infers it).
constexpr double kNotStatedRangeNoiseM = 0.0;
/// Distinct class names kept in ReadDiagnostics::ignored; any further ones count as "(other)".
constexpr std::size_t kMaxIgnoredNames = 64;

/// "CObservationImage" from "mrpt::obs::CObservationImage".
std::string ShortClassName(const mrpt::rtti::CObject& object) {
  const std::string name = object.GetRuntimeClass()->className;
  const std::size_t colon = name.rfind("::");
  return colon == std::string::npos ? name : name.substr(colon + 2);
}

/// MRPT exception texts stack every level's message with call stacks; keep the innermost message
/// and the chain of classes being parsed.
std::string SummarizeException(const std::string& what) {
  std::string innermost;
  std::string classes;
  std::size_t begin = 0;
  while (begin < what.size()) {
    std::size_t end = what.find('\n', begin);
    if (end == std::string::npos) end = what.size();
    std::string line = what.substr(begin, end - begin);
    begin = end + 1;
    const std::size_t message = line.find("Message:");
    if (message == std::string::npos) continue;
    const std::size_t text = line.find_first_not_of(' ', message + std::strlen("Message:"));
    line = text == std::string::npos ? std::string() : line.substr(text);
    constexpr const char* kObject = "typed object '";  // "... parsing typed object 'X' from"
    const std::size_t object = line.find(kObject);
    if (object != std::string::npos) {
      const std::size_t name_begin = object + std::strlen(kObject);
      const std::size_t name_end = line.find('\'', name_begin);
      if (name_end != std::string::npos) {
        classes += (classes.empty() ? "" : " > ") + line.substr(name_begin, name_end - name_begin);
      }
    }
    innermost = line;
  }
  if (innermost.empty()) innermost = what.substr(0, what.find('\n'));
  return "read failed: " + innermost + (classes.empty() ? "" : " (while reading " + classes + ")");
}

/// The status of a beam MRPT flags invalid, see the file comment.
BeamStatus InvalidBeamStatus(double range_m, double max_range_m) {
  if (!std::isfinite(range_m)) return BeamStatus::kNotFinite;
  if (range_m >= max_range_m) return BeamStatus::kMaxRange;
  return BeamStatus::kNonPositive;
}

/// Converts `obs` into `scan` with angles increasing counter-clockwise (beams reversed when MRPT
/// stores them clockwise). Returns why the observation is inconsistent, or "" on success.
std::string ConvertScan(const mrpt::obs::CObservation2DRangeScan& obs, Scan& scan) {
  const std::size_t n = obs.getScanSize();
  const double aperture = obs.aperture;
  const double max_range = obs.maxRange;
  const auto& pose = obs.sensorPose;
  if (n < 2) return std::to_string(n) + " beams, at least 2 needed for the beam spacing";
  if (!(std::isfinite(aperture) && aperture > 0.0 && aperture <= kTwoPi + 1e-6)) {
    return "aperture " + std::to_string(aperture) + " rad is not in (0, 2 pi]";
  }
  if (!(std::isfinite(max_range) && max_range > 0.0)) {
    return "maxRange " + std::to_string(max_range) + " is not > 0";
  }
  if (!(std::isfinite(pose.x()) && std::isfinite(pose.y()) && std::isfinite(pose.yaw()))) {
    return "sensorPose is not finite";
  }
  SensorModel sensor;
  sensor.angular_resolution_rad = aperture / static_cast<double>(n - 1);
  sensor.min_range_m = 0.0;
  sensor.max_range_m = max_range;
  sensor.range_noise_m =
      std::isfinite(obs.stdError) && obs.stdError > 0.0f ? obs.stdError : kNotStatedRangeNoiseM;
  scan.ranges_m.resize(n);
  scan.angles_rad.resize(n);
  scan.status.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = obs.rightToLeft ? k : n - 1 - k;
    const double range = obs.getScanRange(i);  // asserts that i fits the stored arrays
    scan.ranges_m[k] = range;
    scan.angles_rad[k] = -0.5 * aperture + static_cast<double>(k) * sensor.angular_resolution_rad;
    scan.status[k] = obs.getScanRangeValidity(i) ? ClassifyBeam(range, sensor)
                                                 : InvalidBeamStatus(range, max_range);
  }
  scan.sensor = sensor;
  scan.stamp_s = mrpt::Clock::toDouble(obs.timestamp);
  scan.T_odom_robot.reset();
  scan.T_robot_sensor = Pose2(pose.x(), pose.y(), pose.yaw());  // pitch and roll are ignored
  scan.source = "CObservation2DRangeScan";
  return {};
}

class MrptReader final : public LogReader {
 public:
  MrptReader(const std::string& path, const ReaderOptions& options);

  bool Next(Scan& scan) override;
  [[nodiscard]] const ReadDiagnostics& diagnostics() const override { return diagnostics_; }
  [[nodiscard]] LogFormat format() const override { return LogFormat::kMrptRawlog; }
  [[nodiscard]] const std::string& path() const override { return path_; }

 private:
  bool ReadEntry();
  bool FailRead(const std::string& what);
  void Dispatch(const mrpt::serialization::CSerializable& object, long entry);
  void ReadActions(const mrpt::obs::CActionCollection& actions, long entry);
  void ReadObservation(const mrpt::obs::CObservation& observation, long entry);
  void Ignore(const std::string& name);
  void ReportCorrupt(long entry, const std::string& what);

  std::string path_;
  ReaderOptions options_;
  mrpt::io::CFileGZInputStream stream_;
  mrpt::serialization::CArchiveStreamBase<mrpt::io::CFileGZInputStream> archive_;
  ReadDiagnostics diagnostics_;
  std::deque<Scan> pending_;  ///< scans of the current entry (plus at most one look-ahead entry)
  Pose2 T_odom_robot_;        ///< accumulated odometry, starting at identity
  bool have_odometry_ = false;
  bool looked_ahead_ = false;
  bool finished_ = false;
  long entry_ = 0;  ///< 0-based index of the next top-level object
};

MrptReader::MrptReader(const std::string& path, const ReaderOptions& options)
    : path_(path), options_(options), archive_(mrpt::serialization::archiveFrom(stream_)) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ParseError(path, 0, "is a directory");
  std::FILE* probe = std::fopen(path.c_str(), "rb");  // for errno: MRPT only says "couldn't"
  if (probe == nullptr) {
    throw ParseError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  }
  std::fclose(probe);
  std::string error;
  if (!stream_.open(path, std::ref(error))) throw ParseError(path, 0, "cannot open: " + error);
}

bool MrptReader::Next(Scan& scan) {
  // Scans read before any odometry wait for one more entry: if it brings the first odometry
  // increment, they were taken at the odometry origin (see ReadActions).
  while (pending_.empty() || (!have_odometry_ && !looked_ahead_)) {
    if (!pending_.empty()) looked_ahead_ = true;
    if (!ReadEntry()) break;
  }
  if (pending_.empty()) return false;
  scan = std::move(pending_.front());
  pending_.pop_front();
  ++diagnostics_.scans;
  return true;
}

/// Reads one top-level object; false at the end of the log (clean or not).
bool MrptReader::ReadEntry() {
  if (finished_) return false;
  const std::uint64_t start = stream_.getPosition();
  mrpt::serialization::CSerializable::Ptr object;
  try {
    object = archive_.ReadObject();
  } catch (const mrpt::serialization::CExceptionEOF& e) {
    // EOF before the first byte of an entry is the end; anywhere else the log is cut.
    if (stream_.getPosition() == start) {
      finished_ = true;
      return false;
    }
    return FailRead(SummarizeException(e.what()));
  } catch (const std::exception& e) {
    return FailRead(SummarizeException(e.what()));
  } catch (...) {
    return FailRead("read failed: unknown exception");
  }
  const long entry = entry_++;
  ++diagnostics_.records;
  if (object == nullptr) {
    Ignore("nullptr");
  } else {
    Dispatch(*object, entry);
  }
  return true;
}

/// A binary stream cannot resync: a failed read ends the log.
bool MrptReader::FailRead(const std::string& what) {
  finished_ = true;
  diagnostics_.truncated = true;
  ++diagnostics_.records;
  ReportCorrupt(entry_++, what);
  return false;
}

void MrptReader::Dispatch(const mrpt::serialization::CSerializable& object, long entry) {
  if (const auto* actions = dynamic_cast<const mrpt::obs::CActionCollection*>(&object)) {
    ReadActions(*actions, entry);
  } else if (const auto* frame = dynamic_cast<const mrpt::obs::CSensoryFrame*>(&object)) {
    for (const auto& observation : *frame) {
      if (observation) ReadObservation(*observation, entry);
    }
  } else if (const auto* observation = dynamic_cast<const mrpt::obs::CObservation*>(&object)) {
    ReadObservation(*observation, entry);
  } else {
    Ignore(ShortClassName(object));
  }
}

/// Odometry increments compose onto the accumulated pose, which the scans of the following
/// frames carry as T_odom_robot.
void MrptReader::ReadActions(const mrpt::obs::CActionCollection& actions, long entry) {
  for (const auto& action : actions) {
    if (!action) continue;
    const auto* move = dynamic_cast<const mrpt::obs::CActionRobotMovement2D*>(action.get());
    if (move == nullptr) {
      Ignore(ShortClassName(*action));
      continue;
    }
    if (!move->poseChange) {
      ReportCorrupt(entry, "CActionRobotMovement2D: no pose change");
      continue;
    }
    const mrpt::poses::CPose2D increment = move->poseChange->getMeanVal();
    if (!(std::isfinite(increment.x()) && std::isfinite(increment.y()) &&
          std::isfinite(increment.phi()))) {
      ReportCorrupt(entry, "CActionRobotMovement2D: pose change is not finite");
      continue;
    }
    if (!have_odometry_) {
      for (Scan& scan : pending_) {
        if (!scan.T_odom_robot) scan.T_odom_robot = T_odom_robot_;
      }
    }
    T_odom_robot_ = T_odom_robot_ * Pose2(increment.x(), increment.y(), increment.phi());
    have_odometry_ = true;
    ++diagnostics_.odometry;
  }
}

void MrptReader::ReadObservation(const mrpt::obs::CObservation& observation, long entry) {
  if (const auto* laser = dynamic_cast<const mrpt::obs::CObservation2DRangeScan*>(&observation)) {
    Scan scan;
    std::string why;
    try {
      why = ConvertScan(*laser, scan);
    } catch (const std::exception& e) {  // MRPT asserts on inconsistent array sizes
      const std::string what = e.what();
      why = "inconsistent data: " + what.substr(0, what.find('\n'));
    }
    if (!why.empty()) {
      ReportCorrupt(entry, "CObservation2DRangeScan: " + why);
      return;
    }
    if (have_odometry_) scan.T_odom_robot = T_odom_robot_;
    pending_.push_back(std::move(scan));
  } else if (const auto* odometry =
                 dynamic_cast<const mrpt::obs::CObservationOdometry*>(&observation)) {
    const mrpt::poses::CPose2D& pose = odometry->odometry;
    if (!(std::isfinite(pose.x()) && std::isfinite(pose.y()) && std::isfinite(pose.phi()))) {
      ReportCorrupt(entry, "CObservationOdometry: pose is not finite");
      return;
    }
    T_odom_robot_ = Pose2(pose.x(), pose.y(), pose.phi());
    have_odometry_ = true;
    ++diagnostics_.odometry;
  } else {
    Ignore(ShortClassName(observation));
  }
}

void MrptReader::Ignore(const std::string& name) {
  auto it = diagnostics_.ignored.find(name);
  if (it == diagnostics_.ignored.end()) {
    const bool full = diagnostics_.ignored.size() >= kMaxIgnoredNames;
    it = diagnostics_.ignored.emplace(full ? "(other)" : name, 0).first;
  }
  ++it->second;
}

void MrptReader::ReportCorrupt(long entry, const std::string& what) {
  ++diagnostics_.corrupt;
  if (options_.strict) throw ParseError(path_, entry, what);
  if (diagnostics_.messages.size() < static_cast<std::size_t>(options_.max_kept_messages)) {
    diagnostics_.messages.push_back(path_ + ": entry " + std::to_string(entry) + ": " + what);
  }
}

}  // namespace

#if defined(NAVMAP_MRPT_MODULE)
// Built as the module libnavmap_mrpt, loaded by libnavmap when a rawlog is opened (so that the
// libraries MRPT pulls in are only loaded then); this is its entry point.
extern "C" __attribute__((visibility("default"))) void navmap_mrpt_open_rawlog(
    const std::string* path, const ReaderOptions* options, std::unique_ptr<LogReader>* out) {
  *out = std::make_unique<MrptReader>(*path, *options);
}
#else
std::unique_ptr<LogReader> OpenRawMrptRawlog(const std::string& path, const ReaderOptions& options) {
  if (options.max_kept_messages < 0) {
    ThrowIfInvalid({{"ReaderOptions.max_kept_messages", std::to_string(options.max_kept_messages),
                     "must be >= 0"}});
  }
  return std::make_unique<MrptReader>(path, options);
}
#endif

}  // namespace navmap::io
