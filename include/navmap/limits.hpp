#pragma once
/// @file
/// The sane limits of every input navmap reads, in one place, each derived from the physics of 2D
/// laser scanners and mobile robots (not from any one log). Readers and parsers count a record that
/// exceeds one as corrupt, with the limit's name as its reason; configuration values beyond one are
/// refused. docs/robustness.md lists them with their derivation.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "navmap/geometry/angles.hpp"

namespace navmap::limits {

/// Beams in one scan. The densest 2D scanners sold: Pepperl+Fuchs R2000 (0.014 deg over 360 deg,
/// 25,200 beams), SICK microScan3 (0.1 deg over 275 deg, 2,750). 2^16 leaves a factor of 2.6.
inline constexpr std::size_t kMaxBeamsPerScan = 65536;

/// Smallest angular step between beams [rad]: 0.001 deg, 14x finer than the R2000's 0.014 deg.
inline constexpr double kMinAngularStepRad = 0.001 * kPi / 180.0;

/// Largest field of view [rad]: one full turn, plus a margin for scanners that repeat the first
/// beam at the end (e.g. 361 beams at 1 deg).
inline constexpr double kMaxFieldOfViewRad = 2.0 * kPi + 0.1;

/// Largest range a 2D scanner reports [m]. The longest-reaching 2D scanners (SICK LD-LRS 250 m,
/// LMS5xx 80 m, Hokuyo UXM 120 m) stay below a quarter of it; no-return codes (81.91, 50, 32.767,
/// 65.535) stay far below.
inline constexpr double kMaxRangeM = 1000.0;

/// Largest |x| or |y| of a pose or map coordinate [m]: 10,000 km covers UTM northings (< 1e7 m)
/// and any map a robot drives, while keeping products of coordinates far from overflow.
inline constexpr double kMaxCoordinateM = 1e7;

/// Largest |heading| of a pose [rad]: an unwrapped odometry heading of 1.6 million turns. Pose2
/// wraps any finite heading exactly, so this only refuses values no odometer counts up to.
inline constexpr double kMaxHeadingRad = 1e7;

/// Largest |stamp| [s]: year 2286 in Unix time; relative stamps are far below.
inline constexpr double kMaxStampS = 1e10;

/// Longest line of a text log or a config file [bytes]: a CARMEN line of kMaxBeamsPerScan ranges
/// written with 12 characters each (e.g. "1000.000000 ") is 786,432 bytes, plus the header fields.
inline constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;

/// Largest CoLa A/B or LMS2xx telegram [bytes]: kMaxBeamsPerScan beams with DIST and RSSI channels
/// written in CoLa A hex (up to 9 characters a value) is 1,179,648 bytes, plus headers.
inline constexpr std::size_t kMaxTelegramBytes = std::size_t{2} << 20;

/// Largest serialised MRPT object in a rawlog [bytes]: one CObservation2DRangeScan of
/// kMaxBeamsPerScan beams (float range + uint8 valid + int32 intensity each) is 589,824 bytes;
/// a CSensoryFrame of several observations, or an odometry action, stays well below 16 MiB.
inline constexpr std::size_t kMaxRawlogObjectBytes = std::size_t{16} << 20;

/// JSON nesting depth, keys in one object, elements in one array of a map file.
inline constexpr int kMaxJsonDepth = 32;
inline constexpr std::size_t kMaxJsonObjectKeys = 4096;
inline constexpr std::size_t kMaxJsonArrayElements = std::size_t{1} << 24;

/// Smallest cell of any grid navmap keeps (visibility, evidence, point hashing) [m]: 1 cm, the
/// range noise of a good scanner. Memory then stays bounded by the area mapped.
inline constexpr double kMinCellSizeM = 0.01;

/// Smallest cell of the map's spatial index of segments and visibility polygons [m]. Each
/// polygon is entered in every cell it covers, so the index grows with area / cell^2; cells
/// below the shortest segment kept (10 cm) speed nothing up. At 10 cm a 50 m^2 polygon takes
/// 5,000 cells (~0.4 MB); at 1 cm it would take 100 times more.
inline constexpr double kMinIndexCellM = 0.1;

/// Largest cell count of one grid: 2^28 cells (256 M), e.g. a 1.6 km x 1.6 km area at 10 cm.
inline constexpr std::size_t kMaxGridCells = std::size_t{1} << 28;

/// True when v is finite and |v| <= bound.
[[nodiscard]] inline bool Within(double v, double bound) {
  return std::isfinite(v) && std::fabs(v) <= bound;
}

}  // namespace navmap::limits
