/// @file
/// The LogReader of ROS bags: sensor_msgs/LaserScan messages become scans, with the robot's
/// odometry at each scan's stamp from nav_msgs/Odometry or from /tf (odom_frame -> base_frame),
/// and the sensor's mounting from the transforms base_frame -> laser_frame (/tf_static).
///
/// Messages come in the bag's storage order (receive time). A scan waits until the odometry
/// brackets its stamp (it is then interpolated) or until the bag has moved kOdometryWaitNs past
/// the scan's receive time (then the latest odometry up to kOdometryHoldNs before the stamp is
/// used, or none), so memory stays bounded whatever the bag holds.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../open_input.hpp"
#include "mcap_fields.hpp"
#include "mcap_storage.hpp"
#include "message_source.hpp"
#include "navmap/error.hpp"
#include "navmap/io/log_reader.hpp"
#include "navmap/limits.hpp"
#include "ros_messages.hpp"

namespace navmap::io {
namespace {

using bag::MessageSource;
using bag::RawMessage;
using bag::Serialization;
using bag::Topic;

constexpr char kLaserScan[] = "sensor_msgs/LaserScan";
constexpr char kOdometryType[] = "nav_msgs/Odometry";
constexpr char kTfMessage[] = "tf2_msgs/TFMessage";
/// How long (receive time) a scan waits for the odometry after it, and how old the odometry
/// before it may be when nothing after it comes.
constexpr std::int64_t kOdometryWaitNs = 1'000'000'000;
constexpr std::int64_t kOdometryHoldNs = 200'000'000;
/// The samples kept of each moving transform: far more than the wait needs at 1 kHz.
constexpr std::size_t kMaxSamplesPerEdge = 4096;
/// Longest chain of frames followed from one frame to another.
constexpr int kMaxFrameHops = 32;

/// "/base_link" and "base_link" are the same frame (ROS 1 tf used a leading slash).
std::string Frame(const std::string& name) {
  return !name.empty() && name.front() == '/' ? name.substr(1) : name;
}

Pose2 ToPose2(const bag::Transform3& t) {
  const double yaw = std::atan2(2.0 * (t.qw * t.qz + t.qx * t.qy), 1.0 - 2.0 * (t.qy * t.qy + t.qz * t.qz));
  return Pose2(t.x, t.y, yaw);
}

bool Finite(const bag::Transform3& t) {
  return std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.z) && std::isfinite(t.qx) &&
         std::isfinite(t.qy) && std::isfinite(t.qz) && std::isfinite(t.qw) &&
         std::abs(t.x) <= limits::kMaxCoordinateM && std::abs(t.y) <= limits::kMaxCoordinateM &&
         t.qx * t.qx + t.qy * t.qy + t.qz * t.qz + t.qw * t.qw > 1e-12;
}

Pose2 Interpolate(const Pose2& a, const Pose2& b, double f) {
  return Pose2(a.x() + f * (b.x() - a.x()), a.y() + f * (b.y() - a.y()),
               a.theta() + f * WrapAngle(b.theta() - a.theta()));
}

/// The transforms between frames: fixed ones (/tf_static) and moving ones with their history.
class FrameTree {
 public:
  enum class Lookup { kFound, kWait, kNone };

  void AddFixed(const std::string& parent, const std::string& child, const Pose2& T_parent_child) {
    Edge& e = edges_[child];
    e.parent = parent;
    e.fixed = true;
    e.samples.assign(1, {0, T_parent_child});
  }
  void AddMoving(const std::string& parent, const std::string& child, std::int64_t t_ns,
                 const Pose2& T_parent_child) {
    Edge& e = edges_[child];
    if (e.fixed && e.parent == parent) return;  // a static transform also sent on /tf
    if (e.parent != parent) e.samples.clear();  // the frame moved to another parent
    e.parent = parent;
    e.fixed = false;
    if (!e.samples.empty() && t_ns < e.samples.back().first) return;  // out of order: dropped
    if (!e.samples.empty() && t_ns == e.samples.back().first) {
      e.samples.back().second = T_parent_child;
      return;
    }
    e.samples.emplace_back(t_ns, T_parent_child);
    if (e.samples.size() > kMaxSamplesPerEdge) e.samples.pop_front();
  }

