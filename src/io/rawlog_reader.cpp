/// @file
/// OpenRawMrptRawlog: MRPT rawlogs read in a separate process.
///
/// MRPT's deserialiser trusts the sizes it reads: one changed byte of a rawlog can make it write
/// through a null pointer or allocate gigabytes. So MRPT never runs in the process that wants the
/// scans: navmap_rawlog_reader (src/io/rawlog_reader_main.cpp, started with posix_spawn, its
/// address space limited) reads the file and sends what it read over a pipe in navmap's own
/// framing (rawlog_framing.hpp), which this side checks record by record.
///
/// The reader forks the process that runs MRPT and, when MRPT crashes, a new one that resumes
/// after the bad entry (kReaderDied; mrpt_supervisor.cpp). When the whole reader dies or sends
/// malformed output, the entry it was reading is a corrupt record at that byte offset, and a new
/// reader resumes at the next plausible object boundary after it (mrpt_reader.cpp says how it is
/// found); after kMaxRestarts such deaths, or when the reader sent nothing for kStallMs, reading
/// stops. A file that does not start with an MRPT object is no rawlog: ParseError.


#include <cerrno>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "open_input.hpp"
#include "rawlog_framing.hpp"

namespace navmap::io {
namespace {

using rawlog::Record;
using rawlog::RecordType;

/// Distinct class names kept in ReadDiagnostics::ignored; any further ones count as "(other)".
constexpr std::size_t kMaxIgnoredNames = 64;
/// Silence of the reader after which it counts as hung [ms]: reading one object takes
/// milliseconds, skipping to a resume offset far less than this for any log navmap reads.
constexpr int kStallMs = 10000;
/// Crashes of MRPT after which reading stops: a log with that many in it is mostly garbage. Each
/// costs a fork of the loaded reader (~1 ms) and, for a gzip log, the decompression up to the
/// resume offset. The SENA log with its gzip stream damaged 11 KB in (mrpt_gz_segv_gzflip21)
/// has 164 bad entries to its end, where the CRC error is named, in 1-2 s.
constexpr int kMaxCrashes = 200;
/// Restarts of the whole reader process (it died, hung or sent malformed data) after which
/// reading stops: each costs 0.1-0.2 s (MRPT and the ~170 libraries it pulls in are loaded anew).
constexpr int kMaxRestarts = 10;
constexpr std::size_t kChunkBytes = std::size_t{1} << 16;
/// Records of one entry beyond which the reader's output counts as malformed: a CSensoryFrame
/// holds a few observations, a CActionCollection a few actions; this bounds what one entry can
/// make this side hold.
constexpr int kMaxRecordsPerEntry = 4096;

class RawlogReader final : public LogReader {
 public:
  RawlogReader(const std::string& path, const ReaderOptions& options);

  bool Next(Scan& scan) override;
  [[nodiscard]] const ReadDiagnostics& diagnostics() const override { return diagnostics_; }
  [[nodiscard]] LogFormat format() const override { return LogFormat::kMrptRawlog; }
  [[nodiscard]] const std::string& path() const override { return path_; }

 private:
  void Start(bool resync);
  bool ReadEntry();
  bool NextRecord(std::string& failure, bool& stalled);
  bool ReaderDied(const std::string& failure, bool stalled = false);
  void Apply(Record& record);
  void Stop(const std::string& why);
  void Ignore(const std::string& name);
  void ReportCorrupt(long entry, std::uint64_t offset, const std::string& what,
                     bool always_keep = false);
  void Keep(const std::string& message, bool always = false);

