// Conversion-degree colour map shared by the renderer and the figures: ColorBrewer RdYlBu (11 classes),
// reversed, so that alpha = 0 is dark blue and alpha = 1 is dark red (paper Figure 2: "blue - low
// conversion degrees; red - high conversion degrees"). Linear interpolation between the 11 stops.
#pragma once

#include <array>
#include <cstdint>

namespace millviz {

struct Rgb8 {
  std::uint8_t r, g, b;
};

// The 11 stops, from alpha = 0 to alpha = 1 (ColorBrewer RdYlBu, Brewer 2002, reversed).
const std::array<Rgb8, 11>& conversion_colour_stops();

// Colour of conversion degree a (clamped to [0, 1]); components in [0, 1].
std::array<float, 3> conversion_colour(double a);

}  // namespace millviz
