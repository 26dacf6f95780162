// Mathematical and physical constants used across millviz (one definition each).
#pragma once
#include <numbers>

namespace millviz {
inline constexpr double kPi = std::numbers::pi;  // [-]
inline constexpr double kStandardGravity_m_s2 = 9.80665;  // [m/s^2] standard gravity (CGPM 1901)
}  // namespace millviz
