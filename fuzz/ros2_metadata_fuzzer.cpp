/// @file
/// The metadata.yaml of ROS 2 bags (src/io/bag/ros2_metadata.hpp) on arbitrary text: the
/// checks before yaml-cpp (size, nesting) and the reading of its fields must turn anything into
/// metadata or a reason, never a crash, a stack overflow, a hang or an escaping exception.

#include <cstddef>
#include <cstdint>
#include <string>

#include "ros2_metadata.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  navmap::io::bag::Ros2Metadata metadata;
  const std::string why = navmap::io::bag::ParseRos2Metadata("fuzz.yaml", text, metadata);
  if (!why.empty()) return 0;
  if (text.size() > navmap::io::bag::kMaxMetadataBytes) __builtin_trap();
  for (const auto& [name, count] : metadata.counts) {
    if (count < 0) __builtin_trap();
  }
  return 0;
}
