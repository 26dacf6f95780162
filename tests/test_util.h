// Helpers shared by the tests: scenes built from text on top of the embedded base scene.
#pragma once
#include <cstdio>
#include <string>

#include "scene.h"

namespace millviz::test {

// A scene inheriting the embedded base, with `overrides` (TOML) applied.
inline Scene scene_from(const std::string& overrides, const std::string& name = "test.toml") {
  return parse_scene({name, "base = \"base\"\n" + overrides});
}

// A measurement the docs quote (docs/accuracy.md "Unit-test measurements"): one line
// "measured: <what> = <value>" that scripts/docs_measurements.py copies from `ctest -L unit -V` into the
// page, so that the page's numbers are the suite's, not typed in.
inline void report_measurement(const std::string& what, const std::string& value) {
  std::printf("measured: %s = %s\n", what.c_str(), value.c_str());
}
inline std::string g3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

// The vial at rest (no swing): the vial frame is inertial.
inline const char* kVialAtRest = "[kinematics]\ntheta0_deg = 0.0\nalpha0_deg = 0.0\n";

}  // namespace millviz::test
