// Google Benchmark of the image path at 1280x720 with 5000 particles (docs/speed.md): render (draw and
// read back), PNG encoding (stb_image_write) and H.264 encoding, per frame.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "image.h"
#include "renderer.h"
#include "video.h"

using namespace millviz;

namespace {

FrameData synthetic_frame(int n, unsigned seed) {
  // A pile against the -x base and a spread cloud, as after relaxation; deterministic.
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  FrameData f;
  for (int i = 0; i < n; ++i) {
    float x, y, z;
    do {
      x = u(g), y = u(g), z = u(g);
    } while (y * y + z * z > 1.f);
    const float xs = i % 2 ? -0.027f + 0.008f * (x + 1) * 0.5f : 0.027f * x;
    f.centres.insert(f.centres.end(), {xs, 0.018f * y, 0.018f * z});
    f.scalar.push_back(0.5f * (x + 1));
  }
  f.ball_centre = {0.01f, 0.0f, 0.005f};
  f.t_s = 0.2;
  f.period_s = 1 / 14.6;
  return f;
}

struct Fixture {
  std::unique_ptr<GlContext> ctx = create_gl_context();
  RenderSettings s;
  std::unique_ptr<Renderer> r = std::make_unique<Renderer>(*ctx, s);
  FrameData f = synthetic_frame(5000, 42);
};
Fixture& fixture() {
  static Fixture fx;
  return fx;
}

void Render(benchmark::State& st) {
  auto& fx = fixture();
  std::vector<std::uint8_t> px;
  for (auto _ : st) {
    fx.r->render_into(fx.f, px);
    benchmark::DoNotOptimize(px.data());
  }
}
BENCHMARK(Render)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

void PngWrite(benchmark::State& st) {
  auto& fx = fixture();
  Image img{fx.s.width_px, fx.s.height_px, fx.r->render(fx.f)};
  for (auto _ : st) benchmark::DoNotOptimize(encode_png(img));
}
BENCHMARK(PngWrite)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void Encode(benchmark::State& st) {
  auto& fx = fixture();
  std::vector<std::vector<std::uint8_t>> px;  // different frames, so that the encoder cannot skip them
  for (unsigned k = 0; k < 8; ++k) px.push_back(fx.r->render(synthetic_frame(5000, k)));
  VideoSettings vs;
  vs.encoder_threads = static_cast<int>(st.range(0));
  const auto path = std::filesystem::temp_directory_path() / "millviz_bench_encode.mp4";
  auto w = open_video(path, vs);
  std::size_t k = 0;
  for (auto _ : st) w->add_frame(px[k++ % px.size()]);
  w->finish();
  std::filesystem::remove(path);
}
BENCHMARK(Encode)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
