#pragma once
/// @file
/// The few ROS messages navmap reads, decoded from ROS 1 serialisation or CDR (ROS 2):
/// sensor_msgs/LaserScan, nav_msgs/Odometry, tf2_msgs/TFMessage. Only what is needed is kept;
/// every length is checked against the bytes left before anything is allocated.

#include <cstdint>
#include <string>
#include <vector>

#include "message_source.hpp"

namespace navmap::io::bag {

struct Stamp {
  std::int64_t ns = 0;  ///< header stamp, nanoseconds since the epoch (0: not stamped)
};

struct LaserScanMsg {
  Stamp stamp;
  std::string frame_id;
  float angle_min = 0, angle_max = 0, angle_increment = 0;
  float time_increment = 0, scan_time = 0;
  float range_min = 0, range_max = 0;
  std::vector<float> ranges;
};

/// A 3D rigid transform, as ROS messages carry it.
struct Transform3 {
  double x = 0, y = 0, z = 0;
  double qx = 0, qy = 0, qz = 0, qw = 1;
};

struct OdometryMsg {
  Stamp stamp;
  std::string frame_id;        ///< the odometry frame, e.g. "odom"
  std::string child_frame_id;  ///< the robot frame, e.g. "base_link"
  Transform3 pose;
};

struct TransformStampedMsg {
  Stamp stamp;
  std::string frame_id;        ///< parent
  std::string child_frame_id;  ///< child
  Transform3 transform;
};

struct TfMsg {
  std::vector<TransformStampedMsg> transforms;
};

/// Each returns "" or why the bytes are not such a message (cut short, a length beyond the
/// bytes, an unknown CDR encapsulation, bytes left over).
std::string Decode(const RawMessage& raw, Serialization serialization, LaserScanMsg& out);
std::string Decode(const RawMessage& raw, Serialization serialization, OdometryMsg& out);
std::string Decode(const RawMessage& raw, Serialization serialization, TfMsg& out);

}  // namespace navmap::io::bag
