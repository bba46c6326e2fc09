#pragma once
/// @file
/// Decompression of bag chunks into a buffer of the size the container declares. The size is
/// checked against kMaxChunkBytes before anything is allocated, and the output must fill it
/// exactly: a stream that ends early, runs long or is damaged is an error, never a partial chunk.

#include <cstdint>
#include <string>
#include <vector>

namespace navmap::io::bag {

/// Decompresses `size` bytes at `data`, compressed with `method` ("bz2", "lz4" (the LZ4 frame
/// format, as rosbag's roslz4 and MCAP write it), "zstd", or "none" / "" for stored), into
/// `out`, which gets exactly `declared_size` bytes. Returns "" or why it failed.
std::string Decompress(const std::string& method, const std::uint8_t* data, std::size_t size,
                       std::uint64_t declared_size, std::vector<std::uint8_t>& out);

}  // namespace navmap::io::bag
