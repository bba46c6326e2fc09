/// @file
/// Tests of trajectory evaluation: TUM trajectories (round trip, errors that name the line and
/// the field), the relations metric on synthetic trajectories with known errors, and on the
/// mit-csail log of ../shared/data (skipped when that folder is absent), whose raw odometry must
/// score the published 1.68 +- 5.29 m.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/eval/relations.hpp"
#include "navmap/eval/trajectory.hpp"
#include "navmap/geometry/angles.hpp"
#include "navmap/limits.hpp"
#include "navmap/io/log_reader.hpp"

namespace navmap::eval {
namespace {

namespace fs = std::filesystem;

/// A fresh path in the test's temporary directory.
std::string TempPath(const std::string& name) {
  return (fs::path(testing::TempDir()) / ("eval_test_" + std::to_string(getpid()) + "_" + name))
      .string();
}

/// Removes this process's temporary files when the tests end.
class TempFiles : public ::testing::Environment {
 public:
  void TearDown() override {
    const std::string prefix = "eval_test_" + std::to_string(getpid()) + "_";
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(testing::TempDir(), ec)) {
      if (entry.path().filename().string().rfind(prefix, 0) == 0) fs::remove_all(entry.path(), ec);
    }
  }
};
[[maybe_unused]] ::testing::Environment* const kTempFiles =
    ::testing::AddGlobalTestEnvironment(new TempFiles);

std::string WriteText(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path) << text;
  return path;
}

/// A path in ../shared/data, or "" when it is absent.
std::string SharedFile(const std::string& relative) {
  const std::string path = std::string(NAVMAP_SHARED_DATA_DIR) + "/" + relative;
  return fs::is_regular_file(path) ? path : std::string();
}

/// A random walk of `n` poses, 0.2 s apart from `t0_s`, headings covering (-pi, pi].
Trajectory RandomTrajectory(std::mt19937& rng, int n, double t0_s) {
  std::uniform_real_distribution<double> step(-0.5, 0.5), turn(-0.6, 0.6);
  Trajectory trajectory;
  Pose2 T_world_robot(1.0, -2.0, 3.1);
  for (int i = 0; i < n; ++i) {
    trajectory.push_back({t0_s + 0.2 * i, T_world_robot});
    T_world_robot = T_world_robot * Pose2(step(rng) + 0.3, step(rng), turn(rng));
  }
  return trajectory;
}

/// True relations between random pairs of poses of `truth` (1 to 20 poses apart).
std::vector<Relation> RelationsOf(const Trajectory& truth, std::mt19937& rng, int count) {
  const int n = static_cast<int>(truth.size());
  std::uniform_int_distribution<int> first(0, n - 21), gap(1, 20);
  std::vector<Relation> relations;
  for (int k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(first(rng));
    const std::size_t j = i + static_cast<std::size_t>(gap(rng));
    relations.push_back({truth[i].stamp_s, truth[j].stamp_s,
                         truth[i].T_world_robot.Between(truth[j].T_world_robot)});
  }
  return relations;
}

std::string Describe(const RelationsResult& r) { return ToJson(r); }

// ---------------------------------------------------------------------------------------------
// TUM trajectories

TEST(Tum, RoundTripKeepsMicrosecondStampsAndPoses) {
  const unsigned seed = 20240611;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  Trajectory trajectory = RandomTrajectory(rng, 200, 1134864629.895182);
  trajectory[3].T_world_robot = Pose2(0.0, 0.0, kPi);  // the wrap-around edge
  trajectory[4].T_world_robot = Pose2(1e-8, -1e-8, -kPi + 1e-9);
  trajectory[5].stamp_s = 1134864630.000001;  // one microsecond past a second
  const std::string path = TempPath("round_trip.tum");
  {
    TumWriter writer(path);
    for (const StampedPose2& pose : trajectory) writer.Write(pose);
    writer.Close();
    EXPECT_EQ(writer.poses_written(), 200);
  }
  const Trajectory read = ReadTum(path);
  ASSERT_EQ(read.size(), trajectory.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    SCOPED_TRACE("pose " + std::to_string(i));
    EXPECT_NEAR(read[i].stamp_s, trajectory[i].stamp_s, 1e-6);
    EXPECT_NEAR(read[i].T_world_robot.x(), trajectory[i].T_world_robot.x(), 1e-9);
    EXPECT_NEAR(read[i].T_world_robot.y(), trajectory[i].T_world_robot.y(), 1e-9);
    EXPECT_NEAR(WrapAngle(read[i].T_world_robot.theta() - trajectory[i].T_world_robot.theta()), 0.0,
                1e-9);
  }
  EXPECT_EQ(read[5].stamp_s, 1134864630.000001);
}

