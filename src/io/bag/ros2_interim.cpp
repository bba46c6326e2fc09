/// @file
/// Until the ROS 2 storage readers are in: ROS 2 bags are refused with a clear error.
#include "message_source.hpp"
#include "navmap/error.hpp"

namespace navmap::io::bag {
std::unique_ptr<MessageSource> OpenRos2Bag(const std::string& path, BagErrors&) {
  throw ParseError(path, 0, "ROS 2 bags are not readable in this build");
}
}  // namespace navmap::io::bag
