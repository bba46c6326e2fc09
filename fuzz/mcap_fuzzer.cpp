/// @file
/// The MCAP reader (src/io/bag/mcap_storage.cpp) on arbitrary bytes, from memory: lenient and
/// strict, every message read, half the topics selected when the last byte is odd. Whatever
/// the file, the reader returns messages of known topics with non-negative times, reports
/// progress in [0, 1], throws nothing but ParseError (and, lenient, only when the file is no
/// MCAP at all), and never crashes, hangs or allocates beyond its limits.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "mcap_storage.hpp"
#include "navmap/error.hpp"

namespace {

using navmap::io::ReadDiagnostics;
using navmap::io::ReaderOptions;
using navmap::io::bag::BagErrors;
using navmap::io::bag::MemoryInput;
using navmap::io::bag::RawMessage;

void Read(const std::uint8_t* data, std::size_t size, bool strict) {
  ReaderOptions options;
  options.strict = strict;
  ReadDiagnostics diagnostics;
  BagErrors errors("fuzz.mcap", options, diagnostics);
  bool opened = false;
  try {
    auto source =
        navmap::io::bag::OpenMcapStorage(std::make_unique<MemoryInput>(data, size), errors);
    opened = true;
    const std::size_t topics = source->topics().size();
    if (size > 0 && (data[size - 1] & 1) != 0) {
      std::vector<bool> wanted(topics);
      for (std::size_t i = 0; i < topics; i += 2) wanted[i] = true;
      source->Select(wanted);
    }
    RawMessage m;
    unsigned sum = 0;
    while (source->Next(m)) {
      if (m.topic >= topics || m.log_time_ns < 0 || m.where.empty()) __builtin_trap();
      if (m.size > 0) sum += m.data[0] + m.data[m.size - 1];  // the bytes are there (ASan)
      const double p = source->progress();
      if (!(p >= 0.0 && p <= 1.0)) __builtin_trap();
    }
    if (source->records() < 0 || diagnostics.corrupt < 0) __builtin_trap();
    (void)sum;
  } catch (const navmap::ParseError&) {
    if (!strict && opened) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Read(data, size, false);
  Read(data, size, true);
  return 0;
}
