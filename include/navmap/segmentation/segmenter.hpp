#pragma once
/// @file
/// One front end for the three segmenters, chosen at run time (for tools and configs).

#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/segmentation/iepf.hpp"
#include "navmap/segmentation/lt.hpp"
#include "navmap/segmentation/sef.hpp"

namespace navmap {

enum class Algorithm { kSef, kLt, kIepf };

inline const char* ToString(Algorithm a) {
  switch (a) {
    case Algorithm::kSef: return "sef";
    case Algorithm::kLt: return "lt";
    case Algorithm::kIepf: return "iepf";
  }
  return "?";
}

/// "sef", "lt" or "iepf"; nothing otherwise.
inline std::optional<Algorithm> ParseAlgorithm(const std::string& name) {
  if (name == "sef") return Algorithm::kSef;
  if (name == "lt") return Algorithm::kLt;
  if (name == "iepf") return Algorithm::kIepf;
  return std::nullopt;
}

struct SegmenterParams {
  Algorithm algorithm = Algorithm::kIepf;  ///< the best maps in the paper
  SefParams sef;
  LtParams lt;
  IepfParams iepf;

  /// The main threshold of the chosen algorithm [m]: SEF's range jump, LT's and IEPF's
  /// point-to-line distance (and IEPF's merge distance), at range 0.
  [[nodiscard]] double main_threshold_m() const {
    switch (algorithm) {
      case Algorithm::kSef: return sef.jump.base_m;
      case Algorithm::kLt: return lt.distance.base_m;
      case Algorithm::kIepf: return iepf.distance.base_m;
    }
    return 0.0;
  }
  /// The chosen algorithm's breakpoint bound.
  [[nodiscard]] const BreakpointParams& breakpoint() const {
    switch (algorithm) {
      case Algorithm::kSef: return sef.breakpoint;
      case Algorithm::kLt: return lt.breakpoint;
      case Algorithm::kIepf: break;
    }
    return iepf.breakpoint;
  }
  /// Sets the main threshold to exactly `t` at range 0 (the range growth stays): the noise
  /// floor is switched off, so T is what the caller asked for, as in the paper's tables.
  void set_main_threshold_m(double t) {
    switch (algorithm) {
      case Algorithm::kSef:
        sef.jump.base_m = t;
        sef.jump.noise_sigmas = 0.0;
        break;
      case Algorithm::kLt:
        lt.distance.base_m = t;
        lt.distance.noise_sigmas = 0.0;
        break;
      case Algorithm::kIepf:
        iepf.distance.base_m = iepf.merge_distance.base_m = t;
        iepf.distance.noise_sigmas = iepf.merge_distance.noise_sigmas = 0.0;
        break;
    }
  }

  /// Every broken rule of the chosen algorithm's parameters (the other two are not used).
  [[nodiscard]] std::vector<Violation> Validate() const {
    switch (algorithm) {
      case Algorithm::kSef: return sef.Validate();
      case Algorithm::kLt: return lt.Validate();
      case Algorithm::kIepf: return iepf.Validate();
    }
    return {};
  }
};

template <>
struct params::Table<SegmenterParams> {
  static constexpr const char* kName = "SegmenterParams";
  static constexpr auto kFields = std::make_tuple(
      params::Choice("algorithm", &SegmenterParams::algorithm, &ToString, &ParseAlgorithm,
                     "sef, lt or iepf", "the segmenter"),
      params::Nested("sef", &SegmenterParams::sef, "Successive Edge Following"),
      params::Nested("lt", &SegmenterParams::lt, "Line Tracking"),
      params::Nested("iepf", &SegmenterParams::iepf, "Iterative End Point Fit"));
};

/// Holds the chosen segmenter; the three phases are exposed for timing (the paper's table).
class Segmenter {
 public:
  explicit Segmenter(const SegmenterParams& params = {}) : algorithm_(params.algorithm), impl_(Make(params)) {}

  [[nodiscard]] Algorithm algorithm() const { return algorithm_; }

  [[nodiscard]] SegmentationResult Run(const Scan& scan) {
    SegmentationResult out;
    Run(scan, out);
    return out;
  }
  /// A scan that is not Consistent() is segmented as its Sanitize()d copy; one whose valid
  /// beams' angles do not increase throws InvalidArgument (the rule of ConsistentScan).
  void Run(const Scan& scan, SegmentationResult& out) {
    Scan copy;
    long sanitized = 0;
    const Scan& safe = ConsistentScan(scan, copy, sanitized);
    std::visit([&](auto& s) { s.Run(safe, out); }, impl_);
  }
  const ScanPoints& Preprocess(const Scan& scan) {
    return std::visit([&](auto& s) -> const ScanPoints& { return s.Preprocess(scan); }, impl_);
  }
  void FindRanges(const ScanPoints& pts, std::vector<BeamRange>& ranges) {
    std::visit([&](auto& s) { s.FindRanges(pts, ranges); }, impl_);
  }
  void Refit(const ScanPoints& pts, const std::vector<BeamRange>& ranges, SegmentationResult& out) {
    std::visit([&](auto& s) { s.Refit(pts, ranges, out); }, impl_);
  }

 private:
  using Impl = std::variant<SefSegmenter, LtSegmenter, IepfSegmenter>;
  static Impl Make(const SegmenterParams& p) {
    switch (p.algorithm) {
      case Algorithm::kSef: return SefSegmenter(p.sef);
      case Algorithm::kLt: return LtSegmenter(p.lt);
      case Algorithm::kIepf: break;
    }
    return IepfSegmenter(p.iepf);
  }

  Algorithm algorithm_;
  Impl impl_;
};

}  // namespace navmap
