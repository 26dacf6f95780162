// Drawing of recorded frames (README "Video and stills"): the conversion degree of each particle at the
// frame's time from the ignition times (Eq. 2), the renderer, PNG stills and the MP4.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "observers.h"
#include "reaction.h"
#include "scene.h"

namespace millviz {

struct DrawTimes {
  double render_ms_per_frame = 0, png_ms_per_frame = 0, encode_ms_per_frame = 0;
  long frames = 0;
};

// `reaction`: gives alpha at each frame's time (nullptr: no reaction, alpha = 0 everywhere).
// Writes `path` (MP4) atomically; progress on stderr when `progress`.
DrawTimes write_video(const Scene& s, const std::vector<FrameRecord>& frames, const ReactionResult* reaction,
                      const std::filesystem::path& path, bool progress);
// One PNG per frame, named still_t<time>.png in `dir`; returns the file names.
std::vector<std::string> write_stills(const Scene& s, const std::vector<FrameRecord>& frames,
                                      const ReactionResult* reaction, const std::filesystem::path& dir,
                                      DrawTimes* times = nullptr);

}  // namespace millviz