TEST(Tum, StreamingWriterEqualsBatchWriter) {
  std::mt19937 rng(7);
  const Trajectory trajectory = RandomTrajectory(rng, 30, 0.0);
  const std::string batch = TempPath("batch.tum"), streamed = TempPath("streamed.tum");
  WriteTum(batch, trajectory);
  TumWriter writer(streamed);
  for (const StampedPose2& pose : trajectory) writer.Write(pose.stamp_s, pose.T_world_robot);
  writer.Close();
  std::ifstream a(batch), b(streamed);
  const std::string text_a((std::istreambuf_iterator<char>(a)), {});
  const std::string text_b((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(text_a, text_b);
  EXPECT_EQ(text_a.substr(0, text_a.find('\n')),
            "0.000000 1.000000000 -2.000000000 0 0 0 0.999783764189 0.020794827803");
}

TEST(Tum, WriterErrorsNameThePath) {
  const std::string missing_dir = TempPath("no_such_dir") + "/out.tum";
  try {
    TumWriter writer(missing_dir);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              missing_dir + ": cannot open for writing: No such file or directory");
  }
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  TumWriter full("/dev/full");
  full.Write(1.0, Pose2());
  try {
    full.Close();
    FAIL() << "no exception writing to /dev/full";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "/dev/full: cannot write: No space left on device");
  }
  EXPECT_THROW(full.Write(2.0, Pose2()), Error);
}

TEST(Tum, ReaderSkipsCommentsAndBlankLines) {
  const std::string path = WriteText("comments.tum",
                                     "# stamp x y z qx qy qz qw\n"
                                     "\n"
                                     "1.5 1 2 0 0 0 0 1   # trailing comment\n"
                                     "   \t\n"
                                     "2.5 3 4 0.7 0 0 1 0\n");
  const Trajectory read = ReadTum(path);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].stamp_s, 1.5);
  EXPECT_EQ(read[0].T_world_robot.x(), 1.0);
  EXPECT_EQ(read[0].T_world_robot.theta(), 0.0);
  EXPECT_NEAR(read[1].T_world_robot.theta(), kPi, 1e-12);  // qz = 1: a half turn; z ignored
}

TEST(Tum, ReaderTakesTheYawOfAnyQuaternion) {
  // Not normalised: 2 * (0, 0, sin 15deg, cos 15deg) is a 30 deg yaw.
  const double s = 2.0 * std::sin(15.0 * kDeg), c = 2.0 * std::cos(15.0 * kDeg);
  const std::string path =
      WriteText("yaw.tum", "0 0 0 0 0 0 " + std::to_string(s) + " " + std::to_string(c) + "\n" +
                               "1 0 0 0 0 0 -0.5 0.8660254037844386\n");
  const Trajectory read = ReadTum(path);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_NEAR(read[0].T_world_robot.theta(), 30.0 * kDeg, 1e-6);
  EXPECT_NEAR(read[1].T_world_robot.theta(), -60.0 * kDeg, 1e-12);
}

struct BadLine {
  const char* name;
  const char* line;
  const char* what;
};

void PrintTo(const BadLine& bad, std::ostream* out) { *out << "'" << bad.line << "'"; }

class TumBadLine : public testing::TestWithParam<BadLine> {};

