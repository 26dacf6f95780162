// Built without FFmpeg: video is refused with a clear message; everything else works.
#include "gl_context.h"
#include "video.h"

namespace millviz {

namespace {
[[noreturn]] void refuse() {
  throw RenderError("this millviz was built without FFmpeg (libavcodec-dev, libavformat-dev, libavutil-dev, "
                    "libswscale-dev): --video is unavailable; install them (scripts/install-deps.sh) and rebuild");
}
}  // namespace

bool video_supported() { return false; }
std::unique_ptr<VideoWriter> open_video(const std::filesystem::path&, const VideoSettings&) { refuse(); }
VideoInfo probe_video(const std::filesystem::path&) { refuse(); }
Image decode_video_frame(const std::filesystem::path&, long) { refuse(); }

}  // namespace millviz