  /// T_ancestor_child at t_ns. kWait: a moving transform on the way has no sample at or after
  /// t_ns yet (with `final`, the latest up to kOdometryHoldNs before is taken instead).
  Lookup Find(const std::string& ancestor, const std::string& child, std::int64_t t_ns, bool final,
              Pose2& out) const {
    Pose2 T_frame_child;  // frame walking up from the child
    std::string frame = child;
    for (int hop = 0; hop <= kMaxFrameHops; ++hop) {
      if (frame == ancestor) {
        out = T_frame_child;
        return Lookup::kFound;
      }
      const auto it = edges_.find(frame);
      if (it == edges_.end()) return final ? Lookup::kNone : Lookup::kWait;  // not seen yet
      Pose2 step;
      const Lookup r = At(it->second, t_ns, final, step);
      if (r != Lookup::kFound) return r;
      T_frame_child = step * T_frame_child;
      frame = it->second.parent;
    }
    return Lookup::kNone;
  }

 private:
  struct Edge {
    std::string parent;
    bool fixed = false;
    std::deque<std::pair<std::int64_t, Pose2>> samples;
  };

  static Lookup At(const Edge& e, std::int64_t t, bool final, Pose2& out) {
    if (e.samples.empty()) return final ? Lookup::kNone : Lookup::kWait;
    if (e.fixed) {
      out = e.samples.front().second;
      return Lookup::kFound;
    }
    const auto after = std::lower_bound(e.samples.begin(), e.samples.end(), t,
                                        [](const auto& s, std::int64_t v) { return s.first < v; });
    if (after != e.samples.end() && after->first == t) {
      out = after->second;
      return Lookup::kFound;
    }
    if (after == e.samples.begin()) return Lookup::kNone;  // before the first sample
    const auto before = std::prev(after);
    if (after == e.samples.end()) {
      if (!final) return Lookup::kWait;
      if (t - before->first > kOdometryHoldNs) return Lookup::kNone;
      out = before->second;
      return Lookup::kFound;
    }
    const double f = static_cast<double>(t - before->first) / static_cast<double>(after->first - before->first);
    out = Interpolate(before->second, after->second, f);
    return Lookup::kFound;
  }

  std::map<std::string, Edge> edges_;
};

/// One scan waiting for its odometry.
struct Pending {
  Scan scan;
  std::int64_t stamp_ns = 0;     ///< where the odometry is looked up
  std::int64_t received_ns = 0;  ///< the bag's receive time
  std::string laser_frame;
};

/// The topics, one per line ("\n  /scan (sensor_msgs/LaserScan, 120 messages)"), or in one
/// line, separated by commas.
std::string TopicList(const std::vector<Topic>& topics, bool one_line = false) {
  std::ostringstream out;
  for (const Topic& t : topics) {
    out << (one_line ? (&t == &topics.front() ? " " : ", ") : "\n  ") << t.name << " (" << t.type;
    if (t.message_count >= 0) out << ", " << t.message_count << " messages";
    out << ")";
  }
  return out.str();
}

class BagReader final : public LogReader {
 public:
  /// `open` makes the source, reporting to the reader's errors.
  template <typename Open>
  BagReader(const std::string& path, LogFormat format, const ReaderOptions& options, Open open)
      : path_(path), format_(format), options_(options), errors_(path, options_, diagnostics_) {
    source_ = open(errors_);
    PickTopics();
  }

  bool Next(Scan& scan) override {
    for (;;) {
      if (!pending_.empty() && Release(pending_.front(), done_, scan)) {
        pending_.pop_front();
        ++diagnostics_.scans;
        return true;
      }
      if (done_) {
        if (pending_.empty()) return false;
        continue;  // Release with done_ always succeeds
      }
      RawMessage m;
      if (!source_->Next(m)) {
        done_ = true;
        diagnostics_.records = source_->records();
        continue;
      }
      diagnostics_.records = source_->records();
      latest_received_ns_ = std::max(latest_received_ns_, m.log_time_ns);
      Handle(m);
    }
  }

