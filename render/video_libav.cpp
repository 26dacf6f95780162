// libav implementation of the video interface (FFmpeg 5.1 API: send/receive, AVCodecParameters).
#include <unistd.h>

#include <cstdio>
#include <system_error>

#include "gl_context.h"
#include "video.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace millviz {

namespace fs = std::filesystem;

namespace {

std::string av_error(int e) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(e, buf, sizeof buf);
  return buf;
}

void check(int e, const std::string& what) {
  if (e < 0) throw RenderError(what + ": " + av_error(e));
}

class LibavWriter final : public VideoWriter {
 public:
  LibavWriter(const fs::path& path, const VideoSettings& s) : path_(path), s_(s) {
    av_log_set_level(AV_LOG_ERROR);  // libx264's statistics are not for the user
    if (s.width_px % 2 || s.height_px % 2 || s.width_px < 16 || s.height_px < 16)
      throw RenderError("video size " + std::to_string(s.width_px) + "x" + std::to_string(s.height_px) +
                        " is not allowed; accepted: even numbers >= 16 (4:2:0 chroma)");
    if (s.frame_rate_hz < 1 || s.frame_rate_hz > 240)
      throw RenderError("frame rate " + std::to_string(s.frame_rate_hz) + " Hz is out of range; accepted: 1..240");
    tmp_ = path;
    tmp_ += ".tmp." + std::to_string(getpid()) + ".mp4";
    check(avformat_alloc_output_context2(&fmt_, nullptr, "mp4", tmp_.string().c_str()), "MP4 muxer");
    const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
    if (!codec) throw RenderError("libavcodec has no libx264 encoder (install libavcodec59 with libx264)");
    enc_ = avcodec_alloc_context3(codec);
    enc_->width = s.width_px;
    enc_->height = s.height_px;
    enc_->time_base = AVRational{1, s.frame_rate_hz};
    enc_->framerate = AVRational{s.frame_rate_hz, 1};
    enc_->pix_fmt = AV_PIX_FMT_YUV420P;
    enc_->gop_size = 2 * s.frame_rate_hz;
    enc_->thread_count = s.encoder_threads;  // explicit: the output depends on it
    enc_->color_primaries = AVCOL_PRI_BT709;
    enc_->color_trc = AVCOL_TRC_BT709;
    enc_->colorspace = AVCOL_SPC_BT709;
    enc_->color_range = AVCOL_RANGE_MPEG;
    if (fmt_->oformat->flags & AVFMT_GLOBALHEADER) enc_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if (av_opt_set(enc_->priv_data, "preset", s.preset.c_str(), 0) < 0)
      throw RenderError("x264 preset \"" + s.preset + "\" is not accepted by libx264");
    av_opt_set(enc_->priv_data, "crf", std::to_string(s.crf).c_str(), 0);
    check(avcodec_open2(enc_, codec, nullptr), "opening libx264");
    st_ = avformat_new_stream(fmt_, nullptr);
    st_->time_base = enc_->time_base;
    check(avcodec_parameters_from_context(st_->codecpar, enc_), "stream parameters");
    check(avio_open(&fmt_->pb, tmp_.string().c_str(), AVIO_FLAG_WRITE), "opening " + tmp_.string());
    AVDictionary* opts = nullptr;
    av_dict_set(&opts, "movflags", "+faststart", 0);
    const int e = avformat_write_header(fmt_, &opts);
    av_dict_free(&opts);
    check(e, "writing the MP4 header");
    frame_ = av_frame_alloc();
    frame_->format = enc_->pix_fmt;
    frame_->width = s.width_px;
    frame_->height = s.height_px;
    check(av_frame_get_buffer(frame_, 0), "frame buffer");
    sws_ = sws_getContext(s.width_px, s.height_px, AV_PIX_FMT_RGBA, s.width_px, s.height_px, AV_PIX_FMT_YUV420P,
                          SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT, nullptr, nullptr, nullptr);
    if (!sws_) throw RenderError("swscale context");
    // RGB (full range) to BT.709 limited-range YUV
    const int* coef = sws_getCoefficients(SWS_CS_ITU709);
    sws_setColorspaceDetails(sws_, coef, 1, coef, 0, 0, 1 << 16, 1 << 16);
    pkt_ = av_packet_alloc();
  }

  ~LibavWriter() override {
    if (!finished_) {
      if (fmt_ && fmt_->pb) avio_closep(&fmt_->pb);
      std::error_code ec;
      fs::remove(tmp_, ec);
    }
    sws_freeContext(sws_);
    av_frame_free(&frame_);
    av_packet_free(&pkt_);
    avcodec_free_context(&enc_);
    avformat_free_context(fmt_);
  }

  void add_frame(const std::vector<std::uint8_t>& rgba) override {
    if (rgba.size() != static_cast<std::size_t>(s_.width_px) * s_.height_px * 4)
      throw RenderError("video frame has the wrong size");
    check(av_frame_make_writable(frame_), "frame");
    const std::uint8_t* src[1] = {rgba.data()};
    const int stride[1] = {4 * s_.width_px};
    sws_scale(sws_, src, stride, 0, s_.height_px, frame_->data, frame_->linesize);
    frame_->pts = n_++;
    encode(frame_);
  }

