// Drawing of recorded frames (docs/outputs.md "Video and stills"): the conversion degree of each particle at the
// frame's time from the ignition times (Eq. 2), the renderer, PNG stills and the MP4.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "observers.h"
#include "reaction.h"
#include "scene.h"

namespace millviz {

struct DrawTimes {
  std::string gl;  // "<back end>: GL_RENDERER, GL_VERSION" of the context that drew
  double render_ms_per_frame = 0, png_ms_per_frame = 0, encode_ms_per_frame = 0;
  long frames = 0;
};

class VideoWriter;

// Renders and encodes video frames on its own thread while the engine advances (docs/outputs.md "Video and
// stills"). push() blocks while `queue_frames` frames wait to be drawn, so memory stays bounded. The
// MP4 is byte for byte the one that drawing the same frames after the run gives (checked on run01).
class VideoPipe {
 public:
  // Opens the MP4's temporary file beside `path` (refuses at once when built without FFmpeg).
  VideoPipe(const Scene& s, const std::filesystem::path& path, std::size_t queue_frames = 16);
  ~VideoPipe();  // without finish(): stops the thread; nothing appears at `path`
  VideoPipe(const VideoPipe&) = delete;
  VideoPipe& operator=(const VideoPipe&) = delete;
  // Queues frame `f` coloured by `reaction` at the frame's time (nullptr: alpha = 0). Rethrows a
  // failure of the drawing thread.
  void push(const FrameRecord& f, const ReactionResult* reaction);
  // Draws what is queued, finishes the MP4 (renamed onto `path`) and returns the timings.
  DrawTimes finish();

 private:
  struct Job;
  void work();
  Scene scene_;
  std::unique_ptr<VideoWriter> writer_;
  std::size_t capacity_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::unique_ptr<Job>> queue_;
  bool closing_ = false;
  std::exception_ptr failure_;
  double render_ms_ = 0, encode_ms_ = 0;
  long frames_ = 0;
  std::string gl_;  // the drawing thread's context: back end, renderer, version
  std::thread thread_;
};

// One PNG per frame, named still_t<time>.png in `dir`; returns the file names.
std::vector<std::string> write_stills(const Scene& s, const std::vector<FrameRecord>& frames,
                                      const ReactionResult* reaction, const std::filesystem::path& dir,
                                      DrawTimes* times = nullptr);

}  // namespace millviz
