// Mathematical and physical constants used across millviz (one definition each).
#pragma once
#include <limits>
#include <numbers>

namespace millviz {
inline constexpr double kPi = std::numbers::pi;  // [-]
inline constexpr double kStandardGravity_m_s2 = 9.80665;  // [m/s^2] standard gravity (CGPM 1901)
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();  // "no value" in statistics and tables
}  // namespace millviz
