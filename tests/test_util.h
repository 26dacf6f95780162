// Helpers shared by the tests: scenes built from text on top of the embedded base scene.
#pragma once
#include <string>

#include "scene.h"

namespace millviz::test {

// A scene inheriting the embedded base, with `overrides` (TOML) applied.
inline Scene scene_from(const std::string& overrides, const std::string& name = "test.toml") {
  return parse_scene({name, "base = \"base\"\n" + overrides});
}

// The vial at rest (no swing): the vial frame is inertial.
inline const char* kVialAtRest = "[kinematics]\ntheta0_deg = 0.0\nalpha0_deg = 0.0\n";

}  // namespace millviz::test
