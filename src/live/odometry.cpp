#include "navmap/live/odometry.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "navmap/limits.hpp"

namespace navmap::live {

OdometryBuffer::OdometryBuffer(const OdometryBufferParams& params) : params_(params) {
  ThrowIfInvalid(params_.Validate());
}

bool OdometryBuffer::Push(double stamp_s, const Pose2& T_odom_robot) {
  if (!std::isfinite(stamp_s) || (!samples_.empty() && !(stamp_s > samples_.back().stamp_s))) {
    ++stats_.out_of_order;
    return false;
  }
  samples_.push_back({stamp_s, T_odom_robot});
  if (samples_.size() > params_.max_samples) samples_.pop_front();
  ++stats_.pushed;
  return true;
}

namespace {

Pose2 Lerp(const OdometrySample& a, const OdometrySample& b, double stamp_s) {
  const double dt = b.stamp_s - a.stamp_s;
  const double f = dt > 0 ? (stamp_s - a.stamp_s) / dt : 0.0;
  const Pose2& p = a.T_odom_robot;
  const Pose2& q = b.T_odom_robot;
  const double dtheta = WrapAngle(q.theta() - p.theta());
  return {p.x() + f * (q.x() - p.x()), p.y() + f * (q.y() - p.y()), p.theta() + f * dtheta};
}

}  // namespace

std::optional<Pose2> OdometryBuffer::At(double stamp_s) {
  while (samples_.size() > 2 && samples_[1].stamp_s < stamp_s - params_.horizon_s) {
    samples_.pop_front();
  }
  if (samples_.empty() || !std::isfinite(stamp_s)) {
    ++stats_.misses;
    return std::nullopt;
  }
  const OdometrySample& first = samples_.front();
  const OdometrySample& last = samples_.back();
  // A sample within kSameInstantS of the stamp is at the stamp: its pose, however far its
  // neighbours are.
  if (first.stamp_s - stamp_s > 0.0 && first.stamp_s - stamp_s <= kSameInstantS) {
    ++stats_.interpolated;
    return first.T_odom_robot;
  }
  if (stamp_s - last.stamp_s > 0.0 && stamp_s - last.stamp_s <= kSameInstantS) {
    ++stats_.interpolated;
    return last.T_odom_robot;
  }
  if (stamp_s < first.stamp_s) {
    // Just before the oldest sample (a scan stamped a moment before the first odometry):
    // extrapolated back as far as forward; with one sample, that sample.
    if (first.stamp_s - stamp_s > params_.max_extrapolation_s) {
      ++stats_.misses;
      return std::nullopt;
    }
    ++stats_.extrapolated;
    if (samples_.size() < 2 || samples_[1].stamp_s - first.stamp_s > params_.max_gap_s) {
      return first.T_odom_robot;
    }
    return Lerp(first, samples_[1], stamp_s);
  }
  if (stamp_s > last.stamp_s) {
    // Just past the newest sample: extrapolated at the last velocity; with one sample (or
    // after a gap), that sample.
    if (stamp_s - last.stamp_s > params_.max_extrapolation_s) {
      ++stats_.misses;
      return std::nullopt;
    }
    ++stats_.extrapolated;
    if (samples_.size() < 2) return last.T_odom_robot;
    const OdometrySample& prev = samples_[samples_.size() - 2];
    if (last.stamp_s - prev.stamp_s > params_.max_gap_s) return last.T_odom_robot;
    return Lerp(prev, last, stamp_s);
  }
  // The first sample at or after stamp_s; samples are few per second, a binary search is cheap.
  std::size_t lo = 0, hi = samples_.size() - 1;
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (samples_[mid].stamp_s < stamp_s)
      lo = mid + 1;
    else
      hi = mid;
  }
  const OdometrySample& b = samples_[lo];
  if (b.stamp_s - stamp_s <= kSameInstantS || lo == 0) {
    ++stats_.interpolated;
    return b.T_odom_robot;
  }
  const OdometrySample& a = samples_[lo - 1];
  if (stamp_s - a.stamp_s <= kSameInstantS) {
    ++stats_.interpolated;
    return a.T_odom_robot;
  }
  if (b.stamp_s - a.stamp_s > params_.max_gap_s) {
    ++stats_.misses;
    return std::nullopt;
  }
  ++stats_.interpolated;
  return Lerp(a, b, stamp_s);
}

