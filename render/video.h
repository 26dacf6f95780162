// Narrow video interface (docs/outputs.md "Video and stills"): H.264 (libx264 through libavcodec), yuv420p with
// BT.709 matrix, primaries and transfer tags, MP4 with the index moved to the front (faststart), an
// explicit encoder thread count. Frames are RGBA rows top to bottom. Without FFmpeg at build time every
// function throws RenderError saying so.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "image.h"

namespace millviz {

bool video_supported();  // false when built without FFmpeg

struct VideoSettings {
  int width_px = 1280, height_px = 720;  // even numbers (4:2:0 chroma)
  int frame_rate_hz = 30;
  int encoder_threads = 2;
  int crf = 18;                          // x264 constant rate factor (0 lossless .. 51)
  std::string preset = "veryfast";       // x264 speed preset: "ultrafast" .. "veryslow"
};

class VideoWriter {
 public:
  virtual ~VideoWriter() = default;
  virtual void add_frame(const std::vector<std::uint8_t>& rgba) = 0;
  // Flushes the encoder, writes the trailer and renames the temporary file onto `path`.
  virtual void finish() = 0;
  virtual long frames() const = 0;
};

// Writes to a temporary file beside `path`; nothing appears at `path` until finish() succeeds.
std::unique_ptr<VideoWriter> open_video(const std::filesystem::path& path, const VideoSettings& s);

// What a player sees in a file (tests, manifest).
struct VideoInfo {
  std::string codec;        // e.g. "h264"
  std::string pixel_format;  // e.g. "yuv420p"
  std::string colour_space;  // e.g. "bt709"
  int width = 0, height = 0;
  long frame_count = 0;      // decoded frames
  double frame_rate_hz = 0;
  double duration_s = 0;
};
VideoInfo probe_video(const std::filesystem::path& path);
// Decodes frame `index` (0-based) to RGBA with the BT.709 matrix.
Image decode_video_frame(const std::filesystem::path& path, long index);

}  // namespace millviz
