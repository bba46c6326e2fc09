#pragma once
/// @file
/// Streaming readers of laser logs: CARMEN text logs (plain or gzip) and MRPT rawlogs (both
/// layouts). Readers hold one record at a time, so memory is constant for any log length.
/// A corrupt or truncated record is counted, described in the diagnostics and skipped; with
/// ReaderOptions::strict the reader throws ParseError at the first one instead.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "navmap/scan/scan.hpp"

namespace navmap::io {

enum class LogFormat { kCarmen, kMrptRawlog };

/// "carmen" or "mrpt-rawlog".
const char* ToString(LogFormat format);

struct ReaderOptions {
  /// Throw ParseError at the first corrupt record instead of counting and skipping it.
  bool strict = false;
  /// How many error messages the diagnostics keep (all are counted).
  int max_kept_messages = 20;
};

/// What a reader met on its way through the log.
struct ReadDiagnostics {
  long records = 0;        ///< lines (CARMEN) or entries (rawlog) read, including skipped ones
  long scans = 0;          ///< scans returned
  long odometry = 0;       ///< odometry records used (ODOM lines, odometry actions/observations)
  long corrupt = 0;        ///< records that could not be parsed, skipped
  bool truncated = false;  ///< the log ends inside a record
  /// Records that are not laser or odometry, by message or class name (skipped, not errors).
  std::map<std::string, long> ignored;
  /// The first ReaderOptions::max_kept_messages error messages, "file:line: what".
  std::vector<std::string> messages;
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
};

/// Detects the format from the content (gzip or not): CARMEN logs are text, rawlogs binary.
/// Throws ParseError if the file cannot be opened or is empty.
LogFormat DetectFormat(const std::string& path);

/// Opens a log of the detected format. Throws ParseError if it cannot be opened.
std::unique_ptr<LogReader> OpenLog(const std::string& path, const ReaderOptions& options = {});
std::unique_ptr<LogReader> OpenCarmenLog(const std::string& path, const ReaderOptions& options = {});
std::unique_ptr<LogReader> OpenMrptRawlog(const std::string& path, const ReaderOptions& options = {});

}  // namespace navmap::io
