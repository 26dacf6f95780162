// libFuzzer harness: the scene loader (TOML, inheritance from the embedded scenes, every validation).
// Anything but a SceneError naming the file is a bug: a crash, a leak, undefined behaviour or another
// exception. docs/testing.md, label fuzz.
#include <cstddef>
#include <cstdint>
#include <string>

#include "scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)millviz::parse_scene({"fuzz.toml", std::string(reinterpret_cast<const char*>(data), size)});
  } catch (const millviz::SceneError&) {
  }
  return 0;
}