  void finish() override {
    encode(nullptr);
    check(av_write_trailer(fmt_), "writing the MP4 trailer");
    avio_closep(&fmt_->pb);
    std::error_code ec;
    fs::rename(tmp_, path_, ec);
    if (ec) throw RenderError("cannot rename " + tmp_.string() + " to " + path_.string() + ": " + ec.message());
    finished_ = true;
  }

  long frames() const override { return n_; }

 private:
  void encode(AVFrame* f) {
    check(avcodec_send_frame(enc_, f), "encoding");
    for (;;) {
      const int e = avcodec_receive_packet(enc_, pkt_);
      if (e == AVERROR(EAGAIN) || e == AVERROR_EOF) return;
      check(e, "encoding");
      if (pkt_->duration <= 0) pkt_->duration = 1;  // one frame interval; without it the last frame has no duration
      av_packet_rescale_ts(pkt_, enc_->time_base, st_->time_base);
      pkt_->stream_index = st_->index;
      check(av_interleaved_write_frame(fmt_, pkt_), "writing a packet");
    }
  }

  fs::path path_, tmp_;
  VideoSettings s_;
  AVFormatContext* fmt_ = nullptr;
  AVCodecContext* enc_ = nullptr;
  AVStream* st_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* pkt_ = nullptr;
  SwsContext* sws_ = nullptr;
  long n_ = 0;
  bool finished_ = false;
};

// Opens `path` for decoding; calls on_frame(frame, info) for each decoded frame until it returns false.
template <class F>
VideoInfo decode(const fs::path& path, F&& on_frame) {
  av_log_set_level(AV_LOG_ERROR);
  AVFormatContext* fmt = nullptr;
  check(avformat_open_input(&fmt, path.string().c_str(), nullptr, nullptr), "opening " + path.string());
  struct Closer {
    AVFormatContext** f;
    ~Closer() { avformat_close_input(f); }
  } closer{&fmt};
  check(avformat_find_stream_info(fmt, nullptr), "reading " + path.string());
  const int si = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  check(si, path.string() + " has no video stream");
  AVStream* st = fmt->streams[si];
  const AVCodec* codec = avcodec_find_decoder(st->codecpar->codec_id);
  if (!codec) throw RenderError(path.string() + ": no decoder");
  AVCodecContext* dec = avcodec_alloc_context3(codec);
  avcodec_parameters_to_context(dec, st->codecpar);
  dec->thread_count = 1;
  check(avcodec_open2(dec, codec, nullptr), "opening the decoder");
  VideoInfo info;
  info.codec = codec->name;
  info.width = st->codecpar->width;
  info.height = st->codecpar->height;
  const char* pf = av_get_pix_fmt_name(static_cast<AVPixelFormat>(st->codecpar->format));
  info.pixel_format = pf ? pf : "unknown";
  info.colour_space = av_color_space_name(st->codecpar->color_space);
  info.frame_rate_hz = av_q2d(st->avg_frame_rate);
  info.duration_s = fmt->duration > 0 ? static_cast<double>(fmt->duration) / AV_TIME_BASE : 0;
  AVPacket* pkt = av_packet_alloc();
  AVFrame* fr = av_frame_alloc();
  bool go = true;
  auto drain = [&]() {
    while (go && avcodec_receive_frame(dec, fr) == 0) {
      go = on_frame(fr, info.frame_count);
      ++info.frame_count;
    }
  };
  while (go && av_read_frame(fmt, pkt) >= 0) {
    if (pkt->stream_index == si) {
      avcodec_send_packet(dec, pkt);
      drain();
    }
    av_packet_unref(pkt);
  }
  if (go) {
    avcodec_send_packet(dec, nullptr);
    drain();
  }
  av_frame_free(&fr);
  av_packet_free(&pkt);
  avcodec_free_context(&dec);
  return info;
}

}  // namespace

bool video_supported() { return true; }

std::unique_ptr<VideoWriter> open_video(const fs::path& path, const VideoSettings& s) {
  return std::make_unique<LibavWriter>(path, s);
}

VideoInfo probe_video(const fs::path& path) {
  return decode(path, [](AVFrame*, long) { return true; });
}

Image decode_video_frame(const fs::path& path, long index) {
  Image img;
  decode(path, [&](AVFrame* f, long k) {
    if (k != index) return true;
    img.width = f->width;
    img.height = f->height;
    img.rgba.resize(static_cast<std::size_t>(f->width) * f->height * 4);
    SwsContext* sws = sws_getContext(f->width, f->height, static_cast<AVPixelFormat>(f->format), f->width, f->height,
                                     AV_PIX_FMT_RGBA, SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT, nullptr,
                                     nullptr, nullptr);
    const int* coef = sws_getCoefficients(SWS_CS_ITU709);
    sws_setColorspaceDetails(sws, coef, 0, coef, 1, 0, 1 << 16, 1 << 16);
    std::uint8_t* dst[1] = {img.rgba.data()};
    const int stride[1] = {4 * f->width};
    sws_scale(sws, f->data, f->linesize, 0, f->height, dst, stride);
    sws_freeContext(sws);
    return false;
  });
  if (img.width == 0) throw RenderError(path.string() + " has fewer than " + std::to_string(index + 1) + " frames");
  return img;
}

}  // namespace millviz
