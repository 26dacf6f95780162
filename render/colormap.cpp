#include "colormap.h"

#include <algorithm>
#include <cmath>

namespace millviz {

const std::array<Rgb8, 11>& conversion_colour_stops() {
  static const std::array<Rgb8, 11> stops = {{{49, 54, 149},
                                              {69, 117, 180},
                                              {116, 173, 209},
                                              {171, 217, 233},
                                              {224, 243, 248},
                                              {255, 255, 191},
                                              {254, 224, 144},
                                              {253, 174, 97},
                                              {244, 109, 67},
                                              {215, 48, 39},
                                              {165, 0, 38}}};
  return stops;
}

std::array<float, 3> conversion_colour(double a) {
  const auto& s = conversion_colour_stops();
  const double u = std::clamp(std::isfinite(a) ? a : 0.0, 0.0, 1.0) * (s.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(u), s.size() - 2);
  const double f = u - static_cast<double>(i);
  auto mix = [&](std::uint8_t p, std::uint8_t q) { return static_cast<float>(((1 - f) * p + f * q) / 255.0); };
  return {mix(s[i].r, s[i + 1].r), mix(s[i].g, s[i + 1].g), mix(s[i].b, s[i + 1].b)};
}

}  // namespace millviz
