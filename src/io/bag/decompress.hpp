#pragma once
/// @file
/// The decompressors of ROS 2 storage: zstd and LZ4 frames (MCAP chunks, rosbag2 message
/// compression). Every output is bounded by kMaxChunkBytes before it is allocated.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace navmap::io::bag {

/// Decompresses `size` bytes of `compression` ("zstd" or "lz4", the LZ4 frame format) into
/// `out`, which must come out exactly `declared_size` bytes (at most kMaxChunkBytes). Returns ""
/// or why not ("unsupported compression", a size mismatch, the decoder's error).
std::string Decompress(const std::string& compression, const std::uint8_t* data, std::size_t size,
                       std::uint64_t declared_size, std::vector<std::uint8_t>& out);

/// Decompresses one zstd stream whose size may not be stated in its frame header (rosbag2's
/// message compression), into at most kMaxChunkBytes. Returns "" or why not.
std::string DecompressZstd(const std::uint8_t* data, std::size_t size,
                           std::vector<std::uint8_t>& out);

}  // namespace navmap::io::bag