TEST_P(TumBadLine, ThrowsParseErrorNamingLineAndField) {
  const std::string path =
      WriteText("bad.tum", std::string("# header\n1 0 0 0 0 0 0 1\n") + GetParam().line + "\n");
  try {
    (void)ReadTum(path);
    FAIL() << "no exception for '" << GetParam().line << "'";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(std::string(e.what()), path + ":3: " + GetParam().what);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Lines, TumBadLine,
    testing::Values(
        BadLine{"SevenFields", "2 0 0 0 0 0 1",
                "expected 8 fields (stamp x y z qx qy qz qw), found 7"},
        BadLine{"NineFields", "2 0 0 0 0 0 0 1 9",
                "expected 8 fields (stamp x y z qx qy qz qw), found 9"},
        BadLine{"NotANumber", "2 0 0 0 0 0 abc 1", "field 'qz': not a number: 'abc'"},
        BadLine{"TwoPoints", "2.0.0 0 0 0 0 0 0 1", "field 'stamp': not a number: '2.0.0'"},
        BadLine{"NaN", "2 nan 0 0 0 0 0 1", "field 'x': not finite: 'nan'"},
        BadLine{"Overflow", "2 0 1e999 0 0 0 0 1", "field 'y': out of range: '1e999'"},
        BadLine{"TwoSigns", "2 0 0 0 0 0 0 ++1", "field 'qw': not a number: '++1'"},
        BadLine{"ZeroQuaternion", "2 0 0 0 0 0 0 0", "quaternion (qx qy qz qw): zero norm"}),
    [](const testing::TestParamInfo<BadLine>& param_info) {
      return std::string(param_info.param.name);
    });

TEST(Tum, LenientReadSkipsBadAndOverlongLinesAndKeepsEveryGoodOne) {
  const std::string overlong(limits::kMaxLineBytes + 10, '1');
  const std::string path = WriteText(
      "lenient.tum", "1 0 0 0 0 0 0 1\n2 nan 0 0 0 0 0 1\n" + overlong + "\n3 1 2 0 0 0 0 1\n");
  SkippedLines skipped;
  const Trajectory read = ReadTum(path, &skipped);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[1].stamp_s, 3.0);
  EXPECT_EQ(read[1].T_world_robot.y(), 2.0);
  EXPECT_EQ(skipped.count, 2);
  ASSERT_EQ(skipped.first.size(), 2u);
  EXPECT_EQ(skipped.first[0].line(), 2);
  EXPECT_EQ(skipped.first[1].line(), 3);
  EXPECT_NE(std::string(skipped.first[1].what()).find("limits::kMaxLineBytes"), std::string::npos);
  // The strict read stops at the first bad line.
  try {
    (void)ReadTum(path);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 2);
  }
}

TEST(Tum, LenientReadKeepsTheFirstBadLinesAndCountsAll) {
  std::string text;
  for (int i = 0; i < 1000; ++i) text += std::to_string(i) + " 0 0 0 0 0 0 x\n";
  const std::string path = WriteText("all_bad.tum", text + "1000 0 0 0 0 0 0 1\n");
  SkippedLines skipped;
  EXPECT_EQ(ReadTum(path, &skipped).size(), 1u);
  EXPECT_EQ(skipped.count, 1000);
  EXPECT_EQ(skipped.first.size(), SkippedLines::kKept);
}

TEST(Tum, ReaderErrorsForUnreadableFiles) {
  const std::string missing = TempPath("missing.tum");
  try {
    (void)ReadTum(missing);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(std::string(e.what()), missing + ": cannot open: No such file or directory");
  }
  const std::string dir = testing::TempDir();
  try {
    (void)ReadTum(dir);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()), dir + ": is a directory");
  }
}

// ---------------------------------------------------------------------------------------------
// Relations files

TEST(RelationsFile, ReadsTheEightFields) {
  const std::string path = WriteText("read.relations",
                                     "# t1 t2 x y z roll pitch yaw\n"
                                     "1134864645.90321 1134864646.32420 0.31293 0.02935 0.00000  "
                                     "0.00000 0.00000 0.24198\n\n"
                                     "1 2 -1 0 0 0 0 -3\n");
  const std::vector<Relation> relations = ReadRelations(path);
  ASSERT_EQ(relations.size(), 2u);
  EXPECT_EQ(relations[0].t1_s, 1134864645.90321);
  EXPECT_EQ(relations[0].t2_s, 1134864646.32420);
  EXPECT_EQ(relations[0].T_1_2.x(), 0.31293);
  EXPECT_EQ(relations[0].T_1_2.y(), 0.02935);
  EXPECT_NEAR(relations[0].T_1_2.theta(), 0.24198, 1e-15);  // WrapAngle may move an ulp
  EXPECT_NEAR(relations[1].T_1_2.theta(), -3.0, 1e-15);
  EXPECT_EQ(relations[0].line, 2);
  EXPECT_EQ(relations[1].line, 4);
}