  [[nodiscard]] const ReadDiagnostics& diagnostics() const override { return diagnostics_; }
  [[nodiscard]] LogFormat format() const override { return format_; }
  [[nodiscard]] const std::string& path() const override { return path_; }
  [[nodiscard]] double progress() const override { return source_->progress(); }

 private:
  enum class Role { kNone, kScan, kOdometry, kTf, kTfStatic };

  void PickTopics() {
    const std::vector<Topic>& topics = source_->topics();
    const BagOptions& o = options_.bag;
    scan_topic_ = Choose(o.scan_topic, kLaserScan, "--scan-topic", true);
    std::string odom = o.odom_topic;
    if (odom.empty()) {
      odom = Choose({}, kOdometryType, "--odom-topic", false);
      if (odom.empty() && HasTopic("/tf", kTfMessage)) odom = "/tf";
    } else if (!HasTopic(odom, kOdometryType) && !HasTopic(odom, kTfMessage)) {
      throw ParseError(path_, 0, "--odom-topic " + odom + ": no nav_msgs/Odometry or tf2_msgs/TFMessage topic of that name; the bag holds:" + TopicList(topics));
    }
    odom_topic_ = odom;
    odom_from_tf_ = !odom.empty() && HasTopic(odom, kTfMessage);
    if (odom.empty()) errors_.Note("no odometry: no nav_msgs/Odometry topic and no /tf");
    std::vector<bool> wanted(topics.size(), false);
    std::vector<Topic> others;
    roles_.assign(topics.size(), Role::kNone);
    for (std::size_t i = 0; i < topics.size(); ++i) {
      const std::string type = bag::NormalizeType(topics[i].type);
      if (topics[i].name == scan_topic_ && type == kLaserScan) {
        roles_[i] = Role::kScan;
      } else if (topics[i].name == odom_topic_ && type == kOdometryType) {
        roles_[i] = Role::kOdometry;
      } else if (type == kTfMessage && (topics[i].name == "/tf" || topics[i].name == odom_topic_)) {
        roles_[i] = Role::kTf;
      } else if (type == kTfMessage && topics[i].name == "/tf_static") {
        roles_[i] = Role::kTfStatic;
      } else {
        others.push_back(topics[i]);
        continue;
      }
      wanted[i] = true;
    }
    source_->Select(wanted);
    std::string read = "scans from " + scan_topic_;
    if (!odom_topic_.empty()) read += ", odometry from " + odom_topic_;
    errors_.Note(read);
    if (!others.empty()) errors_.Note("topics not read:" + TopicList(others, true));
    odom_frame_ = Frame(o.odom_frame);
    base_frame_ = Frame(o.base_frame);
    laser_frame_ = Frame(o.laser_frame);
  }

  [[nodiscard]] bool HasTopic(const std::string& name, const char* type) const {
    for (const Topic& t : source_->topics()) {
      if (t.name == name && bag::NormalizeType(t.type) == type) return true;
    }
    return false;
  }

  /// The topic of `type` named by the user, or the only one; throws when none (if required) or
  /// several are there.
  std::string Choose(const std::string& given, const char* type, const char* flag, bool required) {
    const std::vector<Topic>& topics = source_->topics();
    std::set<std::string> candidates;
    for (const Topic& t : topics) {
      if (bag::NormalizeType(t.type) == type) candidates.insert(t.name);
    }
    if (!given.empty()) {
      if (candidates.count(given) == 0) {
        throw ParseError(path_, 0, std::string(flag) + " " + given + ": no " + type +
                                       " topic of that name; the bag holds:" + TopicList(topics));
      }
      return given;
    }
    if (candidates.size() == 1) return *candidates.begin();
    if (candidates.empty()) {
      if (!required) return {};
      throw ParseError(path_, 0, std::string("no ") + type + " topic; the bag holds:" + TopicList(topics));
    }
    throw ParseError(path_, 0, std::to_string(candidates.size()) + " " + type + " topics: choose one with " +
                                   flag + "; the bag holds:" + TopicList(topics));
  }

