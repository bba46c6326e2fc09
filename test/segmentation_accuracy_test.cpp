// Precision and recall of each segmenter against simulated ground truth, for both sensor
// presets (the Nguyen et al. 2005 metric: a detection is a true positive when its (alpha, rho)
// match a visible wall portion within 2 deg and 5 cm and overlap it). The bounds sit a few
// points under the figures measured with these seeds (docs/benchmarks.md); a regression in a
// segmenter shows up as a drop below them.

#include <gtest/gtest.h>

#include "support/accuracy.hpp"

namespace navmap {
namespace {

struct Expectation {
  Algorithm algorithm;
  bool hokuyo;
  double min_precision;
  double min_recall;
};

class SegmenterAccuracy : public ::testing::TestWithParam<Expectation> {};

TEST_P(SegmenterAccuracy, PrecisionAndRecallOnSimulatedWorlds) {
  const Expectation e = GetParam();
  SegmenterParams params;
  params.algorithm = e.algorithm;
  const sim::SimSensorParams sensor = e.hokuyo ? sim::HokuyoUtm30lx() : sim::SickPls();
  const sim::LineMatchResult r = test::EvaluateAccuracy(params, sensor, test::AccuracyCase{});
  std::printf("%s %s: TP %ld FP %ld FN %ld ignored %ld precision %.3f recall %.3f, mean errors "
              "%.3f deg %.2f cm\n",
              sensor.name.c_str(), ToString(e.algorithm), r.true_positives, r.false_positives,
              r.false_negatives, r.ignored, r.precision(), r.recall(),
              r.mean_angle_error_rad() * 180.0 / 3.14159265358979323846,
              100.0 * r.mean_rho_error_m());
  EXPECT_GE(r.precision(), e.min_precision);
  EXPECT_GE(r.recall(), e.min_recall);
  EXPECT_GT(r.true_positives, 200);
}

INSTANTIATE_TEST_SUITE_P(
    Presets, SegmenterAccuracy,
    ::testing::Values(Expectation{Algorithm::kSef, false, 0.32, 0.32},
                      Expectation{Algorithm::kLt, false, 0.45, 0.62},
                      Expectation{Algorithm::kIepf, false, 0.53, 0.67},
                      Expectation{Algorithm::kSef, true, 0.36, 0.29},
                      Expectation{Algorithm::kLt, true, 0.61, 0.80},
                      Expectation{Algorithm::kIepf, true, 0.70, 0.88}),
    [](const auto& param_info) {
      return std::string(ToString(param_info.param.algorithm)) +
             (param_info.param.hokuyo ? "_hokuyo" : "_sick_pls");
    });

TEST(SegmenterAccuracy, IepfBeatsTheSuccessiveSegmenters) {
  // The paper's finding, on exact ground truth: IEPF gives the best segmentation.
  for (bool hokuyo : {false, true}) {
    const sim::SimSensorParams sensor = hokuyo ? sim::HokuyoUtm30lx() : sim::SickPls();
    test::AccuracyCase c;
    c.random_worlds = 4;
    double f1[3];
    for (Algorithm a : {Algorithm::kSef, Algorithm::kLt, Algorithm::kIepf}) {
      SegmenterParams p;
      p.algorithm = a;
      const sim::LineMatchResult r = test::EvaluateAccuracy(p, sensor, c);
      f1[static_cast<int>(a)] = 2 * r.precision() * r.recall() / (r.precision() + r.recall());
    }
    EXPECT_GT(f1[2], f1[1]) << sensor.name;
    EXPECT_GT(f1[1], f1[0]) << sensor.name;
  }
}

}  // namespace
}  // namespace navmap
