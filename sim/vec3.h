// A plain 3-vector of doubles (a position [m] or a velocity [m/s] in the vial frame).
#pragma once

namespace millviz {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

}  // namespace millviz