  std::string path_;
  ReaderOptions options_;
  std::string program_;
  std::unique_ptr<detail::ChildProcess> child_;
  rawlog::Decoder decoder_;
  Record record_;
  std::vector<char> chunk_;
  ReadDiagnostics diagnostics_;
  std::deque<Scan> pending_;  ///< scans of the current entry (plus at most one look-ahead entry)
  Pose2 T_odom_robot_;        ///< accumulated odometry, starting at identity
  bool have_odometry_ = false;
  bool looked_ahead_ = false;
  bool finished_ = false;
  long entry_ = 0;            ///< 0-based index of the next top-level object
  std::uint64_t offset_ = 0;  ///< byte offset of the entry being read
  std::string layout_ = "any";
  int restarts_ = 0;
  int crashes_ = 0;
};

RawlogReader::RawlogReader(const std::string& path, const ReaderOptions& options)
    : path_(path), options_(options), chunk_(kChunkBytes) {
  detail::OpenInput(path);  // a directory or an unreadable file is refused here, with the reason
  program_ = detail::FindRawlogReaderProgram();
  Start(false);
  ReadEntry();  // the first entry now: a file that is no rawlog is refused when it is opened

}

void RawlogReader::Start(bool resync) {
  decoder_ = rawlog::Decoder();
  child_ = std::make_unique<detail::ChildProcess>(
      program_, std::vector<std::string>{path_, std::to_string(offset_),
                                         resync ? "resync-" + layout_ : std::string("start")});
}

bool RawlogReader::Next(Scan& scan) {
  // Scans read before any odometry wait for one more entry: if it brings the first odometry
  // increment, they were taken at the odometry origin (see Apply).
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

/// Reads the records of one entry; false when reading has ended.
bool RawlogReader::ReadEntry() {
  for (int records = 0; !finished_; ++records) {
    std::string failure;
    if (records == kMaxRecordsPerEntry) {
      return ReaderDied("it sent more than " + std::to_string(kMaxRecordsPerEntry) +
                        " records for one entry");
    }
    bool stalled = false;
    if (!NextRecord(failure, stalled)) return ReaderDied(failure, stalled);
    Record& r = record_;
    switch (r.type) {
      case RecordType::kEntryEnd:
        ++diagnostics_.records;
        ++entry_;
        offset_ = r.next;
        if (layout_ == "any") {
          if (r.text == "CSensoryFrame" || r.text == "CActionCollection") layout_ = "pairs";
          if (r.text.rfind("CObservation", 0) == 0) layout_ = "observations";
        }
        return true;
      case RecordType::kReadFailed:
        ++diagnostics_.records;
        if (r.truncated || r.next == rawlog::kNoResume) {  // the last word: always kept
          ReportCorrupt(entry_++, r.offset, r.text, true);
          Stop("");
          return false;
        }
        ReportCorrupt(entry_++, r.offset, r.text);
        offset_ = r.next;
        return true;
      case RecordType::kEnd:
        if (!r.text.empty()) {
          Stop(path_ + ": reading stopped at offset " + std::to_string(r.offset) + ": " + r.text);
        }
        finished_ = true;
        child_->Finish();
        return false;
      case RecordType::kResumed: offset_ = r.offset; break;
      case RecordType::kReaderDied:
        ++diagnostics_.records;
        ReportCorrupt(entry_++, r.offset,
                      "MRPT's reader " + r.text + " reading it" +
                          (options_.strict ? "" : "; reading resumes at the next object"));
        if (++crashes_ > kMaxCrashes) {
          Stop(path_ + ": reading stopped: MRPT crashed " + std::to_string(crashes_) + " times");
          return false;
        }
        return true;
      default: Apply(r);
    }
  }
  return false;
}

/// The next record into record_, checked against where reading is; false (and why) if the
/// reader died, hung or sent something it never sends.
bool RawlogReader::NextRecord(std::string& failure, bool& stalled) {
  for (;;) {
    std::string why;
    switch (decoder_.Next(record_, why)) {
      case rawlog::Decoder::Status::kRecord: {
        const Record& r = record_;
        if (r.offset < offset_) {
          failure = "it sent a record at offset " + std::to_string(r.offset) + ", before " +
                    std::to_string(offset_);
          return false;
        }
        if (r.type == RecordType::kNotRawlog && (offset_ != 0 || diagnostics_.records != 0)) {
          failure = "it sent a misplaced record";
          return false;
        }
        if (r.type == RecordType::kNotRawlog) throw ParseError(path_, 0, r.text);
        if (r.type != RecordType::kResumed && r.type != RecordType::kReadFailed) offset_ = r.offset;
        return true;
      }
      case rawlog::Decoder::Status::kMalformed: failure = "it sent malformed data: " + why; return false;
      case rawlog::Decoder::Status::kNeedMore: break;
    }
    const long n = child_->Read(chunk_.data(), chunk_.size(), kStallMs);
    if (n < 0) {
      failure = "it sent nothing for " + std::to_string(kStallMs / 1000) + " s";
      stalled = true;
      return false;
    }
    if (n == 0) {
      failure = decoder_.buffered() > 0 ? "its output ends inside a record" : "its output ended";
      return false;
    }
    decoder_.Feed(chunk_.data(), static_cast<std::size_t>(n));
  }
}

/// The reader died reading the entry at offset_: that entry is a corrupt record, and a new
/// reader resumes after it. Returns whether reading goes on.
bool RawlogReader::ReaderDied(const std::string& failure, bool stalled) {
  const bool started = decoder_.started();
  const std::string how = child_->Finish();
  if (!started && restarts_ == 0) {
    throw Error("the rawlog reader " + program_ + " " + how + " before reading " + path_);
  }
  ++diagnostics_.records;
  // A reader that hangs waits for the file (a pipe, a stalled disk): a new one would too.
  const bool last = stalled || ++restarts_ > kMaxRestarts;
  ReportCorrupt(entry_++, offset_,
                "MRPT's reader " + how + " reading it (" + failure + ")" +
                    (last || options_.strict ? "" : "; reading resumes at the next object"),
                last);
  if (last) {
    Stop(stalled ? "" : path_ + ": reading stopped: MRPT's reader died " +
                            std::to_string(restarts_) + " times");
    return false;
  }
  Start(true);
  return true;
}

void RawlogReader::Stop(const std::string& why) {
  if (!why.empty()) Keep(why, true);  // the last word
  diagnostics_.truncated = true;
  finished_ = true;
  if (child_) child_->Finish();
}

/// Odometry increments compose onto the accumulated pose, which the scans of the following
/// frames carry as T_odom_robot.
void RawlogReader::Apply(Record& r) {
  switch (r.type) {
    case RecordType::kScan:
      pending_.push_back(std::move(r.scan));
      if (have_odometry_) pending_.back().T_odom_robot = T_odom_robot_;
      break;
    case RecordType::kOdometryStep:
      if (!have_odometry_) {
        for (Scan& scan : pending_) {
          if (!scan.T_odom_robot) scan.T_odom_robot = T_odom_robot_;
        }
      }
      T_odom_robot_ = T_odom_robot_ * Pose2(r.x_m, r.y_m, r.theta_rad);
      have_odometry_ = true;
      ++diagnostics_.odometry;
      break;
    case RecordType::kOdometryPose:
      T_odom_robot_ = Pose2(r.x_m, r.y_m, r.theta_rad);
      have_odometry_ = true;
      ++diagnostics_.odometry;
      break;
    case RecordType::kIgnored: Ignore(r.text); break;
    case RecordType::kCorrupt: ReportCorrupt(entry_, r.offset, r.text); break;
    default: break;
  }
}

void RawlogReader::Ignore(const std::string& name) {
  auto it = diagnostics_.ignored.find(name);
  if (it == diagnostics_.ignored.end()) {
    const bool full = diagnostics_.ignored.size() >= kMaxIgnoredNames;
    it = diagnostics_.ignored.emplace(full ? "(other)" : name, 0).first;
  }
  ++it->second;
}

void RawlogReader::ReportCorrupt(long entry, std::uint64_t offset, const std::string& what,
                                 bool always_keep) {
  ++diagnostics_.corrupt;
  const std::string where = "corrupt record at offset " + std::to_string(offset) + " (entry " +
                            std::to_string(entry) + "): ";
  if (options_.strict) {
    finished_ = true;
    if (child_) child_->Finish();
    throw ParseError(path_, entry, where + what);
  }
  Keep(path_ + ": " + where + what, always_keep);
}

void RawlogReader::Keep(const std::string& message, bool always) {
  if (always ||
      diagnostics_.messages.size() < static_cast<std::size_t>(options_.max_kept_messages)) {
    diagnostics_.messages.push_back(message);
  }
}

}  // namespace

std::unique_ptr<LogReader> OpenRawMrptRawlog(const std::string& path, const ReaderOptions& options) {
  if (options.max_kept_messages < 0) {
    ThrowIfInvalid({{"ReaderOptions.max_kept_messages", std::to_string(options.max_kept_messages),
                     "must be >= 0"}});
  }
  return std::make_unique<RawlogReader>(path, options);
}

}  // namespace navmap::io
