#pragma once
/// @file
/// The storage side of a ROS bag: the topics it holds and its messages in the order of the
/// storage, as undecoded bytes. One implementation per container: ROS 1 `.bag` (format 2.0),
/// ROS 2 sqlite3 (`.db3`) and MCAP. Decoding the messages (ROS 1 serialisation or CDR) is the
/// bag reader's (ros_messages.hpp); a source never looks inside a message.
///
/// A source holds one chunk (or one row) at a time, so memory is bounded by the largest chunk,
/// itself bounded by limits (kMaxChunkBytes) before anything is allocated.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "navmap/io/log_reader.hpp"

namespace navmap::io::bag {

/// The largest chunk, row or record a source allocates for. A bag's chunks are a few MiB
/// (rosbag's default is 768 KiB, rosbag2 MCAP's 768 KiB too); one scan of 65,536 beams is
/// 256 KiB of ranges plus as much of intensities.
inline constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{256} << 20;

/// The first line of a ROS 1 bag (format 2.0).
inline constexpr char kRos1Magic[] = "#ROSBAG V2.0\n";

/// How a topic's messages are serialised.
enum class Serialization {
  kRos1,  ///< ROS 1: little-endian, packed, strings and arrays with a uint32 length
  kCdr,   ///< ROS 2: OMG CDR with a 4-byte encapsulation header (little or big endian), aligned
};

/// One topic: a ROS 1 connection, a ROS 2 topic, an MCAP channel. Two ROS 1 connections of one
/// topic are two Topic entries with the same name.
struct Topic {
  std::string name;  ///< e.g. "/scan"
  /// The message type as the bag names it: "sensor_msgs/LaserScan" (ROS 1) or
  /// "sensor_msgs/msg/LaserScan" (ROS 2). NormalizeType() maps both to the ROS 1 form.
  std::string type;
  Serialization serialization = Serialization::kRos1;
  long message_count = -1;  ///< from the bag's index or metadata; -1 when not stated
};

/// "pkg/msg/Name" -> "pkg/Name"; anything else unchanged.
inline std::string NormalizeType(const std::string& type) {
  const std::size_t first = type.find('/');
  if (first == std::string::npos) return type;
  const std::size_t second = type.find('/', first + 1);
  if (second == std::string::npos || type.compare(first + 1, second - first - 1, "msg") != 0) {
    return type;
  }
  return type.substr(0, first) + type.substr(second);
}

/// One message, undecoded. `data` stays valid until the next call of MessageSource::Next.
struct RawMessage {
  std::size_t topic = 0;          ///< index in MessageSource::topics()
  std::int64_t log_time_ns = 0;   ///< the time the recorder stored it (not the header stamp)
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  /// Where it is, for messages: "offset 4096" (ROS 1, MCAP: of its record in the file, or of
  /// its chunk and within it) or "row 17" (sqlite3).
  std::string where;
};

/// What a source reports: every corrupt part is counted in `diagnostics` and, unless strict,
/// skipped (the first max_kept_messages messages are kept, "path: where: what"); strict throws
/// ParseError at the first. A truncated file sets diagnostics.truncated as well.
class BagErrors {
 public:
  BagErrors(std::string path, const ReaderOptions& options, ReadDiagnostics& diagnostics)
      : path_(std::move(path)), options_(options), diagnostics_(diagnostics) {}

  /// Counts a corrupt part (a record, a chunk, a row, a message) at `where`; throws when strict.
  void Corrupt(const std::string& where, const std::string& what) {
    ++diagnostics_.corrupt;
    Keep(where, what);
    if (options_.strict) throw ParseError(path_, 0, Join(where, what));
  }
  /// The file ends inside a record: counted as one corrupt part and marked truncated.
  void Truncated(const std::string& where, const std::string& what) {
    diagnostics_.truncated = true;
    Corrupt(where, what);
  }
  /// A fact about the bag that is not an error (e.g. "no index"): kept in the notes, not
  /// counted. Never throws.
  void Note(const std::string& what) {
    if (diagnostics_.notes.size() < static_cast<std::size_t>(options_.max_kept_messages)) {
      diagnostics_.notes.push_back(what);
    }
  }

  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] bool strict() const { return options_.strict; }
  ReadDiagnostics& diagnostics() { return diagnostics_; }

 private:
  static std::string Join(const std::string& where, const std::string& what) {
    return where.empty() ? what : where + ": " + what;
  }
  void Keep(const std::string& where, const std::string& what) {
    if (diagnostics_.messages.size() < static_cast<std::size_t>(options_.max_kept_messages)) {
      diagnostics_.messages.push_back(path_ + ": " + Join(where, what));
    }
  }

  std::string path_;
  const ReaderOptions& options_;
  ReadDiagnostics& diagnostics_;
};

/// The messages of one bag file (or of a ROS 2 bag's storage files, in order).
class MessageSource {
 public:
  virtual ~MessageSource() = default;
  /// Every topic of the bag, known once the source is open (from the bag's index, metadata or
  /// summary; from a first pass over the file when those are missing or damaged).
  [[nodiscard]] virtual const std::vector<Topic>& topics() const = 0;
  /// Only the messages of topics with wanted[i] true are returned; the others may be skipped
  /// without being read. Called once, before the first Next; without it every message is.
  virtual void Select(const std::vector<bool>& wanted) = 0;
  /// The next message in storage order; false at the end. Corrupt parts are reported to the
  /// BagErrors given at opening and skipped (or thrown, when strict).
  virtual bool Next(RawMessage& message) = 0;
  /// Fraction of the bag consumed so far, in [0, 1], or negative when unknown.
  [[nodiscard]] virtual double progress() const = 0;
  /// Counts a record that was read (for ReadDiagnostics::records): messages, and the
  /// container's own records that are not messages.
  [[nodiscard]] virtual long records() const = 0;
};

/// ROS 1 bag, format 2.0; chunks uncompressed, bz2 or lz4. Throws ParseError when the file
/// cannot be opened or is not a ROS 1 bag (no "#ROSBAG V2.0" line).
std::unique_ptr<MessageSource> OpenRos1Bag(const std::string& path, BagErrors& errors);
/// The same for a bag in memory; `data` must outlive the source, `name` stands for the file.
std::unique_ptr<MessageSource> OpenRos1BagBuffer(std::string_view data, const std::string& name,
                                                 BagErrors& errors);

/// A ROS 2 bag: its directory (metadata.yaml names the storage and its files), or one of its
/// storage files alone (`.db3` or `.mcap`). Throws ParseError when it cannot be opened or is
/// none of these.
std::unique_ptr<MessageSource> OpenRos2Bag(const std::string& path, BagErrors& errors);

/// One sqlite3 storage file of rosbag2 (tables topics and messages).
std::unique_ptr<MessageSource> OpenSqliteStorage(const std::string& path, BagErrors& errors);
/// One MCAP file (chunks uncompressed, zstd or lz4); channels with message encoding "cdr" or
/// "ros1".
std::unique_ptr<MessageSource> OpenMcapStorage(const std::string& path, BagErrors& errors);

}  // namespace navmap::io::bag
