// Verlet-list skin test (docs/model.md, neighbour search): a pair missing from a list built with cutoff
// c + skin can have come within c only if the two bodies together moved more than the skin since the
// build, and the two largest displacements bound that sum for every pair. The monitor keeps those two
// (as squared displacements [m^2]); blocks of bodies keep one each and merge them in a fixed order.
#pragma once

#include <algorithm>
#include <cmath>

namespace millviz {

struct SkinMonitor {
  double largest_m2 = 0;  // [m^2] largest squared displacement since the build
  double second_m2 = 0;   // [m^2] second largest (a tie counts twice)

  // Without a branch (selects): the same two values as "if d > largest: second = largest, largest = d;
  // else if d > second: second = d" for every finite d (a NaN makes the engine stop first).
  void add(double displacement2_m2) {
    const double d = displacement2_m2;
    second_m2 = std::max(second_m2, std::min(largest_m2, d));
    largest_m2 = std::max(largest_m2, d);
  }
  void merge(const SkinMonitor& o) {
    add(o.largest_m2);
    add(o.second_m2);
  }
  // True when the list must be rebuilt: sqrt(d1) + sqrt(d2) > skin [m].
  bool exceeded(double skin_m) const { return std::sqrt(largest_m2) + std::sqrt(second_m2) > skin_m; }
};

}  // namespace millviz