TEST(RelationsFile, ErrorsNameLineAndField) {
  const std::string path = WriteText("bad.relations", "1 2 0 0 0 0 0 0\n1 2 0 0 0 0 0 x\n");
  try {
    (void)ReadRelations(path);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(std::string(e.what()), path + ":2: field 'yaw': not a number: 'x'");
  }
  const std::string short_line = WriteText("short.relations", "1 2 0 0 0 0\n");
  try {
    (void)ReadRelations(short_line);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              short_line + ":1: expected 8 fields (t1 t2 x y z roll pitch yaw), found 6");
  }
  EXPECT_THROW((void)ReadRelations(TempPath("missing.relations")), ParseError);
}

TEST(RelationsFile, LenientReadSkipsAndCountsBadLinesAndKeepsTheRest) {
  const std::string path = WriteText(
      "mixed.relations", "1 2 0 0 0 0 0 0\n1 2 0 0 0 0 0 x\n\n3 4 1 0 0 0 0 0.5\n1 2 3\n");
  SkippedLines skipped;
  const std::vector<Relation> relations = ReadRelations(path, &skipped);
  ASSERT_EQ(relations.size(), 2u);
  EXPECT_EQ(relations[1].line, 4);
  EXPECT_DOUBLE_EQ(relations[1].T_1_2.theta(), 0.5);
  EXPECT_EQ(skipped.count, 2);
  ASSERT_EQ(skipped.first.size(), 2u);
  EXPECT_EQ(std::string(skipped.first[0].what()), path + ":2: field 'yaw': not a number: 'x'");
  EXPECT_EQ(skipped.first[1].line(), 5);
}

// ---------------------------------------------------------------------------------------------
// The metric on synthetic trajectories

TEST(Relations, ExactTrajectoryHasZeroError) {
  const unsigned seed = 11;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const Trajectory truth = RandomTrajectory(rng, 300, 1000.0);
  const std::vector<Relation> relations = RelationsOf(truth, rng, 500);
  const RelationsResult r = EvaluateRelations(truth, relations);
  EXPECT_EQ(r.used, 500) << Describe(r);
  EXPECT_EQ(r.skipped, 0);
  EXPECT_TRUE(r.ok());
  EXPECT_LT(r.translational_m.max, 1e-12) << Describe(r);
  EXPECT_LT(r.rotational_deg.max, 1e-10) << Describe(r);
  EXPECT_EQ(r.max_matched_dt_s, 0.0);
}

TEST(Relations, InvariantUnderARigidMotionOfTheTrajectory) {
  const unsigned seed = 12;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const Trajectory truth = RandomTrajectory(rng, 300, 0.0);
  const std::vector<Relation> relations = RelationsOf(truth, rng, 300);
  Trajectory moved = truth;
  const Pose2 T_other_world(-50.0, 20.0, 2.5);
  for (StampedPose2& pose : moved) pose.T_world_robot = T_other_world * pose.T_world_robot;
  const RelationsResult r = EvaluateRelations(moved, relations);
  EXPECT_EQ(r.used, 300);
  EXPECT_LT(r.translational_m.max, 1e-9) << Describe(r);
  EXPECT_LT(r.rotational_deg.max, 1e-9) << Describe(r);
}

// Every estimated heading off by b (positions exact): the estimated motion is (R(-b) d, dtheta)
// for the true (d, dtheta), so E = (R(-dtheta) (I - R(-b)) d, 0): |t(E)| = 2 |sin(b/2)| |d| and
// no rotational error.
TEST(Relations, ConstantHeadingBiasGivesThePredictedErrors) {
  const unsigned seed = 13;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const Trajectory truth = RandomTrajectory(rng, 300, 0.0);
  const std::vector<Relation> relations = RelationsOf(truth, rng, 400);
  for (const double bias_rad : {2.0 * kDeg, -7.0 * kDeg, 0.5}) {
    SCOPED_TRACE("bias " + std::to_string(bias_rad));
    Trajectory biased = truth;
    for (StampedPose2& pose : biased) {
      const Pose2& T = pose.T_world_robot;
      pose.T_world_robot = Pose2(T.x(), T.y(), T.theta() + bias_rad);
    }
    const RelationsResult r = EvaluateRelations(biased, relations);
    ASSERT_EQ(r.used, 400) << Describe(r);
    double sum = 0.0, max = 0.0;
    for (const RelationError& e : r.errors) {
      const double predicted = 2.0 * std::abs(std::sin(0.5 * bias_rad)) *
                               relations[e.relation].T_1_2.translation().norm();
      ASSERT_NEAR(e.translational_m, predicted, 1e-9) << "relation " << e.relation;
      ASSERT_NEAR(e.rotational_rad, 0.0, 1e-9) << "relation " << e.relation;
      sum += predicted;
      max = std::max(max, predicted);
    }
    EXPECT_NEAR(r.translational_m.mean, sum / 400.0, 1e-9);
    EXPECT_NEAR(r.translational_m.max, max, 1e-9);
    EXPECT_LT(r.rotational_deg.max, 1e-7);
  }
}

