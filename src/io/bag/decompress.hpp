#pragma once
/// @file
/// The decompressors of bag chunks: bz2 and LZ4 frames (ROS 1 chunks; roslz4 writes LZ4
/// frames), zstd and LZ4 frames (MCAP chunks, rosbag2 message compression). Every output is
/// bounded by the declared size (at most kMaxChunkBytes) and grows with what the data
/// decompresses to, not with what it declares.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace navmap::io::bag {

/// Decompresses `size` bytes of `compression` ("bz2", "zstd", "lz4" (the LZ4 frame format), or
/// "" / "none" for stored data) into
/// `out`, which must come out exactly `declared_size` bytes (at most kMaxChunkBytes). Returns ""
/// or why not ("unsupported compression", a size mismatch, the decoder's error).
std::string Decompress(const std::string& compression, const std::uint8_t* data, std::size_t size,
                       std::uint64_t declared_size, std::vector<std::uint8_t>& out);

/// Decompresses one zstd stream whose size may not be stated in its frame header (rosbag2's
/// message compression), into at most kMaxChunkBytes. Returns "" or why not.
std::string DecompressZstd(const std::uint8_t* data, std::size_t size,
                           std::vector<std::uint8_t>& out);

}  // namespace navmap::io::bag
