#pragma once
/// @file
/// Planar trajectories in the TUM format, one pose a line: `stamp x y z qx qy qz qw`
/// (seconds, metres, unit quaternion). navmap writes z = 0 and a rotation about z only, and the
/// stamp with 6 decimals, which keeps the microseconds of CARMEN ipc timestamps (~1.1e9 s).
/// Reading projects any pose onto the plane: z is ignored and the heading is the yaw of the
/// (normalised) quaternion. '#' starts a comment; blank lines are skipped. Values are held to
/// navmap/limits.hpp: stamps within kMaxStampS, x and y within kMaxCoordinateM, lines of at most
/// kMaxLineBytes; the quaternion is normalised after scaling by its largest component, so any
/// finite non-zero one is read exactly (e.g. components of 1e200), and a zero one is refused.

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <istream>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/geometry/pose2.hpp"
#include "navmap/limits.hpp"

namespace navmap::eval {

/// A pose of the robot in the world frame at a time.
struct StampedPose2 {
  double stamp_s = 0.0;  ///< seconds, as in the log the trajectory comes from
  Pose2 T_world_robot;
};

using Trajectory = std::vector<StampedPose2>;

/// The bad lines a lenient read skipped: how many, and the first kKept of them, each as the
/// ParseError (file:line: field and rule) a strict read would have stopped at.
struct SkippedLines {
  static constexpr std::size_t kKept = 100;
  long count = 0;
  std::vector<ParseError> first;

  void Add(const ParseError& e) {
    ++count;
    if (first.size() < kKept) first.push_back(e);
  }
};

namespace detail {
struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
}  // namespace detail

/// Writes a TUM trajectory one pose at a time. Every failure throws navmap::Error with the path
/// and the system's reason; since output is buffered, a full disk may only show in Close().
class TumWriter {
 public:
  /// Creates (truncates) `path`. Throws Error if it cannot be opened for writing.
  explicit TumWriter(std::string path);

  /// Appends one pose. Throws Error if the write fails or after Close().
  void Write(double stamp_s, const Pose2& T_world_robot);
  void Write(const StampedPose2& pose) { Write(pose.stamp_s, pose.T_world_robot); }

  /// Flushes and closes the file. Throws Error if the buffered data cannot be written.
  /// Calling it again does nothing; the destructor closes without throwing.
  void Close();

  [[nodiscard]] long poses_written() const { return poses_written_; }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  [[noreturn]] void Fail(const char* what) const;

  std::string path_;
  std::unique_ptr<std::FILE, detail::FileCloser> file_;
  long poses_written_ = 0;
};

/// Writes a whole trajectory to `path`. Throws Error if it cannot be written.
void WriteTum(const std::string& path, const Trajectory& trajectory);

/// Parses one TUM line into `pose`; returns false for a blank or comment-only line.
/// Throws ParseError(file, line, what), `what` naming the field and the rule it breaks.
bool ParseTumLine(std::string_view text, const std::string& file, long line,
                  StampedPose2& pose);

/// Reads a TUM trajectory from `in`, poses in order; `name` stands for the file in messages.
/// With `skipped` null, throws ParseError(name, line, ...) at the first bad line; otherwise bad
/// lines are counted in `skipped` and every good line is kept.
Trajectory ReadTum(std::istream& in, const std::string& name,
                   SkippedLines* skipped = nullptr);

/// Reads a TUM trajectory, poses in file order. Throws ParseError(path, 0, ...) if the file cannot
/// be opened; bad lines as ReadTum(std::istream&, ...) says.
Trajectory ReadTum(const std::string& path, SkippedLines* skipped = nullptr);

}  // namespace navmap::eval
