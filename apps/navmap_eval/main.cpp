// navmap_eval: evaluates a TUM trajectory against a relations file (Kümmerle et al. 2009).
// See README.md next to this file.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/json.hpp"
#include "common/tool_main.hpp"
#include "navmap/error.hpp"
#include "navmap/eval/relations.hpp"
#include "navmap/eval/trajectory.hpp"

namespace {

using navmap_apps::kExitNoMatch;
using navmap_apps::kExitOk;

/// Skipped relations listed one by one before the rest are only counted.
constexpr std::size_t kMaxListedSkips = 10;

struct Options : navmap_apps::CommonFlags {
  std::string trajectory, relations, json;
  navmap::eval::RelationsParams params;
};

void Usage(FILE* f) {
  std::fprintf(f,
               "usage: navmap_eval TRAJ RELATIONS [--json out.json] [--max-dt S] [--strict]\n"
               "TRAJ is a TUM trajectory (stamp x y z qx qy qz qw); RELATIONS a relations file\n"
               "(t1 t2 x y z roll pitch yaw, Kuemmerle et al. 2009).\n"
               "  --json     also write the result as one JSON object\n"
               "  --max-dt   largest stamp difference to match a relation time to a pose [s]\n"
               "             (default 0.01)\n"
               "  --strict   stop at the first bad line (exit 3) instead of skipping and\n"
               "             counting it\n"
               "Exit codes: 0 ok, 1 runtime error, 2 usage, 3 bad input, 5 no relation matched.\n");
}

Options ParseArgs(int argc, char** argv) {
  Options o;
  std::vector<std::string> positional;
  navmap_apps::ArgParser args("navmap_eval", Usage, argc, argv);
  while (args.Next()) {
    const std::string& a = args.arg();
    if (a == "--json") {
      o.json = args.Value();
    } else if (a == "--max-dt") {
      o.params.max_dt_s = args.Number();
    } else if (args.Common(o, navmap_apps::kStrictFlag)) {
    } else if (a.size() > 1 && a[0] == '-') {
      args.Fail("unknown option " + a);
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2) {
    args.Fail("expected TRAJ and RELATIONS, got " + std::to_string(positional.size()) +
              " arguments");
  }
  o.trajectory = positional[0];
  o.relations = positional[1];
  for (const navmap::Violation& v : o.params.Validate()) {
    args.Fail("--max-dt " + v.value + ": " + v.rule);
  }
  return o;
}

void WriteJson(const Options& o, std::size_t poses, const navmap::eval::SkippedLines& bad_poses,
               const navmap::eval::SkippedLines& bad_relations,
               const navmap::eval::RelationsResult& r) {
  std::ofstream out(o.json);
  if (!out) throw navmap::Error(o.json + ": cannot open for writing");
  // The library's object, with the inputs in front.
  out << "{\"trajectory\": " << navmap_apps::JsonString(o.trajectory)
      << ", \"relations\": " << navmap_apps::JsonString(o.relations) << ", \"poses\": " << poses
      << ", \"bad_lines\": {\"trajectory\": " << bad_poses.count
      << ", \"relations\": " << bad_relations.count << "}, " << navmap::eval::ToJson(r).substr(1)
      << "\n";
  out.close();
  if (!out) throw navmap::Error(o.json + ": cannot write");
}

void PrintSkipped(const std::string& relations_path,
                  const std::vector<navmap::eval::Relation>& relations,
                  const navmap::eval::RelationsResult& r) {
  if (r.skipped == 0) return;
  std::printf("skipped %ld relation(s): no trajectory pose within %g s of t1 or t2\n", r.skipped,
              r.max_dt_s);
  for (std::size_t i = 0; i < r.skipped_relations.size() && i < kMaxListedSkips; ++i) {
    const navmap::eval::SkippedRelation& s = r.skipped_relations[i];
    const navmap::eval::Relation& rel = relations[s.relation];
    std::printf("  %s:%ld: t1 %.6f (nearest pose %.3g s away), t2 %.6f (%.3g s away)\n",
                relations_path.c_str(), rel.line, rel.t1_s, s.dt1_s, rel.t2_s, s.dt2_s);
  }
  if (r.skipped_relations.size() > kMaxListedSkips) {
    std::printf("  ... and %zu more\n", r.skipped_relations.size() - kMaxListedSkips);
  }
}

/// Prints how many bad lines of `path` were skipped, and the first kMaxListedSkips of them.
void PrintSkippedLines(const std::string& path, const navmap::eval::SkippedLines& skipped) {
  if (skipped.count == 0) return;
  std::printf("skipped %ld bad line(s) of %s\n", skipped.count, path.c_str());
  for (std::size_t i = 0; i < skipped.first.size() && i < kMaxListedSkips; ++i) {
    std::printf("  %s\n", skipped.first[i].what());
  }
  if (skipped.count > static_cast<long>(kMaxListedSkips)) {
    std::printf("  ... and %ld more\n", skipped.count - static_cast<long>(kMaxListedSkips));
  }
}

/// A file of which no line could be read is bad input as a whole: its first bad line is thrown.
void ThrowIfNothingRead(std::size_t read, const navmap::eval::SkippedLines& skipped) {
  if (read == 0 && !skipped.first.empty()) throw skipped.first.front();
}

int Evaluate(const Options& o) {
  navmap::eval::SkippedLines bad_poses, bad_relations;
  auto* const poses_skip = o.strict ? nullptr : &bad_poses;
  auto* const relations_skip = o.strict ? nullptr : &bad_relations;
  const navmap::eval::Trajectory trajectory = navmap::eval::ReadTum(o.trajectory, poses_skip);
  ThrowIfNothingRead(trajectory.size(), bad_poses);
  const std::vector<navmap::eval::Relation> relations =
      navmap::eval::ReadRelations(o.relations, relations_skip);
  ThrowIfNothingRead(relations.size(), bad_relations);
  const navmap::eval::RelationsResult r =
      navmap::eval::EvaluateRelations(trajectory, relations, o.params);
  if (!o.json.empty()) WriteJson(o, trajectory.size(), bad_poses, bad_relations, r);
  const auto print_skips = [&] {
    PrintSkipped(o.relations, relations, r);
    PrintSkippedLines(o.trajectory, bad_poses);
    PrintSkippedLines(o.relations, bad_relations);
  };
  if (!r.ok()) {
    print_skips();
    std::fprintf(stderr,
                 "navmap_eval: error: %s: none of the %zu relations of %s matched a pose within "
                 "%g s (%zu poses)\n",
                 o.trajectory.c_str(), relations.size(), o.relations.c_str(), r.max_dt_s,
                 trajectory.size());
    return kExitNoMatch;
  }
  std::printf(
      "translational error: %.3f +- %.3f m (max %.3f), rotational error: %.2f +- %.2f deg "
      "(max %.2f), relations: %ld used, %ld skipped\n",
      r.translational_m.mean, r.translational_m.std, r.translational_m.max, r.rotational_deg.mean,
      r.rotational_deg.std, r.rotational_deg.max, r.used, r.skipped);
  print_skips();
  return kExitOk;
}

int Run(int argc, char** argv) { return Evaluate(ParseArgs(argc, argv)); }

}  // namespace

int main(int argc, char** argv) { return navmap_apps::Main("navmap_eval", argc, argv, Run); }
