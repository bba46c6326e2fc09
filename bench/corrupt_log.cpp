// corrupt_log: a CARMEN log whose FLASER poses are a reference (e.g. SLAM-corrected) -> the same
// log with corrupted odometry, the relations of the reference and the reference itself, for
// bench/real_logs (issue 9). See navmap/eval/odometry_noise.hpp and reference_relations.hpp.
//
//   corrupt_log LOG OUT [--seed N] [--max-revisits N]
//
// writes OUT.log (every FLASER line with the corrupted odometry in its pose and odometry fields,
// ODOM lines and unreadable FLASER lines dropped, everything else as
// it was), OUT.local.relations (consecutive scans),
// OUT.all.relations (the same plus the revisits), OUT.reference.tum and OUT.odometry.tum. When
// the log's FLASER stamps do not increase, scan k is stamped k * 1 s everywhere.

#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "common/cli.hpp"
#include "common/tool_main.hpp"
#include "navmap/error.hpp"
#include "navmap/eval/odometry_noise.hpp"
#include "navmap/eval/reference_relations.hpp"
#include "navmap/eval/trajectory.hpp"

namespace {

constexpr int kExitOk = 0;

struct Options {
  std::string log, out;
  navmap::eval::OdometryNoiseParams noise;
  navmap::eval::ReferenceRelationsParams relations;
};

void Usage(FILE* f) {
  std::fprintf(f,
               "usage: corrupt_log LOG OUT [--seed N] [--max-revisits N]\n"
               "LOG is a CARMEN log (plain or gzip) whose FLASER poses are a reference. Writes\n"
               "OUT.log (corrupted odometry), OUT.local.relations, OUT.all.relations,\n"
               "OUT.reference.tum and OUT.odometry.tum.\n"
               "  --seed          seed of the odometry noise and the revisit choice (default 1)\n"
               "  --max-revisits  revisit relations kept at most (default 300)\n"
               "Exit codes: 0 ok, 1 runtime error, 2 usage, 3 bad input.\n");
}

Options ParseArgs(int argc, char** argv) {
  Options o;
  std::vector<std::string> positional;
  navmap_apps::ArgParser args("corrupt_log", Usage, argc, argv);
  while (args.Next()) {
    const std::string& a = args.arg();
    if (a == "--seed") {
      o.noise.seed = o.relations.seed = static_cast<std::uint64_t>(args.Number());
    } else if (a == "--max-revisits") {
      o.relations.max_revisits = static_cast<long>(args.Number());
    } else if (args.IsFlag()) {
      args.Fail("unknown option " + a);
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2) args.Fail("expected LOG and OUT");
  o.log = positional[0];
  o.out = positional[1];
  return o;
}

/// Every line of a plain or gzip file (zlib reads both), without the '\n'.
std::vector<std::string> ReadLines(const std::string& path) {
  gzFile in = gzopen(path.c_str(), "rb");
  if (in == nullptr) throw navmap::ParseError(path, 0, "cannot open");
  std::vector<std::string> lines(1);
  char buffer[65536];
  while (gzgets(in, buffer, sizeof buffer) != nullptr) {
    lines.back() += buffer;
    if (!lines.back().empty() && lines.back().back() == '\n') {
      lines.back().pop_back();
      lines.emplace_back();
    }
  }
  int code = Z_OK;
  const std::string error = gzerror(in, &code);
  gzclose(in);
  if (code != Z_OK && code != Z_STREAM_END) throw navmap::ParseError(path, 0, error);
  if (lines.back().empty()) lines.pop_back();
  return lines;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> tokens;
  std::size_t i = 0;
  while ((i = line.find_first_not_of(" \t\r", i)) != std::string::npos) {
    const std::size_t end = line.find_first_of(" \t\r", i);
    tokens.push_back(line.substr(i, end - i));
    i = end;
  }
  return tokens;
}

/// A FLASER line: `FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc host logger`.
struct Flaser {
  std::vector<std::string> tokens;
  std::size_t n = 0;  ///< readings; the pose is tokens[n + 2 .. n + 4], the stamp tokens[n + 8]
};

bool ParseFlaser(const std::string& line, Flaser& f) {
  f.tokens = Split(line);
  if (f.tokens.size() < 2 || f.tokens[0] != "FLASER") return false;
  char* end = nullptr;
  const long n = std::strtol(f.tokens[1].c_str(), &end, 10);
  if (*end != '\0' || n < 0 || f.tokens.size() < static_cast<std::size_t>(n) + 11) return false;
  f.n = static_cast<std::size_t>(n);
  for (std::size_t k = f.n + 2; k <= f.n + 8; ++k) {
    const double v = std::strtod(f.tokens[k].c_str(), &end);
    if (*end != '\0' || !std::isfinite(v)) return false;
  }
  return true;
}

navmap::eval::StampedPose2 PoseOf(const Flaser& f) {
  const auto field = [&](std::size_t k) { return std::strtod(f.tokens[f.n + k].c_str(), nullptr); };
  return {field(8), navmap::Pose2(field(2), field(3), field(4))};
}

std::string Fixed(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6f", value);
  return text;
}

/// The line with `pose` in both pose fields and its stamp in both stamp fields.
std::string Rewritten(Flaser f, const navmap::eval::StampedPose2& pose) {
  const navmap::Pose2& T_world_robot = pose.T_world_robot;
  const double values[] = {T_world_robot.x(), T_world_robot.y(), T_world_robot.theta()};
  for (std::size_t k = 0; k < 3; ++k) {
    f.tokens[f.n + 2 + k] = f.tokens[f.n + 5 + k] = Fixed(values[k]);
  }
  f.tokens[f.n + 8] = f.tokens[f.n + 10] = Fixed(pose.stamp_s);
  std::string line = f.tokens[0];
  for (std::size_t k = 1; k < f.tokens.size(); ++k) line += " " + f.tokens[k];
  return line;
}

struct Log {
  std::vector<std::string> lines;
  std::vector<long> scan_of_line;  ///< the scan index of a FLASER line, -1 for any other
  navmap::eval::Trajectory reference;
  long bad_flaser = 0;
};

Log ReadLog(const std::string& path) {
  Log log;
  log.lines = ReadLines(path);
  Flaser f;
  for (const std::string& line : log.lines) {
    const bool flaser = line.compare(0, 6, "FLASER") == 0;
    if (flaser && ParseFlaser(line, f)) {
      log.scan_of_line.push_back(static_cast<long>(log.reference.size()));
      log.reference.push_back(PoseOf(f));
    } else {
      log.bad_flaser += flaser ? 1 : 0;
      log.scan_of_line.push_back(-1);
    }
  }
  if (log.reference.size() < 2) throw navmap::ParseError(path, 0, "fewer than 2 FLASER scans");
  return log;
}

/// Writes OUT.log: FLASER lines with `odometry`, ODOM and unreadable FLASER lines dropped;
/// returns the ODOM count.
long WriteLog(const Log& log, const navmap::eval::Trajectory& odometry, const std::string& path) {
  std::ofstream out(path);
  long odom = 0;
  Flaser f;
  for (std::size_t i = 0; i < log.lines.size(); ++i) {
    const long scan = log.scan_of_line[i];
    if (scan >= 0 && ParseFlaser(log.lines[i], f)) {
      out << Rewritten(f, odometry[static_cast<std::size_t>(scan)]) << '\n';
    } else if (log.lines[i].compare(0, 5, "ODOM ") == 0) {
      ++odom;
    } else if (log.lines[i].compare(0, 6, "FLASER") == 0) {
      continue;  // unreadable: counted in ReadLog
    } else {
      out << log.lines[i] << '\n';
    }
  }
  out.close();
  if (!out) throw navmap::Error(path + ": cannot write");
  return odom;
}

int Run(const Options& o) {
  Log log = ReadLog(o.log);
  const bool restamped = !navmap::eval::HasIncreasingStamps(log.reference);
  if (restamped) log.reference = navmap::eval::WithEvenStamps(std::move(log.reference), 1.0);
  const navmap::eval::Trajectory odometry = navmap::eval::CorruptOdometry(log.reference, o.noise);
  const auto relations = navmap::eval::MakeReferenceRelations(log.reference, o.relations);
  const long odom = WriteLog(log, odometry, o.out + ".log");
  navmap::eval::WriteTum(o.out + ".reference.tum", log.reference);
  navmap::eval::WriteTum(o.out + ".odometry.tum", odometry);
  const std::string from = "from the FLASER poses of " + o.log;
  navmap::eval::WriteRelations(o.out + ".local.relations", relations.local,
                               {"local relations (consecutive scans) " + from});
  std::vector<navmap::eval::Relation> all = relations.local;
  all.insert(all.end(), relations.revisits.begin(), relations.revisits.end());
  char rule[96];
  std::snprintf(rule, sizeof rule, "pairs more than %g s apart within %g m",
                o.relations.revisit_min_dt_s, o.relations.revisit_max_distance_m);
  const std::string split = "the first " + std::to_string(relations.local.size()) +
                            " are local, then " + std::to_string(relations.revisits.size()) +
                            " revisits (of " + std::to_string(relations.revisit_candidates) +
                            " " + rule + ")";
  navmap::eval::WriteRelations(o.out + ".all.relations", all, {"all relations " + from, split});
  std::printf("scans: %zu, stamps: %s\n", log.reference.size(),
              restamped ? "not increasing: replaced by k * 1 s" : "the log's");
  std::printf("relations: %zu local, %zu revisits (of %ld candidates)\n", relations.local.size(),
              relations.revisits.size(), relations.revisit_candidates);
  std::printf("skipped: %ld unreadable FLASER line(s) dropped, %ld ODOM line(s) dropped\n",
              log.bad_flaser, odom);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return navmap_apps::Main("corrupt_log", argc, argv,
                           [](int n, char** args) { return Run(ParseArgs(n, args)); });
}
