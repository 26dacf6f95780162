// libFuzzer harness: the trajectory loader (cache files and checkpoints). The input is the payload; the
// harness adds the magic and a matching SHA-256, so the fuzzer reaches every field check past the
// checksum. Anything but a CorruptFileError is a bug. docs/testing.md, label fuzz.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "hash.h"
#include "scene.h"
#include "serial.h"
#include "trajectory.h"

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path f =
      std::filesystem::temp_directory_path() / ("millviz_fuzz_" + std::to_string(getpid()) + ".traj");
  const std::string payload(reinterpret_cast<const char*>(data), size);
  std::ofstream(f, std::ios::binary) << std::string(millviz::kTrajectoryMagic, 8) << payload << millviz::sha256_hex(payload);
  try {
    (void)millviz::Trajectory::load(f, millviz::fuzz::trajectory_scene(), 1);
  } catch (const millviz::CorruptFileError&) {
  }
  return 0;
}
