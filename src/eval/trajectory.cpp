// TUM trajectories (navmap/eval/trajectory.hpp) and the line readers of src/eval
// (text_lines.hpp).
#include "navmap/eval/trajectory.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <istream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/limits.hpp"
#include "text_lines.hpp"

namespace navmap::eval {

namespace detail {

namespace {

/// Splits `line` at blanks, dropping everything from the first '#'.
std::vector<std::string_view> SplitFields(std::string_view line) {
  line = line.substr(0, line.find('#'));
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (true) {
    while (i < line.size() && std::strchr(" \t\r\v\f", line[i]) != nullptr) ++i;
    if (i == line.size()) return fields;
    const std::size_t begin = i;
    while (i < line.size() && std::strchr(" \t\r\v\f", line[i]) == nullptr) ++i;
    fields.push_back(line.substr(begin, i - begin));
  }
}

/// Parses the whole of `token` as a finite number; throws ParseError naming `field` otherwise.
double ParseField(std::string_view token, const char* field, const std::string& file,
                  long line) {
  double value = 0.0;
  const char* begin = token.data() + (!token.empty() && token.front() == '+' ? 1 : 0);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  const char* problem = nullptr;
  if (ptr != end || begin == end || *begin == '+' ||
      (ec != std::errc() && ec != std::errc::result_out_of_range)) {
    problem = "not a number";
  } else if (ec == std::errc::result_out_of_range) {
    problem = "out of range";
  } else if (!std::isfinite(value)) {
    problem = "not finite";
  }
  if (problem != nullptr) {
    throw ParseError(
        file, line,
        std::string("field '") + field + "': " + problem + ": '" + std::string(token) + "'");
  }
  return value;
}

}  // namespace

bool ParseFields(std::string_view text, const char* const* names, std::size_t count,
                 const char* layout, const std::string& file, long line, double* out) {
  const auto fields = SplitFields(text);
  if (fields.empty()) return false;
  if (fields.size() != count) {
    throw ParseError(file, line,
                     "expected " + std::to_string(count) + " fields (" + layout + "), found " +
                         std::to_string(fields.size()));
  }
  for (std::size_t i = 0; i < count; ++i) out[i] = ParseField(fields[i], names[i], file, line);
  return true;
}

void CheckLimit(double value, double bound, const char* field, const char* limit,
                const std::string& file, long line) {
  if (std::fabs(value) <= bound) return;
  char text[96];
  std::snprintf(text, sizeof text, "%g beyond %s (%g)", value, limit, bound);
  throw ParseError(file, line, std::string("field '") + field + "': " + text);
}

bool ReadLine(std::istream& in, std::string& text, const std::string& file, long line) {
  text.clear();
  std::streambuf* buffer = in.rdbuf();
  if (buffer == nullptr) return false;
  constexpr int kEof = std::char_traits<char>::eof();
  for (int c = buffer->sbumpc(); c != kEof; c = buffer->sbumpc()) {
    if (c == '\n') return true;
    if (text.size() == limits::kMaxLineBytes) {
      while (c != kEof && c != '\n') c = buffer->sbumpc();
      throw ParseError(file, line, "line longer than limits::kMaxLineBytes (" +
                                       std::to_string(limits::kMaxLineBytes) + " bytes)");
    }
    text.push_back(static_cast<char>(c));
  }
  return !text.empty();
}

std::ifstream OpenText(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ParseError(path, 0, "is a directory");
  errno = 0;
  std::ifstream in(path);
  if (!in) {
    throw ParseError(
        path, 0,
        std::string("cannot open: ") + (errno != 0 ? std::strerror(errno) : "unknown error"));
  }
  return in;
}

}  // namespace detail

TumWriter::TumWriter(std::string path) : path_(std::move(path)) {
  errno = 0;
  file_.reset(std::fopen(path_.c_str(), "w"));
  if (!file_) Fail("cannot open for writing");
}

void TumWriter::Write(double stamp_s, const Pose2& T_world_robot) {
  if (!file_) throw Error(path_ + ": write after Close()");
  const double half = 0.5 * T_world_robot.theta();
  errno = 0;
  if (std::fprintf(file_.get(), "%.6f %.9f %.9f 0 0 0 %.12f %.12f\n", stamp_s, T_world_robot.x(),
                   T_world_robot.y(), std::sin(half), std::cos(half)) < 0) {
    Fail("cannot write");
  }
  ++poses_written_;
}

void TumWriter::Close() {
  if (!file_) return;
  errno = 0;
  const bool flushed = std::fflush(file_.get()) == 0 && std::ferror(file_.get()) == 0;
  const bool closed = std::fclose(file_.release()) == 0;
  if (!flushed || !closed) Fail("cannot write");
}

void TumWriter::Fail(const char* what) const {
  const int err = errno;
  throw Error(path_ + ": " + what + (err != 0 ? std::string(": ") + std::strerror(err) : ""));
}

void WriteTum(const std::string& path, const Trajectory& trajectory) {
  TumWriter writer(path);
  for (const StampedPose2& pose : trajectory) writer.Write(pose);
  writer.Close();
}

bool ParseTumLine(std::string_view text, const std::string& file, long line,
                  StampedPose2& pose) {
  static const char* const kFields[] = {"stamp", "x", "y", "z", "qx", "qy", "qz", "qw"};
  constexpr std::size_t kCount = sizeof kFields / sizeof kFields[0];
  double v[kCount];
  if (!detail::ParseFields(text, kFields, kCount, "stamp x y z qx qy qz qw", file, line, v)) {
    return false;
  }
  detail::CheckLimit(v[0], limits::kMaxStampS, "stamp", "limits::kMaxStampS", file, line);
  detail::CheckLimit(v[1], limits::kMaxCoordinateM, "x", "limits::kMaxCoordinateM", file, line);
  detail::CheckLimit(v[2], limits::kMaxCoordinateM, "y", "limits::kMaxCoordinateM", file, line);
  // Scaled by the largest component first, so that squaring neither overflows nor underflows.
  const double scale =
      std::max({std::fabs(v[4]), std::fabs(v[5]), std::fabs(v[6]), std::fabs(v[7])});
  if (!(scale > 0.0)) throw ParseError(file, line, "quaternion (qx qy qz qw): zero norm");
  const double qx = v[4] / scale, qy = v[5] / scale, qz = v[6] / scale, qw = v[7] / scale;
  const double norm2 = qx * qx + qy * qy + qz * qz + qw * qw;  // in [1, 4]
  // Yaw of the normalised quaternion (the z-y-x Euler angle about z).
  const double yaw = std::atan2(2.0 * (qw * qz + qx * qy), norm2 - 2.0 * (qy * qy + qz * qz));
  pose.stamp_s = v[0];
  pose.T_world_robot = Pose2(v[1], v[2], yaw);
  return true;
}

Trajectory ReadTum(std::istream& in, const std::string& name, SkippedLines* skipped) {
  Trajectory trajectory;
  StampedPose2 pose;
  detail::ForEachLine(in, name, skipped, [&](std::string_view text, long line) {
    if (ParseTumLine(text, name, line, pose)) trajectory.push_back(pose);
  });
  return trajectory;
}

Trajectory ReadTum(const std::string& path, SkippedLines* skipped) {
  std::ifstream in = detail::OpenText(path);
  return ReadTum(in, path, skipped);
}

}  // namespace navmap::eval
