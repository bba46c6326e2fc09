/// @file
/// The bag reader on a ROS 1 bag (chunks stored / bz2 / lz4, the index) or an MCAP file (chunks
/// stored / zstd / lz4), with the messages' decoding (ROS 1 serialisation, CDR), topics, frames,
/// odometry interpolation and the sensor-model resolution, on arbitrary bytes: never a crash, a hang or unbounded memory, and every scan returned is one
/// the mapper can take as it is.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/limits.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  navmap::io::ReaderOptions options;
  options.infer_scans = 4;
  try {
    auto reader = navmap::io::ResolveSensorModel(
        navmap::io::OpenRawRosBagBuffer(bytes, "fuzz.bag", options), options);
    navmap::Scan scan;
    while (reader->Next(scan)) {
      const bool sane = scan.Consistent() && scan.size() >= 2 &&
                        scan.size() <= navmap::limits::kMaxBeamsPerScan;
      if (!sane) __builtin_trap();
    }
    const navmap::io::ReadDiagnostics& d = reader->diagnostics();
    if (d.scans < 0 || d.corrupt < 0) __builtin_trap();
  } catch (const navmap::ParseError&) {
    // not a bag, or no LaserScan topic: named, not a crash
  }
  return 0;
}