  void Handle(const RawMessage& m) {
    const Role role = m.topic < roles_.size() ? roles_[m.topic] : Role::kNone;
    const Serialization s = source_->topics()[m.topic].serialization;
    switch (role) {
      case Role::kScan: HandleScan(m, s); break;
      case Role::kOdometry: HandleOdometry(m, s); break;
      case Role::kTf:
      case Role::kTfStatic: HandleTf(m, s, role == Role::kTfStatic); break;
      case Role::kNone: break;
    }
  }

  /// The time a message stands for: its header stamp, or its receive time when not stamped.
  std::int64_t TimeOf(const bag::Stamp& stamp, const RawMessage& m) {
    if (stamp.ns != 0) return stamp.ns;
    if (!unstamped_noted_) {
      unstamped_noted_ = true;
      errors_.Note("messages with a zero header stamp: their receive time is used");
    }
    return m.log_time_ns;
  }

  void HandleOdometry(const RawMessage& m, Serialization s) {
    bag::OdometryMsg msg;
    if (std::string why = bag::Decode(m, s, msg); !why.empty()) {
      errors_.Corrupt(m.where, "nav_msgs/Odometry: " + why);
      return;
    }
    if (!Finite(msg.pose)) {
      errors_.Corrupt(m.where, "nav_msgs/Odometry: a pose that is not finite or beyond the limits");
      return;
    }
    const std::string parent = Frame(msg.frame_id), child = Frame(msg.child_frame_id);
    if (odom_frame_.empty()) odom_frame_ = parent.empty() ? "odom" : parent;
    if (base_frame_.empty()) base_frame_ = child.empty() ? "base_link" : child;
    ++diagnostics_.odometry;
    frames_.AddMoving(parent.empty() ? odom_frame_ : parent, child.empty() ? base_frame_ : child,
                      TimeOf(msg.stamp, m), ToPose2(msg.pose));
  }

  void HandleTf(const RawMessage& m, Serialization s, bool fixed) {
    bag::TfMsg msg;
    if (std::string why = bag::Decode(m, s, msg); !why.empty()) {
      errors_.Corrupt(m.where, "tf2_msgs/TFMessage: " + why);
      return;
    }
    bool moving = false;
    for (const bag::TransformStampedMsg& t : msg.transforms) {
      if (!Finite(t.transform)) {
        errors_.Corrupt(m.where, "tf2_msgs/TFMessage: a transform that is not finite or beyond the limits");
        continue;
      }
      const std::string parent = Frame(t.frame_id), child = Frame(t.child_frame_id);
      if (parent.empty() || child.empty() || parent == child) continue;
      if (fixed) {
        frames_.AddFixed(parent, child, ToPose2(t.transform));
      } else {
        frames_.AddMoving(parent, child, TimeOf(t.stamp, m), ToPose2(t.transform));
        moving = true;
      }
    }
    if (moving && odom_from_tf_) ++diagnostics_.odometry;
  }

