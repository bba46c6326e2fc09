// Precision, recall and F1 of the three segmenters (SEF, LT, IEPF) and of a textbook
// split-and-merge baseline against simulated ground truth, on every preset of
// test/support/accuracy.hpp (the Nguyen et al. 2005 metric: a detection is a true positive when
// its (alpha, rho) match a visible wall portion within 2 deg and 5 cm and overlap it). The
// scans state neither their range noise nor (outdoors, unless the preset says so) their no-echo
// code; the noise comes from navmap::RangeNoiseEstimator, as for a log.
//
// Two expectations (sim::Expectation): kFixed expects every portion with 8 valid beams and
// 0.3 m, also those whose own beams cannot give their line within the gates (at 5 cm noise even
// the oracle misses a quarter of them); kNoiseAware expects only the portions an ideal
// least-squares fit of their own valid beams meets with predicted errors within half the gates.
// SegmenterAccuracy.Table prints both tables, one line per preset and extractor (ctest -V shows
// it), with the metric's ceiling ("oracle": each wall portion fitted from exactly its own
// beams), the presets beyond the (test::GeneralisationPresets: no targets, how the
// segmenters generalise), and the noise estimates against the truth; the other tests are the
// targets of the accuracy issue, on the noise-aware expectation (under the fixed one the oracle
// itself stays below the 2 cm and 5 cm targets), each on the presets it names.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "navmap/geometry/angles.hpp"
#include "navmap/segmentation/segmenter.hpp"
#include "support/accuracy.hpp"
#include "support/textbook_split_merge.hpp"