// A heading drift of w rad/s (positions exact): theta(E) = -w (t2 - t1) and
// |t(E)| = 2 |sin(w t1 / 2)| |d|.
TEST(Relations, HeadingDriftGivesThePredictedErrors) {
  const unsigned seed = 14;
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const Trajectory truth = RandomTrajectory(rng, 300, 0.0);
  const std::vector<Relation> relations = RelationsOf(truth, rng, 400);
  const double w = 0.3 * kDeg;  // per second; 60 s of log: at most 18 deg
  Trajectory drifting = truth;
  for (StampedPose2& pose : drifting) {
    const Pose2& T = pose.T_world_robot;
    pose.T_world_robot = Pose2(T.x(), T.y(), T.theta() + w * pose.stamp_s);
  }
  const RelationsResult r = EvaluateRelations(drifting, relations);
  ASSERT_EQ(r.used, 400) << Describe(r);
  double rot_sum_deg = 0.0;
  for (const RelationError& e : r.errors) {
    const Relation& rel = relations[e.relation];
    ASSERT_NEAR(e.rotational_rad, w * (rel.t2_s - rel.t1_s), 1e-9) << "relation " << e.relation;
    ASSERT_NEAR(e.translational_m,
                2.0 * std::abs(std::sin(0.5 * w * rel.t1_s)) * rel.T_1_2.translation().norm(), 1e-9)
        << "relation " << e.relation;
    rot_sum_deg += w * (rel.t2_s - rel.t1_s) / kDeg;
  }
  EXPECT_NEAR(r.rotational_deg.mean, rot_sum_deg / 400.0, 1e-7);
}

