/// @file
/// Decoding of LaserScan, Odometry and TFMessage from ROS 1 serialisation (little-endian,
/// packed; strings and arrays with a uint32 count; Header has a uint32 seq) and from CDR
/// (4-byte encapsulation header: 00 00 big endian, 00 01 little endian; primitives aligned to
/// their size from the end of that header; strings with a uint32 length that counts their NUL;
/// Header without seq, builtin_interfaces/Time as int32 sec + uint32 nanosec).

#include "ros_messages.hpp"

#include <cstring>
#include <limits>

namespace navmap::io::bag {
namespace {

/// Reads primitives in either encoding; the first failure sticks (error()).
class Cursor {
 public:
  Cursor(const RawMessage& raw, Serialization s) : p_(raw.data), n_(raw.size), cdr_(s == Serialization::kCdr) {
    if (!cdr_) return;
    if (n_ < 4) {
      Fail("shorter than a CDR encapsulation header");
      return;
    }
    // 00 00 / 00 01: CDR big / little endian; 00 06..00 0b: XCDR2 variants (same layout for
    // these final, non-appendable types when they carry no optional members) are refused.
    if (p_[0] != 0 || p_[1] > 1) {
      Fail("CDR encapsulation " + std::to_string(p_[0]) + " " + std::to_string(p_[1]) + " is not plain CDR");
      return;
    }
    big_ = p_[1] == 0;
    base_ = 4;
    pos_ = 4;
  }

  template <typename T>
  T Get() {
    static_assert(std::is_arithmetic_v<T>);
    Align(sizeof(T));
    T value{};
    if (!Need(sizeof(T))) return value;
    std::uint8_t bytes[sizeof(T)];
    std::memcpy(bytes, p_ + pos_, sizeof(T));
    if (big_) {
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
    }
    std::memcpy(&value, bytes, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }

  std::string String() {
    const std::uint32_t len = Get<std::uint32_t>();
    if (!Need(len)) return {};
    std::size_t n = len;
    if (cdr_) {  // counts its NUL
      if (len == 0 || p_[pos_ + len - 1] != 0) {
        Fail("CDR string without its NUL");
        return {};
      }
      n = len - 1;
    }
    std::string s(reinterpret_cast<const char*>(p_ + pos_), n);
    pos_ += len;
    return s;
  }

  /// A sequence's count, checked against the bytes left for `element_bytes` each.
  std::uint32_t Count(std::size_t element_bytes) {
    const std::uint32_t count = Get<std::uint32_t>();
    if (ok() && element_bytes > 0 && count > (n_ - pos_) / element_bytes) {
      Fail("a sequence of " + std::to_string(count) + " elements overruns the message");
      return 0;
    }
    return count;
  }

  Stamp Header(std::string& frame_id) {
    if (!cdr_) Get<std::uint32_t>();  // seq
    Stamp stamp;
    const std::int64_t sec = cdr_ ? std::int64_t{Get<std::int32_t>()} : std::int64_t{Get<std::uint32_t>()};
    const std::uint32_t nsec = Get<std::uint32_t>();
    if (ok() && nsec >= 1000000000u) Fail("header stamp with " + std::to_string(nsec) + " ns");
    stamp.ns = sec * 1000000000 + nsec;
    frame_id = String();
    return stamp;
  }

  Transform3 Pose() {  // geometry_msgs/Point or Vector3, then Quaternion: 7 float64
    Transform3 t;
    t.x = Get<double>();
    t.y = Get<double>();
    t.z = Get<double>();
    t.qx = Get<double>();
    t.qy = Get<double>();
    t.qz = Get<double>();
    t.qw = Get<double>();
    return t;
  }

  void Skip(std::size_t n, std::size_t align) {
    Align(align);
    if (Need(n)) pos_ += n;
  }

  /// "" when all went well; with `whole`, the message must also be used up (CDR may pad to 4).
  std::string Finish(bool whole) const {
    if (!error_.empty()) return error_;
    if (whole && n_ - pos_ > (cdr_ ? 3u : 0u)) return std::to_string(n_ - pos_) + " bytes left over";
    return {};
  }
  [[nodiscard]] bool ok() const { return error_.empty(); }

 private:
  void Align(std::size_t a) {
    if (!cdr_ || !ok()) return;
    const std::size_t rel = pos_ - base_;
    const std::size_t pad = (a - rel % a) % a;
    if (Need(pad)) pos_ += pad;
  }
  bool Need(std::size_t k) {
    if (!ok()) return false;
    if (k > n_ - pos_) {
      Fail("cut short (" + std::to_string(n_) + " bytes)");
      return false;
    }
    return true;
  }
  void Fail(std::string why) {
    if (error_.empty()) error_ = std::move(why);
  }

  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0, base_ = 0;
  bool cdr_, big_ = false;
  std::string error_;
};

}  // namespace

std::string Decode(const RawMessage& raw, Serialization serialization, LaserScanMsg& out) {
  Cursor c(raw, serialization);
  out.stamp = c.Header(out.frame_id);
  out.angle_min = c.Get<float>();
  out.angle_max = c.Get<float>();
  out.angle_increment = c.Get<float>();
  out.time_increment = c.Get<float>();
  out.scan_time = c.Get<float>();
  out.range_min = c.Get<float>();
  out.range_max = c.Get<float>();
  const std::uint32_t n = c.Count(sizeof(float));
  out.ranges.resize(n);
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) out.ranges[i] = c.Get<float>();
  const std::uint32_t m = c.Count(sizeof(float));  // intensities: not used
  c.Skip(std::size_t{m} * sizeof(float), sizeof(float));
  return c.Finish(true);
}

std::string Decode(const RawMessage& raw, Serialization serialization, OdometryMsg& out) {
  Cursor c(raw, serialization);
  out.stamp = c.Header(out.frame_id);
  out.child_frame_id = c.String();
  out.pose = c.Pose();
  c.Skip(36 * sizeof(double), sizeof(double));       // pose covariance
  c.Skip((6 + 36) * sizeof(double), sizeof(double));  // twist and its covariance
  return c.Finish(true);
}

std::string Decode(const RawMessage& raw, Serialization serialization, TfMsg& out) {
  Cursor c(raw, serialization);
  // Each TransformStamped has at least a stamp, two string lengths and 7 float64.
  const std::uint32_t n = c.Count(8 + 8 + 7 * sizeof(double));
  out.transforms.resize(n);
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    TransformStampedMsg& t = out.transforms[i];
    t.stamp = c.Header(t.frame_id);
    t.child_frame_id = c.String();
    t.transform = c.Pose();
  }
  return c.Finish(true);
}

}  // namespace navmap::io::bag