namespace navmap {
namespace {

constexpr int kRandomWorlds = 10;   // + the three ready-made indoor worlds
constexpr int kOutdoorWorlds = 10;
constexpr int kPosesPerWorld = 10;
constexpr double kRadToDeg = 180.0 / kPi;

/// The extractors compared: navmap's three segmenters (default parameters), the textbook
/// baseline, and "oracle", the metric's ceiling (test::TruthPartitionSegments: it knows which
/// beams hit which wall; not an extractor).
const std::vector<std::string>& Extractors() {
  static const std::vector<std::string> names = {"sef", "lt", "iepf", "textbook", "oracle"};
  return names;
}

/// The worlds, built once and shared by the presets of a scene.
const std::vector<sim::World>& Worlds(test::Scene scene) {
  static const std::vector<sim::World> indoor = test::AccuracyWorlds(kRandomWorlds);
  static const std::vector<sim::World> outdoor = test::OutdoorWorlds(kOutdoorWorlds);
  return scene == test::Scene::kIndoor ? indoor : outdoor;
}

/// The scans of a preset, simulated once per test program.
const test::PresetScans& Scans(const std::string& preset) {
  static std::map<std::string, test::PresetScans> cache;
  auto it = cache.find(preset);
  if (it != cache.end()) return it->second;
  for (const test::AccuracyPreset& p : test::AllAccuracyPresets()) {
    if (p.name != preset) continue;
    return cache.emplace(preset, test::SimulatePreset(p, Worlds(p.scene), kPosesPerWorld))
        .first->second;
  }
  ADD_FAILURE() << "no preset " << preset;
  static const test::PresetScans empty;
  return empty;
}

/// The line matches of one extractor on one preset under one expectation, computed once per
/// test program.
const sim::LineMatchResult& Result(const std::string& preset, const std::string& extractor,
                                   sim::Expectation expectation) {
  static std::map<std::tuple<std::string, std::string, sim::Expectation>, sim::LineMatchResult>
      cache;
  const auto key = std::make_tuple(preset, extractor, expectation);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  sim::LineMatchParams match;
  match.expectation = expectation;
  sim::LineMatchResult r;
  if (extractor == "oracle") {
    r = test::EvaluateAccuracy(Scans(preset), test::TruthPartitionSegments, match);
  } else if (extractor == "textbook") {
    const test::TextbookSplitMerge baseline;
    r = test::EvaluateAccuracy(
        Scans(preset), [&](const sim::SimulatedScan& s) { return baseline.Run(s.scan); }, match);
  } else {
    SegmenterParams params;
    params.algorithm = *ParseAlgorithm(extractor);
    Segmenter segmenter(params);
    r = test::EvaluateAccuracy(
        Scans(preset),
        [&](const sim::SimulatedScan& s) { return segmenter.Run(s.scan).segments; }, match);
  }
  return cache.emplace(key, std::move(r)).first->second;
}

/// F1 under the noise-aware expectation, the one the targets are stated on.
double F1(const std::string& preset, const std::string& extractor) {
  return test::F1(Result(preset, extractor, sim::Expectation::kNoiseAware));
}

/// `v` with three decimals, for the failure messages.
std::string F3(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

std::string Describe(const test::AccuracyPreset& p) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s (%s, %d beams, sigma %.0f mm%s%s)", p.name.c_str(),
                p.sensor.name.c_str(), p.sensor.num_beams, 1000.0 * p.true_sigma_m(),
                p.has_dropouts() ? ", dropouts + mixed pixels" : "",
                p.sensor.no_echo == sim::NoEchoReading::kCode
                    ? (p.code_stated ? ", no-echo code known" : ", no-echo code unstated")
                    : "");
  return buf;
}

TEST(SegmenterAccuracy, Table) {
  for (const sim::Expectation expectation :
       {sim::Expectation::kFixed, sim::Expectation::kNoiseAware}) {
    std::printf("\nPrecision / recall / F1 against simulated truth (Nguyen et al. 2005: 2 deg, "
                "5 cm, overlap 1/2), expectation %s\n",
                expectation == sim::Expectation::kFixed
                    ? "FIXED (>= 8 valid beams, >= 0.3 m)"
                    : "NOISE-AWARE (and the ideal fit's predicted errors within half the gates; "
                      "the targets)");
    std::printf("%-22s %-8s %5s %5s %5s %6s %6s %6s %6s %8s %6s\n", "preset", "alg", "TP", "FP",
                "FN", "ignor", "prec", "recall", "F1", "ang[deg]", "rho[cm]");
    for (const test::AccuracyPreset& p : test::AccuracyPresets()) {
      for (const std::string& e : Extractors()) {
        const sim::LineMatchResult& r = Result(p.name, e, expectation);
        std::printf("%-22s %-8s %5ld %5ld %5ld %6ld %6.3f %6.3f %6.3f %8.3f %6.2f\n",
                    p.name.c_str(), e.c_str(), r.true_positives, r.false_positives,
                    r.false_negatives, r.ignored, r.precision(), r.recall(), test::F1(r),
                    r.mean_angle_error_rad() * kRadToDeg, 100.0 * r.mean_rho_error_m());
        EXPECT_GT(r.true_positives, 0) << p.name << " " << e;
      }
    }
  }
  std::printf("\nBeyond the presets (test::GeneralisationPresets, no targets), NOISE-AWARE\n");
  std::printf("%-26s %-8s %6s %6s %6s\n", "preset", "alg", "prec", "recall", "F1");
  for (const test::AccuracyPreset& p : test::GeneralisationPresets()) {
    for (const std::string& e : Extractors()) {
      const sim::LineMatchResult& r = Result(p.name, e, sim::Expectation::kNoiseAware);
      std::printf("%-26s %-8s %6.3f %6.3f %6.3f\n", p.name.c_str(), e.c_str(), r.precision(),
                  r.recall(), test::F1(r));
      EXPECT_GT(r.true_positives, 0) << p.name << " " << e;
    }
  }
  std::printf("\nRange noise as estimated over each preset's scans (RangeNoiseEstimator)\n");
  std::printf("%-26s %8s %9s %7s %19s %9s %12s  %s\n", "preset", "true[mm]", "estim[mm]", "ratio",
              "applied min-max[mm]", "no-sigma", "growth[mm/m]", "preset");
  for (const test::AccuracyPreset& p : test::AllAccuracyPresets()) {  // true: up to far_range_m
    const test::PresetScans& s = Scans(p.name);
    std::printf("%-26s %8.2f %9.2f %7.3f %9.2f - %7.2f %6d/%zu %12.3f  %s\n", p.name.c_str(),
                1000.0 * p.true_sigma_m(), 1000.0 * s.estimated_sigma_m,
                s.estimated_sigma_m / p.true_sigma_m(), 1000.0 * s.min_applied_sigma_m,
                1000.0 * s.max_applied_sigma_m, s.scans_without_sigma, s.scans.size(),
                1000.0 * s.estimated_per_m, Describe(p).c_str());
  }
}

TEST(SegmenterAccuracy, IepfF1AtLeast92PercentUpTo2cm) {
  for (const test::AccuracyPreset& p : test::AccuracyPresets()) {
    if (p.has_dropouts() || p.true_sigma_m() > 0.02 + 1e-12) continue;
    const double f1 = F1(p.name, "iepf");
    EXPECT_GE(f1, 0.92) << Describe(p) << ": IEPF F1 " << F3(f1) << ", short by " << F3(0.92 - f1);
  }
}

TEST(SegmenterAccuracy, IepfF1AtLeast80PercentAt5cm) {
  for (const test::AccuracyPreset& p : test::AccuracyPresets()) {
    if (p.has_dropouts() || p.true_sigma_m() <= 0.02 + 1e-12) continue;
    const double f1 = F1(p.name, "iepf");
    EXPECT_GE(f1, 0.80) << Describe(p) << ": IEPF F1 " << F3(f1) << ", short by " << F3(0.80 - f1);
  }
}

TEST(SegmenterAccuracy, IepfF1AtLeast85PercentWithDropoutsAndMixedPixels) {
  for (const test::AccuracyPreset& p : test::AccuracyPresets()) {
    if (!p.has_dropouts()) continue;
    const double f1 = F1(p.name, "iepf");
    EXPECT_GE(f1, 0.85) << Describe(p) << ": IEPF F1 " << F3(f1) << ", short by " << F3(0.85 - f1);
  }
}

TEST(SegmenterAccuracy, LtCloseToIepfOnEveryPreset) {
  // LT within 0.05 of IEPF. LT's point test is statistical like IEPF's split (noise_alpha) and
  // the boundary after a segment its test ended is resolved as IEPF resolves a split point;
  // without those two (noise_alpha 0 and no boundary step) the gaps were 0.04-0.10.
  constexpr double kTarget = 0.05;
  for (const test::AccuracyPreset& p : test::AccuracyPresets()) {
    const double lt = F1(p.name, "lt"), iepf = F1(p.name, "iepf");
    EXPECT_LE(std::abs(lt - iepf), kTarget)
        << Describe(p) << ": LT F1 " << F3(lt) << ", IEPF F1 " << F3(iepf);
  }
}

TEST(SegmenterAccuracy, IepfAtLeastTheTextbookBaselineOnEveryPreset) {
  for (const test::AccuracyPreset& p : test::AccuracyPresets()) {
    const double iepf = F1(p.name, "iepf"), textbook = F1(p.name, "textbook");
    EXPECT_GE(iepf, textbook) << Describe(p) << ": IEPF F1 " << F3(iepf) << ", textbook F1 "
                              << F3(textbook) << ", short by " << F3(textbook - iepf);
  }
}

TEST(SegmenterAccuracy, IepfBeatsTheSuccessiveSegmenters) {
  // The paper's finding, on exact ground truth: IEPF gives the best segmentation, then LT.
  for (const test::AccuracyPreset& p : test::AccuracyPresets()) {
    if (p.scene != test::Scene::kIndoor || p.has_dropouts()) continue;
    EXPECT_GT(F1(p.name, "iepf"), F1(p.name, "lt")) << Describe(p);
    EXPECT_GT(F1(p.name, "lt"), F1(p.name, "sef")) << Describe(p);
  }
}

// The range noise estimator on the indoor worlds, for a log that does not state it: within
// +-25 % of the truth from 0.5 to 5 cm, on a SICK-like and a Hokuyo-like scanner.
TEST(RangeNoiseEstimate, WithinQuarterOfTruth) {
  std::printf("\n%-12s %8s %9s %7s %9s\n", "sensor", "true[mm]", "estim[mm]", "ratio", "scans");
  for (const bool hokuyo : {false, true}) {
    for (const double sigma_m : {0.005, 0.01, 0.02, 0.05}) {
      test::AccuracyPreset p;
      p.name = hokuyo ? "hokuyo" : "sick";
      p.sensor = hokuyo ? test::HokuyoLike(sigma_m) : test::SickLike(sigma_m);
      const test::PresetScans s = test::SimulatePreset(p, Worlds(test::Scene::kIndoor), 3);
      const double ratio = s.estimated_sigma_m / sigma_m;
      std::printf("%-12s %8.2f %9.3f %7.3f %9zu\n", p.sensor.name.c_str(), 1000.0 * sigma_m,
                  1000.0 * s.estimated_sigma_m, ratio, s.scans.size());
      EXPECT_NEAR(ratio, 1.0, 0.25) << p.sensor.name << " sigma " << F3(1000.0 * sigma_m)
                                    << " mm: estimate " << F3(1000.0 * s.estimated_sigma_m)
                                    << " mm";
    }
  }
}

}  // namespace
}  // namespace navmap
