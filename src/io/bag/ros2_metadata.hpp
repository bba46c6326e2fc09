#pragma once
/// @file
/// The metadata.yaml of a ROS 2 bag (`rosbag2_bagfile_information`, versions 4 to 9 as rosbag2
/// and the rosbags package write them): what the bag reader needs of it.

#include <map>
#include <string>
#include <vector>

namespace navmap::io::bag {

/// The largest metadata.yaml read (rosbag2's are a few KiB, one topic is ~1 KiB).
inline constexpr std::size_t kMaxMetadataBytes = std::size_t{1} << 20;
/// The deepest nesting read: block indentation plus flow brackets (rosbag2 writes ~12).
inline constexpr int kMaxMetadataDepth = 64;

struct Ros2Metadata {
  int version = 0;
  std::string storage;                 ///< storage_identifier: "sqlite3", "mcap" (or empty)
  std::vector<std::string> files;      ///< relative_file_paths
  std::map<std::string, long> counts;  ///< topics_with_message_count: name -> count
  std::string compression_mode;        ///< "", "file" or "message" (lower case)
  std::string compression_format;      ///< "" or e.g. "zstd"
};

/// Reads `path`. Returns "" or why it cannot be used ("path:line: what"); never throws.
std::string ReadRos2Metadata(const std::string& path, Ros2Metadata& metadata);
/// The same for the text of a metadata.yaml (`path` only names it in the reason).
std::string ParseRos2Metadata(const std::string& path, const std::string& text,
                              Ros2Metadata& metadata);

}  // namespace navmap::io::bag
