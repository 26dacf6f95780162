// Johnson-Mehl-Avrami kinetics of one particle (paper Eq. 2), free of any engine type so that figures,
// tests and the replay can evaluate it on its own.
#pragma once

#include <cmath>

namespace millviz {

// Eq. (2): alpha = 1 - exp(-k tau^n), tau = t - t_ig [s], k [1/s], n [-] (alpha = 0 before ignition).
inline double jmak_alpha(double k_per_s, double n, double tau_s) {
  return tau_s > 0.0 ? 1.0 - std::exp(-k_per_s * std::pow(tau_s, n)) : 0.0;
}
// Inverse of Eq. (2): the time after ignition [s] at which alpha reaches a, tau(a) = (-ln(1 - a) / k)^(1/n).
inline double jmak_time(double k_per_s, double n, double a) {
  return a <= 0.0 ? 0.0 : std::pow(-std::log1p(-a) / k_per_s, 1.0 / n);
}

}  // namespace millviz
