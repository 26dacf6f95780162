// The initial state of a scene (docs/model.md, initial state): the ordered array of particles at rest,
// layers along x each filling a disc, and the ball. Cheap and include-light, so that tools (the figures)
// can recover the initial lattice without building a simulation.
#pragma once

#include <string>
#include <vector>

#include "scene.h"
#include "vec3.h"

namespace millviz {

struct InitialState {
  std::vector<double> x, y, z;     // [m] particle centres in the vial frame, indexed by particle id
  Vec3 ball;                       // [m] ball centre
  std::vector<std::string> notes;  // what the array touches or overlaps (goes to the manifest's notes)
};

// Throws SceneError when the disc holds no lattice point, the array does not fit the vial or the ball
// starts outside it.
InitialState initial_state(const Mechanics& scene);

}  // namespace millviz
