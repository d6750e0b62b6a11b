// Degrees where people read and write angles (parameters, reports), radians in the maths.
#pragma once

namespace ir_terrain::common {

inline constexpr double kPi = 3.14159265358979323846;
/// Radians per degree: `30 * kDeg` is 30 degrees in radians.
inline constexpr double kDeg = kPi / 180.0;

/// An angle in radians, in degrees.
constexpr double toDegrees(double radians) {
  return radians / kDeg;
}

}  // namespace ir_terrain::common
