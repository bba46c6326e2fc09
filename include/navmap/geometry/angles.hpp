#pragma once
/// @file
/// The angle constants: pi and one degree in radians, one definition for the whole library.

namespace navmap {

/// Pi, the double nearest to it (the value of M_PI, which <cmath> does not promise).
inline constexpr double kPi = 3.14159265358979323846;

/// One degree [rad]. `x * kDeg` converts degrees; note that `x * kDeg` and `x * kPi / 180` may
/// differ in the last bit.
inline constexpr double kDeg = kPi / 180.0;

}  // namespace navmap