bool ParseOdometryLine(std::string_view line, OdometrySample& out, std::string& error) {
  double v[4];
  std::size_t pos = 0;
  const std::string text(line);
  for (int k = 0; k < 4; ++k) {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
    if (pos == text.size()) {
      error = "expected 'stamp x y theta', got " + std::to_string(k) + " field(s)";
      return false;
    }
    char* end = nullptr;
    v[k] = std::strtod(text.c_str() + pos, &end);
    const std::size_t used = static_cast<std::size_t>(end - (text.c_str() + pos));
    static const char* const kNames[] = {"stamp", "x", "y", "theta"};
    if (used == 0 || (*end != '\0' && !std::isspace(static_cast<unsigned char>(*end))) ||
        !std::isfinite(v[k])) {
      error = std::string("field '") + kNames[k] + "' is not a finite number";
      return false;
    }
    // x, y beyond any map; theta bounded alike (an unwrapped heading of 1e7 rad is 1.6 million
    // turns, and cos / sin stay exact to 2e-9 rad there).
    const double bound = k == 0 ? limits::kMaxStampS : limits::kMaxCoordinateM;
    if (!limits::Within(v[k], bound)) {
      char why[160];
      std::snprintf(why, sizeof why, "field '%s' = %g beyond +-%g (limits::%s)", kNames[k], v[k],
                    bound, k == 0 ? "kMaxStampS" : "kMaxCoordinateM");
      error = why;
      return false;
    }
    pos += used;
  }
  while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
  if (pos != text.size()) {
    error = "expected 'stamp x y theta', got more than 4 fields";
    return false;
  }
  out.stamp_s = v[0];
  out.T_odom_robot = Pose2(v[1], v[2], v[3]);
  return true;
}

std::string FormatOdometryLine(const OdometrySample& s) {
  char buf[128];
  // The pose to the last bit (17 significant digits read back to the same double): a log's
  // odometry served this way is the one its replay reads.
  std::snprintf(buf, sizeof buf, "%.6f %.17g %.17g %.17g\n", s.stamp_s, s.T_odom_robot.x(),
                s.T_odom_robot.y(), s.T_odom_robot.theta());
  return buf;
}

std::vector<OdometrySample> OdometryLineReader::Feed(const std::uint8_t* data, std::size_t size) {
  constexpr std::size_t kMaxLine = 4096;
  std::vector<OdometrySample> out;
  for (std::size_t i = 0; i < size; ++i) {
    const char c = static_cast<char>(data[i]);
    if (c != '\n') {
      if (line_.size() < kMaxLine)
        line_.push_back(c);
      else
        overlong_ = true;
      continue;
    }
    ++line_number_;
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();
    std::string error;
    OdometrySample s;
    const std::size_t first = line_.find_first_not_of(" \t");
    if (overlong_) {
      error = "longer than 4 KiB";
    } else if (first == std::string::npos || line_[first] == '#') {
      // blank or comment
    } else if (ParseOdometryLine(line_, s, error)) {
      ++stats_.lines;
      out.push_back(s);
    }
    if (!error.empty()) {
      ++stats_.bad_lines;
      if (errors_.size() < 10)
        errors_.push_back("line " + std::to_string(line_number_) + ": " + error);
    }
    line_.clear();
    overlong_ = false;
  }
  return out;
}

void OdometryLineReader::Reset() {
  if (!line_.empty() || overlong_) ++stats_.truncated;
  line_.clear();
  overlong_ = false;
}

}  // namespace navmap::live
