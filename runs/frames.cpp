#include "frames.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "gl_context.h"
#include "image.h"
#include "renderer.h"
#include "run_folder.h"
#include "video.h"

namespace millviz {

namespace {

using FrameClock = std::chrono::steady_clock;
double ms_since(FrameClock::time_point t0) { return std::chrono::duration<double, std::milli>(FrameClock::now() - t0).count(); }

RenderSettings render_settings(const Scene& s) {
  RenderSettings r;
  r.width_px = s.width_px;
  r.height_px = s.height_px;
  r.msaa_samples = s.msaa_samples;
  r.camera = camera_preset_from_name(s.camera);
  return r;
}

VideoSettings video_settings(const Scene& s) {
  VideoSettings vs;
  vs.width_px = s.width_px;
  vs.height_px = s.height_px;
  vs.frame_rate_hz = s.frame_rate_hz;
  vs.encoder_threads = s.encoder_threads;
  vs.crf = s.crf;
  vs.preset = s.x264_preset;
  return vs;
}

FrameData frame_data(const Scene& s, const FrameRecord& f, const ReactionResult* reaction) {
  FrameData d;
  d.centres = f.xyz;
  d.ball_centre = f.ball;
  d.particle_radius_m = static_cast<float>(s.particle_radius_m());
  d.ball_radius_m = static_cast<float>(s.ball_radius_m());
  d.vial_radius_m = static_cast<float>(s.vial_radius_m);
  d.vial_length_m = static_cast<float>(s.vial_length_m);
  d.t_s = static_cast<double>(f.step) * s.dt_s;
  d.period_s = s.period_s();
  d.scalar.assign(f.xyz.size() / 3, 0.0f);
  if (reaction) {
    const auto a = reaction->alphas(d.t_s);  // Eq. (2) at the frame's time
    std::copy(a.begin(), a.end(), d.scalar.begin());
  }
  return d;
}

}  // namespace

struct VideoPipe::Job {
  FrameData frame;
};

VideoPipe::VideoPipe(const Scene& s, const std::filesystem::path& path, std::size_t queue_frames)
    : scene_(s), capacity_(std::max<std::size_t>(1, queue_frames)) {
  const VideoSettings vs = video_settings(s);
  writer_ = open_video(path, vs);
  thread_ = std::thread([this] { work(); });
}

VideoPipe::~VideoPipe() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    closing_ = true;
    queue_.clear();
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void VideoPipe::push(const FrameRecord& f, const ReactionResult* reaction) {
  auto job = std::make_unique<Job>();
  job->frame = frame_data(scene_, f, reaction);  // alpha at the frame's time, on the engine's thread
  std::unique_lock<std::mutex> lk(mu_);
  cv_.wait(lk, [&] { return queue_.size() < capacity_ || failure_; });
  if (failure_) std::rethrow_exception(failure_);
  queue_.push_back(std::move(job));
  cv_.notify_all();
}

void VideoPipe::work() {
  try {
    auto ctx = create_gl_context();  // the GL context belongs to this thread
    gl_ = std::string(gl_backend_name(ctx->backend())) + ": " + ctx->renderer() + ", " + ctx->version();  // read after join
    Renderer r(*ctx, render_settings(scene_));
    std::vector<std::uint8_t> px;
    for (;;) {
      std::unique_ptr<Job> job;
      {
        std::unique_lock<std::mutex> lk(mu_);
        cv_.wait(lk, [&] { return !queue_.empty() || closing_; });
        if (queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop_front();
      }
      cv_.notify_all();
      auto t0 = FrameClock::now();
      r.render_into(job->frame, px);
      render_ms_ += ms_since(t0);
      t0 = FrameClock::now();
      writer_->add_frame(px);
      encode_ms_ += ms_since(t0);
      ++frames_;
    }
  } catch (...) {
    std::lock_guard<std::mutex> lk(mu_);
    failure_ = std::current_exception();
    cv_.notify_all();
  }
}

DrawTimes VideoPipe::finish() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    closing_ = true;  // the thread drains the queue, then ends
  }
  cv_.notify_all();
  thread_.join();
  if (failure_) std::rethrow_exception(failure_);
  const auto t0 = FrameClock::now();
  writer_->finish();
  encode_ms_ += ms_since(t0);
  DrawTimes t;
  t.gl = gl_;
  t.frames = frames_;
  if (frames_ > 0) {
    t.render_ms_per_frame = render_ms_ / frames_;
    t.encode_ms_per_frame = encode_ms_ / frames_;
  }
  return t;
}

std::vector<std::string> write_stills(const Scene& s, const std::vector<FrameRecord>& frames,
                                      const ReactionResult* reaction, const std::filesystem::path& dir,
                                      DrawTimes* times) {
  auto ctx = create_gl_context();
  if (times) times->gl = std::string(gl_backend_name(ctx->backend())) + ": " + ctx->renderer() + ", " + ctx->version();
  Renderer r(*ctx, render_settings(s));
  std::vector<std::string> names;
  double render_ms = 0, png_ms = 0;
  for (const auto& f : frames) {
    auto t0 = FrameClock::now();
    Image img{s.width_px, s.height_px, r.render(frame_data(s, f, reaction))};
    render_ms += ms_since(t0);
    const std::string name = run_files::still(static_cast<double>(f.step) * s.dt_s);
    t0 = FrameClock::now();
    write_png(dir / name, img);
    png_ms += ms_since(t0);
    names.push_back(name);
  }
  if (times && !frames.empty()) {
    times->frames = static_cast<long>(frames.size());
    times->render_ms_per_frame = render_ms / frames.size();
    times->png_ms_per_frame = png_ms / frames.size();
  }
  return names;
}

}  // namespace millviz