  void HandleScan(const RawMessage& m, Serialization s) {
    bag::LaserScanMsg msg;
    if (std::string why = bag::Decode(m, s, msg); !why.empty()) {
      errors_.Corrupt(m.where, "sensor_msgs/LaserScan: " + why);
      return;
    }
    Pending p;
    if (std::string why = ToScan(msg, p.scan); !why.empty()) {
      errors_.Corrupt(m.where, "sensor_msgs/LaserScan: " + why);
      return;
    }
    p.stamp_ns = TimeOf(msg.stamp, m);
    p.received_ns = m.log_time_ns;
    p.laser_frame = Frame(msg.frame_id);
    p.scan.stamp_s = static_cast<double>(p.stamp_ns / 1'000'000'000) +
                     static_cast<double>(p.stamp_ns % 1'000'000'000) * 1e-9;
    pending_.push_back(std::move(p));
  }

  /// The scan of a LaserScan: beams in increasing angle, each classified as REP 117 says
  /// (NaN: no measurement; +inf: no return; -inf: too close; outside [range_min, range_max]:
  /// below the minimum or no return). Returns "" or why the message is not a usable scan.
  static std::string ToScan(const bag::LaserScanMsg& msg, Scan& scan) {
    const std::size_t n = msg.ranges.size();
    if (n < 2) return std::to_string(n) + " ranges, at least 2 needed for the beam spacing";
    if (n > limits::kMaxBeamsPerScan) return std::to_string(n) + " ranges exceed limits::kMaxBeamsPerScan";
    const double a0 = msg.angle_min, a1 = msg.angle_max, inc = msg.angle_increment;
    if (!std::isfinite(a0) || !std::isfinite(a1) || !std::isfinite(inc) || std::abs(a0) > limits::kMaxFieldOfViewRad ||
        std::abs(a1) > limits::kMaxFieldOfViewRad) {
      return "angles not finite or beyond two turns";
    }
    // Spread the beams evenly between angle_min and angle_max, which float32 holds to 1e-7,
    // rather than stepping the float32 increment, whose rounding grows with the beam index;
    // the increment when the two disagree (angle_max then is not the last beam's).
    const double span = static_cast<double>(n - 1);
    double step = inc;
    if (std::abs(a0 + span * inc - a1) <= 0.5 * std::abs(inc)) step = (a1 - a0) / span;
    if (!(std::abs(step) >= limits::kMinAngularStepRad) || std::abs(step) * span > limits::kMaxFieldOfViewRad) {
      return "angle_increment " + std::to_string(inc) + " rad out of range for " + std::to_string(n) + " beams";
    }
    SensorModel sensor;
    sensor.angular_resolution_rad = std::abs(step);
    sensor.min_range_m = std::isfinite(msg.range_min) && msg.range_min > 0.0f ? msg.range_min : 0.0;
    // A range_max that is not above range_min, or beyond what any scanner measures, states
    // nothing.
    sensor.max_range_m = std::isfinite(msg.range_max) && msg.range_max > sensor.min_range_m &&
                                 msg.range_max <= limits::kMaxRangeM
                             ? static_cast<double>(msg.range_max)
                             : std::numeric_limits<double>::infinity();
    sensor.range_noise_m = 0.0;  // LaserScan does not state it
    scan.sensor = sensor;
    scan.ranges_m.resize(n);
    scan.angles_rad.resize(n);
    scan.status.resize(n);
    const bool reverse = step < 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = reverse ? n - 1 - k : k;
      const float r = msg.ranges[i];
      scan.ranges_m[k] = r;
      scan.angles_rad[k] = a0 + static_cast<double>(i) * step;
      if (std::isnan(r)) {
        scan.status[k] = BeamStatus::kNotFinite;
      } else if (std::isinf(r)) {
        scan.status[k] = r > 0 ? BeamStatus::kMaxRange : BeamStatus::kBelowMin;
      } else {
        scan.status[k] = ClassifyBeam(r, sensor);
      }
    }
    scan.T_odom_robot.reset();
    scan.source = "LaserScan";
    return {};
  }

  /// Gives the scan its odometry and mounting when they are known; false to wait for more.
  bool Release(Pending& p, bool final, Scan& out) {
    final = final || latest_received_ns_ - p.received_ns > kOdometryWaitNs;
    const std::string laser = laser_frame_.empty() ? p.laser_frame : laser_frame_;
    const std::string base = base_frame_.empty() ? "base_link" : base_frame_;
    if (!odom_topic_.empty()) {
      const std::string odom = odom_frame_.empty() ? "odom" : odom_frame_;
      Pose2 T_odom_robot;
      switch (frames_.Find(odom, base, p.stamp_ns, final, T_odom_robot)) {
        case FrameTree::Lookup::kWait: return false;
        case FrameTree::Lookup::kFound: p.scan.T_odom_robot = T_odom_robot; break;
        case FrameTree::Lookup::kNone: break;  // no odometry for this scan
      }
    }
    Pose2 mount;
    if (!laser.empty() && laser != base) {
      if (frames_.Find(base, laser, p.stamp_ns, true, mount) != FrameTree::Lookup::kFound) {
        mount = Pose2();
        if (!mount_noted_) {
          mount_noted_ = true;
          errors_.Note("no transform from " + base + " to the laser frame " + laser +
                       ": the scanner is taken at the robot's origin");
        }
      }
    }
    p.scan.T_robot_sensor = mount;
    if (!frames_noted_) {
      frames_noted_ = true;
      std::string frames = "frames: " + (laser.empty() ? std::string("(laser frame not stated)") : laser) +
                           " on " + base;
      if (!odom_topic_.empty()) frames += ", odometry " + (odom_frame_.empty() ? std::string("odom") : odom_frame_) + " -> " + base;
      errors_.Note(frames);
    }
    p.scan.Sanitize();
    out = std::move(p.scan);
    return true;
  }

  std::string path_;
  LogFormat format_;
  ReaderOptions options_;
  ReadDiagnostics diagnostics_;
  bag::BagErrors errors_;
  std::unique_ptr<MessageSource> source_;
  std::vector<Role> roles_;
  std::string scan_topic_, odom_topic_;
  bool odom_from_tf_ = false;
  std::string odom_frame_, base_frame_, laser_frame_;
  FrameTree frames_;
  std::deque<Pending> pending_;
  std::int64_t latest_received_ns_ = std::numeric_limits<std::int64_t>::min();
  bool done_ = false;
  bool unstamped_noted_ = false, mount_noted_ = false, frames_noted_ = false;
};

/// Whether `head` starts with the MCAP magic.
bool StartsWithMcapMagic(std::string_view head) {
  return head.size() >= sizeof(bag::mcap::kMagic) &&
         std::memcmp(head.data(), bag::mcap::kMagic, sizeof(bag::mcap::kMagic)) == 0;
}

/// The kind of bag at `path`: a directory or a storage file of ROS 2, or a ROS 1 bag; none.
std::optional<LogFormat> BagFormat(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return LogFormat::kRos2Bag;
  const std::string head = detail::ReadPrefix(path, 16).value_or("");
  const std::string_view h(head);
  if (h.substr(0, sizeof(bag::kRos1Magic) - 1) == bag::kRos1Magic) return LogFormat::kRos1Bag;
  if (StartsWithMcapMagic(h)) return LogFormat::kRos2Bag;
  if (h.substr(0, 16) == std::string_view("SQLite format 3\0", 16)) return LogFormat::kRos2Bag;
  return std::nullopt;
}

}  // namespace

namespace detail {
std::optional<LogFormat> DetectBagFormat(const std::string& path) { return BagFormat(path); }
}  // namespace detail

namespace {
void CheckBagOptions(const ReaderOptions& options) {
  if (options.max_kept_messages < 0) {
    ThrowIfInvalid({{"ReaderOptions.max_kept_messages", std::to_string(options.max_kept_messages), "must be >= 0"}});
  }
}
}  // namespace

std::unique_ptr<LogReader> OpenRawRosBag(const std::string& path, const ReaderOptions& options) {
  CheckBagOptions(options);
  const std::optional<LogFormat> format = BagFormat(path);
  if (!format) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw ParseError(path, 0, "cannot open: no such file or directory");
    throw ParseError(path, 0, "not a ROS bag (neither a ROS 1 bag, an MCAP or sqlite3 file, nor a ROS 2 bag directory)");
  }
  return std::make_unique<BagReader>(path, *format, options, [&](bag::BagErrors& errors) {
    return *format == LogFormat::kRos1Bag ? bag::OpenRos1Bag(path, errors) : bag::OpenRos2Bag(path, errors);
  });
}

std::unique_ptr<LogReader> OpenRawRosBagBuffer(std::string_view data, const std::string& name,
                                               const ReaderOptions& options) {
  CheckBagOptions(options);
  const bool mcap = StartsWithMcapMagic(data);
  return std::make_unique<BagReader>(
      name, mcap ? LogFormat::kRos2Bag : LogFormat::kRos1Bag, options,
      [&](bag::BagErrors& errors) -> std::unique_ptr<MessageSource> {
        if (!mcap) return bag::OpenRos1BagBuffer(data, name, errors);
        const auto* bytes = reinterpret_cast<const std::uint8_t*>(data.data());
        return bag::OpenMcapStorage(std::make_unique<bag::MemoryInput>(bytes, data.size()), errors);
      });
}

std::unique_ptr<LogReader> OpenRosBag(const std::string& path, const ReaderOptions& options) {
  return ResolveSensorModel(OpenRawRosBag(path, options), options);
}

}  // namespace navmap::io