// Relations whose true motion differs from the trajectory's by known errors E_k: the statistics
// are mean, population standard deviation and maximum of |t(E_k)| and |theta(E_k)|.
TEST(Relations, StatisticsOfKnownErrors) {
  const Trajectory trajectory = {{0.0, Pose2(0, 0, 0)},
                                 {1.0, Pose2(1, 0, 0.5)},
                                 {2.0, Pose2(2, 1, 1.0)},
                                 {3.0, Pose2(2, 3, 2.0)},
                                 {4.0, Pose2(0, 3, -3.0)}};
  const double lengths_m[] = {1.0, 2.0, 3.0, 4.0};
  const double angles_deg[] = {10.0, -20.0, 10.0, -20.0};
  std::vector<Relation> relations;
  for (int k = 0; k < 4; ++k) {
    const Pose2 E(lengths_m[k] * std::cos(k), lengths_m[k] * std::sin(k), angles_deg[k] * kDeg);
    const Pose2 T_est = trajectory[static_cast<std::size_t>(k)].T_world_robot.Between(
        trajectory[static_cast<std::size_t>(k) + 1].T_world_robot);
    relations.push_back({static_cast<double>(k), k + 1.0, T_est * E});  // so that E = T_est^-1 T
  }
  const RelationsResult r = EvaluateRelations(trajectory, relations);
  ASSERT_EQ(r.used, 4);
  EXPECT_NEAR(r.translational_m.mean, 2.5, 1e-12);
  EXPECT_NEAR(r.translational_m.std, std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(r.translational_m.max, 4.0, 1e-12);
  EXPECT_NEAR(r.rotational_deg.mean, 15.0, 1e-10);
  EXPECT_NEAR(r.rotational_deg.std, 5.0, 1e-10);
  EXPECT_NEAR(r.rotational_deg.max, 20.0, 1e-10);
  EXPECT_EQ(r.errors[1].pose1, 1u);
  EXPECT_EQ(r.errors[1].pose2, 2u);
}

TEST(Relations, UnmatchedStampsAreCountedAsSkipped) {
  // Poses at 0, 0.2, ..., 2.0 s (given out of order: the metric sorts them).
  Trajectory trajectory;
  for (int i = 10; i >= 0; --i) trajectory.push_back({0.2 * i, Pose2(0.2 * i, 0, 0)});
  const std::vector<Relation> relations = {
      {0.2, 0.4, Pose2(0.2, 0, 0)},      // exact
      {0.205, 0.395, Pose2(0.2, 0, 0)},  // 5 ms off: used
      {0.22, 0.4, Pose2(0.2, 0, 0)},     // t1 20 ms off: skipped
      {0.2, 0.38, Pose2(0.2, 0, 0)},     // t2 20 ms off: skipped
      {1.8, 2.5, Pose2(0.7, 0, 0)},      // t2 after the end: skipped
      {-1.0, 0.0, Pose2(1.0, 0, 0)},     // t1 before the start: skipped
  };
  const RelationsResult r = EvaluateRelations(trajectory, relations);
  EXPECT_EQ(r.used, 2) << Describe(r);
  EXPECT_EQ(r.skipped, 4) << Describe(r);
  ASSERT_EQ(r.skipped_relations.size(), 4u);
  EXPECT_EQ(r.skipped_relations[0].relation, 2u);
  EXPECT_NEAR(r.skipped_relations[0].dt1_s, 0.02, 1e-9);
  EXPECT_NEAR(r.skipped_relations[0].dt2_s, 0.0, 1e-12);
  EXPECT_EQ(r.skipped_relations[1].relation, 3u);
  EXPECT_NEAR(r.skipped_relations[1].dt2_s, 0.02, 1e-9);
  EXPECT_NEAR(r.skipped_relations[2].dt2_s, 0.5, 1e-9);
  EXPECT_NEAR(r.skipped_relations[3].dt1_s, 1.0, 1e-9);
  EXPECT_NEAR(r.max_matched_dt_s, 0.005, 1e-9);
  EXPECT_EQ(r.errors[1].pose1, 9u);  // the pose at 0.2 s, the 10th given

  // A wider tolerance matches the 20 ms ones to their nearest poses.
  RelationsParams wide;
  wide.max_dt_s = 0.05;
  EXPECT_EQ(EvaluateRelations(trajectory, relations, wide).used, 4);

  // An empty trajectory matches nothing.
  const RelationsResult none = EvaluateRelations({}, relations);
  EXPECT_FALSE(none.ok());
  EXPECT_EQ(none.skipped, 6);
  EXPECT_TRUE(std::isinf(none.skipped_relations[0].dt1_s));
  EXPECT_NE(ToJson(none).find("{\"relation\": 0, \"dt1_s\": null, \"dt2_s\": null}"),
            std::string::npos)
      << ToJson(none);
}

TEST(Relations, ParamsValidationNamesTheField) {
  for (const double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()}) {
    RelationsParams params;
    params.max_dt_s = bad;
    try {
      (void)EvaluateRelations({}, {}, params);
      FAIL() << bad;
    } catch (const InvalidArgument& e) {
      ASSERT_EQ(e.violations().size(), 1u);
      EXPECT_EQ(e.violations()[0].field, "RelationsParams.max_dt_s");
      EXPECT_EQ(e.violations()[0].rule, std::isinf(bad) ? "must be finite and > 0" : "must be > 0");
    }
  }
  EXPECT_TRUE(RelationsParams{}.Validate().empty());
}

TEST(Relations, JsonSummary) {
  const Trajectory trajectory = {{0.0, Pose2(0, 0, 0)}, {1.0, Pose2(1, 0, 0)}};
  const RelationsResult r =
      EvaluateRelations(trajectory, {{0.0, 1.0, Pose2(1.5, 0, 0)}, {0.0, 7.0, Pose2()}});
  EXPECT_EQ(ToJson(r),
            "{\"used\": 1, \"skipped\": 1, \"max_dt_s\": 0.01, \"max_matched_dt_s\": 0, "
            "\"translational_m\": {\"mean\": 0.5, \"std\": 0, \"max\": 0.5}, "
            "\"rotational_deg\": {\"mean\": 0, \"std\": 0, \"max\": 0}, "
            "\"skipped_relations\": [{\"relation\": 1, \"dt1_s\": 0, \"dt2_s\": 6}]}");
}

// ---------------------------------------------------------------------------------------------
// mit-csail (../shared/data)

