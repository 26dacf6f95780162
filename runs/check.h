// `millviz check` (per contact class the stability and accuracy figures of a scene at its time step) and
// `millviz list` (the embedded scenes).
#pragma once

#include <string>

namespace millviz {

// dt_override > 0: analyse this time step [s] instead of the scene's. Returns kRefused when a class that
// occurs is unstable with its scheme.
int check_command(const std::string& scene_arg, double dt_override);
int list_command();
// `millviz list --keys`: the scene schema (scenes/scene.h `scene_schema`); markdown: docs/scenes.md's text.
int list_keys_command(bool markdown);

}  // namespace millviz