/// The raw odometry of a log: the FLASER odom fields of every scan.
Trajectory OdometryTrajectory(const std::string& log) {
  const auto reader = io::OpenLog(log);
  Trajectory trajectory;
  Scan scan;
  while (reader->Next(scan)) {
    if (scan.T_odom_robot) trajectory.push_back({scan.stamp_s, *scan.T_odom_robot});
  }
  return trajectory;
}

// Kümmerle et al. 2009, table for mit-csail: odometry alone 1.68 +- 5.29 m (max 22.97),
// 5.1 +- 8.2 deg. The mean of |t(E)| reproduces it; the mean of |t(E)|^2 (eq. 2) would be ~31.
TEST(MitCsail, RawOdometryScoresThePublishedFigure) {
  const std::string log = SharedFile("mit-csail/mit-csail.clf");
  const std::string relations_path = SharedFile("mit-csail/mit-csail.relations");
  if (log.empty() || relations_path.empty()) GTEST_SKIP() << "absent: " << NAVMAP_SHARED_DATA_DIR;
  const Trajectory odometry = OdometryTrajectory(log);
  ASSERT_EQ(odometry.size(), 1988u);
  const std::vector<Relation> relations = ReadRelations(relations_path);
  ASSERT_EQ(relations.size(), 1172u);

  const RelationsResult r = EvaluateRelations(odometry, relations);
  std::printf(
      "mit-csail raw odometry: %.3f +- %.3f m (max %.2f), %.2f +- %.2f deg (max %.1f), "
      "%ld used, %ld skipped, stamps within %.1e s (published: 1.68 +- 5.29 m, max 22.97; "
      "5.1 +- 8.2 deg)\n",
      r.translational_m.mean, r.translational_m.std, r.translational_m.max, r.rotational_deg.mean,
      r.rotational_deg.std, r.rotational_deg.max, r.used, r.skipped, r.max_matched_dt_s);
  EXPECT_EQ(r.used, 1172) << Describe(r);
  EXPECT_EQ(r.skipped, 0);
  EXPECT_LT(r.max_matched_dt_s, 1e-5);  // "agree within microseconds"
  // Within the rounding of the published figures.
  EXPECT_NEAR(r.translational_m.mean, 1.68, 0.005);
  EXPECT_NEAR(r.translational_m.std, 5.29, 0.005);
  EXPECT_NEAR(r.translational_m.max, 22.97, 0.005);
  EXPECT_NEAR(r.rotational_deg.mean, 5.1, 0.05);
  EXPECT_NEAR(r.rotational_deg.std, 8.2, 0.05);
  double squared_sum = 0.0;
  for (const RelationError& e : r.errors) squared_sum += e.translational_m * e.translational_m;
  EXPECT_GT(squared_sum / static_cast<double>(r.used), 20.0);  // not the published metric

  // Through a TUM file, as navmap_eval sees it: the same figures.
  const std::string tum = TempPath("mit_odometry.tum");
  WriteTum(tum, odometry);
  const RelationsResult from_file = EvaluateRelations(ReadTum(tum), relations);
  EXPECT_EQ(from_file.used, 1172);
  EXPECT_NEAR(from_file.translational_m.mean, r.translational_m.mean, 1e-6);
  EXPECT_NEAR(from_file.rotational_deg.mean, r.rotational_deg.mean, 1e-6);
}

TEST(MitCsail, RelationsBeyondATruncatedTrajectoryAreSkipped) {
  const std::string log = SharedFile("mit-csail/mit-csail.clf");
  const std::string relations_path = SharedFile("mit-csail/mit-csail.relations");
  if (log.empty() || relations_path.empty()) GTEST_SKIP() << "absent: " << NAVMAP_SHARED_DATA_DIR;
  Trajectory odometry = OdometryTrajectory(log);
  odometry.resize(odometry.size() / 2);
  const std::vector<Relation> relations = ReadRelations(relations_path);
  const double last_s = odometry.back().stamp_s;
  long beyond = 0;
  for (const Relation& rel : relations)
    beyond += (rel.t1_s > last_s + 0.01 || rel.t2_s > last_s + 0.01);
  ASSERT_GT(beyond, 100);
  const RelationsResult r = EvaluateRelations(odometry, relations);
  EXPECT_EQ(r.skipped, beyond);
  EXPECT_EQ(r.used + r.skipped, 1172);
}

}  // namespace
}  // namespace navmap::eval
