// Image-checksum regression tests (CTest label `image`, docs/testing.md). The renderer configuration is
// pinned before the first context is created. Each image's SHA-256 over its raw RGBA pixels is compared
// with tests/image/baselines.json; when GL_RENDERER or GL_VERSION differ from the recorded ones, the image
// is compared with the stored reference PNG under a named tolerance instead, and the test says so.
// Regenerate on purpose: MILLVIZ_REGENERATE_IMAGE_BASELINES=1 ctest --test-dir build -L image (exactly 1;
// any other value, 0 included, compares).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string_view>
#include <filesystem>
#include <fstream>
#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include "colormap.h"
#include "overlay.h"
#include "plot.h"
#include "figures.h"
#include "replay.h"
#include "trajectory.h"
#include <cairo.h>
#include "gl_context.h"
#include "hash.h"
#include "image.h"
#include "jmak.h"
#include "observers.h"
#include "reaction.h"
#include "renderer.h"
#include "run_folder.h"
#include "run_writers.h"
#include "scene.h"
#include "simulation.h"
#include "video.h"

namespace fs = std::filesystem;
using namespace millviz;

namespace {

const fs::path kDir = MILLVIZ_IMAGE_TEST_DIR;
// Tolerance when the renderer differs from the baseline's (all four must hold):
constexpr double kMinShareWithin2 = 0.995;  // share of pixels within +-2 on every channel
constexpr double kMinPsnrDb = 40.0;         // PSNR over RGB [dB]
// |mean(image - reference)| per RGB channel [levels]: another rasteriser rounds some pixels up and some
// down, so its differences average out; a uniform shift of 1 level (which the two above let through, as
// they do one of 2) gives 1.0 and fails.
constexpr double kMaxMeanDiffLevels = 0.5;
// Largest mean |image - reference| over RGB in any 16 x 16 block [levels]: edge pixels that round
// differently are scattered, so a block's mean stays small; a few wrongly coloured particles (discs of
// ~10 pixels differing by ~100 levels) put one block near 4 and fail, while they change under 0.1 % of
// the pixels and keep the PSNR above 40 dB. Measured with Mesa's softpipe instead of llvmpipe: mean
// differences within 0.03 levels on every image; blocks 0 on the spheres and figures 3-6, 5.2 on figure 2
// and 44-48 on the three run views (the overlay text and the colour bar, where PSNR falls to 28 dB too).
constexpr int kBlockPx = 16;
constexpr double kMaxBlockMeanAbsDiffLevels = 1.5;

// A scratch path of this process: CTest runs every image test twice (OSMesa and EGL) at the same time.
fs::path scratch_path(const std::string& name) { return fs::temp_directory_path() / (std::to_string(getpid()) + "_" + name); }

// MILLVIZ_REGENERATE_IMAGE_BASELINES=1 (exactly) rewrites the baselines; unset or anything else compares.
bool regenerating() {
  const char* v = std::getenv("MILLVIZ_REGENERATE_IMAGE_BASELINES");
  return v != nullptr && std::string_view(v) == "1";
}

// The fallback comparison's figures for `img` against the reference `ref` (same size).
struct FallbackMetrics {
  double share_within2 = 0, psnr_db = 0;
  double mean_diff[3] = {0, 0, 0};  // mean(img - ref) per RGB channel [levels]
  double max_block_mad = 0;         // largest block mean |img - ref| over RGB [levels]
  int block_x = 0, block_y = 0;     // its top-left pixel
};
FallbackMetrics fallback_metrics(const Image& img, const Image& ref) {
  FallbackMetrics m;
  const auto d = compare_images(img, ref, 2);
  m.share_within2 = d.share_within;
  m.psnr_db = d.psnr_db;
  const int W = img.width, H = img.height;
  double sum[3] = {0, 0, 0};
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < 3; ++c) {
        const std::size_t i = 4 * (static_cast<std::size_t>(y) * W + x) + c;
        sum[c] += static_cast<int>(img.rgba[i]) - static_cast<int>(ref.rgba[i]);
      }
  for (int c = 0; c < 3; ++c) m.mean_diff[c] = sum[c] / (static_cast<double>(W) * H);
  // blocks on a grid of half their size, so a defect on a block boundary is not split in two
  for (int y0 = 0; y0 < H; y0 += kBlockPx / 2)
    for (int x0 = 0; x0 < W; x0 += kBlockPx / 2) {
      const int y1 = std::min(H, y0 + kBlockPx), x1 = std::min(W, x0 + kBlockPx);
      double s = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
          for (int c = 0; c < 3; ++c) {
            const std::size_t i = 4 * (static_cast<std::size_t>(y) * W + x) + c;
            s += std::abs(static_cast<int>(img.rgba[i]) - static_cast<int>(ref.rgba[i]));
          }
      const double mad = s / (3.0 * (y1 - y0) * (x1 - x0));
      if (mad > m.max_block_mad) m.max_block_mad = mad, m.block_x = x0, m.block_y = y0;
    }
  return m;
}

// Empty when `img` passes the fallback comparison, else what failed.
std::string fallback_failures(const FallbackMetrics& m) {
  std::ostringstream why;
  if (m.share_within2 < kMinShareWithin2) why << "share within +-2 " << m.share_within2 << " < " << kMinShareWithin2 << "; ";
  if (m.psnr_db < kMinPsnrDb) why << "PSNR " << m.psnr_db << " dB < " << kMinPsnrDb << " dB; ";
  for (int c = 0; c < 3; ++c)
    if (std::abs(m.mean_diff[c]) > kMaxMeanDiffLevels)
      why << "channel " << "RGB"[c] << " mean difference " << m.mean_diff[c] << " levels, |.| > " << kMaxMeanDiffLevels << "; ";
  if (m.max_block_mad > kMaxBlockMeanAbsDiffLevels)
    why << kBlockPx << "x" << kBlockPx << " block at (" << m.block_x << ", " << m.block_y << ") mean |difference| "
        << m.max_block_mad << " levels > " << kMaxBlockMeanAbsDiffLevels << "; ";
  return why.str();
}

GlContext& context() {
  static std::unique_ptr<GlContext> ctx = [] {
    // Pinned configuration: set before the context exists (Mesa reads it at start-up).
    setenv("GALLIUM_DRIVER", "llvmpipe", 1);
    setenv("GALLIUM_OVERRIDE_CPU_CAPS", "sse4.1", 1);
    setenv("LP_NATIVE_VECTOR_WIDTH", "128", 1);
    setenv("LP_NUM_THREADS", "1", 1);
    setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    // The back end under test: MILLVIZ_TEST_GL = osmesa (default) or egl; CTest runs every image test on
    // both (tests/CMakeLists.txt). No fallback: the one asked for must work. Figure 2's own context too.
    const char* env = std::getenv("MILLVIZ_TEST_GL");
    const GlBackend b = gl_backend_from_name(env && *env ? env : "osmesa");
    if (b == GlBackend::Auto) throw RenderError("MILLVIZ_TEST_GL must name a back end: osmesa or egl");
    set_default_gl_backend(b);
    auto c = create_gl_context(b);
    if (c->backend() != b) throw RenderError(std::string("asked for ") + gl_backend_name(b) + ", got " + gl_backend_name(c->backend()));
    std::cout << "GL back end " << gl_backend_name(b) << ": " << c->renderer() << ", " << c->version() << "\n";
    return c;
  }();
  return *ctx;
}

std::string rgba_sha256(const Image& img) {
  return sha256_hex(std::string_view(reinterpret_cast<const char*>(img.rgba.data()), img.rgba.size()));
}

// Checks `img` against the stored baseline `name`; regenerates it when asked to.
// `extra`: other versions the pixels depend on (cairo for figures), compared like the renderer's.
void check_baseline(const std::string& name, const Image& img, const std::string& extra = "") {
  auto& ctx = context();
  ctx.make_current();  // another context (figure 2's) may have been current
  const fs::path json_path = kDir / "baselines.json", ref = kDir / "ref" / (name + ".png");
  nlohmann::ordered_json base = nlohmann::ordered_json::object();
  if (fs::exists(json_path)) base = nlohmann::ordered_json::parse(std::ifstream(json_path));
  const std::string sha = rgba_sha256(img);
  if (regenerating()) {
    base[name] = {{"sha256_rgba", sha}, {"width", img.width}, {"height", img.height},
                  {"gl_renderer", ctx.renderer()}, {"gl_version", ctx.version()}, {"other_versions", extra}};
    fs::create_directories(kDir / "ref");
    write_png(ref, img);
    std::ofstream(json_path) << base.dump(2) << "\n";
    std::cout << "regenerated baseline " << name << " = " << sha << "\n";
    return;
  }
  ASSERT_TRUE(base.contains(name)) << "no baseline for " << name
                                   << "; generate it with MILLVIZ_REGENERATE_IMAGE_BASELINES=1 ctest -L image";
  const auto& b = base[name];
  if (b["gl_renderer"] == ctx.renderer() && b["gl_version"] == ctx.version() && b.value("other_versions", "") == extra) {
    EXPECT_EQ(sha, b["sha256_rgba"].get<std::string>()) << name << ": pixels differ from the baseline (same renderer "
                                                        << ctx.renderer() << ", " << ctx.version() << ")";
    return;
  }
  std::cout << name << ": renderer differs from the baseline's (" << b["gl_renderer"] << ", " << b["gl_version"]
            << " vs " << ctx.renderer() << ", " << ctx.version() << "): comparing with " << ref.filename()
            << " under tolerance (>= " << kMinShareWithin2 * 100 << " % of pixels within +-2, PSNR >= " << kMinPsnrDb
            << " dB, |mean difference| <= " << kMaxMeanDiffLevels << " per channel, every " << kBlockPx << "x"
            << kBlockPx << " block's mean |difference| <= " << kMaxBlockMeanAbsDiffLevels
            << " levels) instead of the checksum\n";
  const Image r = read_png(ref);
  ASSERT_EQ(r.width, img.width);
  ASSERT_EQ(r.height, img.height);
  const FallbackMetrics m = fallback_metrics(img, r);
  std::cout << name << ": within +-2 " << m.share_within2 << ", PSNR " << m.psnr_db << " dB, mean difference "
            << m.mean_diff[0] << " " << m.mean_diff[1] << " " << m.mean_diff[2] << ", largest block mean |difference| "
            << m.max_block_mad << "\n";
  EXPECT_EQ(fallback_failures(m), "") << name;
}

RenderSettings small(CameraPreset c) {
  RenderSettings s;
  s.width_px = 320;
  s.height_px = 180;
  s.camera = c;
  return s;
}

// One sphere of conversion degree `a`, radius 6 mm at the vial centre, nothing else.
FrameData one_sphere(float a) {
  FrameData f;
  f.centres = {0.0f, 0.0f, 0.0f};
  f.scalar = {a};
  f.particle_radius_m = 6e-3f;
  f.ball_radius_m = 0;
  return f;
}

// Same lighting as the renderer's shader: ambient 0.32 + 0.68 Lambert + Blinn-Phong (exponent 40, 0.25).
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A figure's PDF (figures/plot.cpp): one page of a journal's column width (8.5 or 17.5 cm) whose size in
// points is the PNG's pixels at 300 ppi, with the figure font (DejaVu Sans) embedded and its text
// extractable; pdfinfo and pdftotext (poppler-utils) must agree.
void check_pdf(const fs::path& pdf, int width_px, int height_px) {
  ASSERT_TRUE(fs::exists(pdf)) << pdf << " was not written";
  const std::string b = slurp(pdf);
  EXPECT_EQ(b.rfind("%PDF-1.", 0), 0u) << pdf << " does not start with %PDF-1.";
  EXPECT_NE(b.find("%%EOF", b.size() > 16 ? b.size() - 16 : 0), std::string::npos) << pdf << " has no %%EOF at its end";
  std::size_t pages = 0;
  for (std::size_t at = b.find("/Type /Page"); at != std::string::npos; at = b.find("/Type /Page", at + 1))
    pages += b.compare(at, 12, "/Type /Pages") != 0;
  EXPECT_EQ(pages, 1u) << pdf;
  EXPECT_NE(b.find("DejaVuSans"), std::string::npos) << pdf << ": the figure font DejaVu Sans is not embedded";
  const fs::path info = pdf.string() + ".info";
  ASSERT_EQ(std::system(("pdfinfo '" + pdf.string() + "' > '" + info.string() + "' 2>&1").c_str()), 0) << pdf;
  const std::string t = slurp(info);
  fs::remove(info);
  auto field = [&](const std::string& key) {  // "Key:   value" -> "value"
    const auto at = t.find("\n" + key + ":");
    if (at == std::string::npos) return std::string();
    const auto v = t.find_first_not_of(' ', at + key.size() + 2), e = t.find('\n', at + 1);
    return t.substr(v, e - v);
  };
  EXPECT_EQ(field("Pages"), "1") << t;
  double w = 0, h = 0;
  ASSERT_EQ(std::sscanf(field("Page size").c_str(), "%lf x %lf pts", &w, &h), 2) << t;
  const bool column = std::abs(w - 8.5 / 2.54 * 72) < 0.01 || std::abs(w - 17.5 / 2.54 * 72) < 0.01;
  EXPECT_TRUE(column) << pdf << ": " << w << " pt wide, neither 8.5 nor 17.5 cm";
  EXPECT_NEAR(w / 72 * 300, width_px, 0.51) << pdf << ": the PNG is not the page at 300 ppi";
  EXPECT_NEAR(h / 72 * 300, height_px, 0.51) << pdf << ": the PNG is not the page at 300 ppi";
  const fs::path txt = pdf.string() + ".txt";
  ASSERT_EQ(std::system(("pdftotext '" + pdf.string() + "' '" + txt.string() + "'").c_str()), 0) << pdf;
  EXPECT_GT(slurp(txt).size(), 10u) << pdf << ": no extractable text";
  fs::remove(txt);
}

// A figure's SVG: its labels as <text> elements in the named figure font, none as glyph outlines.
void check_svg(const fs::path& svg, std::size_t min_texts) {
  const std::string b = slurp(svg);
  std::size_t texts = 0;
  for (std::size_t at = b.find("<text "); at != std::string::npos; at = b.find("<text ", at + 1)) ++texts;
  EXPECT_GE(texts, min_texts) << svg << ": labels are not <text> elements";
  EXPECT_NE(b.find("font-family=\"DejaVu Sans\""), std::string::npos) << svg << ": the font is not named";
  EXPECT_EQ(b.find("<symbol"), std::string::npos) << svg << ": glyphs drawn as outlines";
}

glm::vec3 shade(glm::vec3 base, glm::vec3 n, glm::vec3 d) {
  const glm::vec3 l = glm::normalize(glm::vec3(-0.35f, 0.55f, 0.75f));
  const glm::vec3 h = glm::normalize(l - d);
  const float diff = std::max(glm::dot(n, l), 0.0f);
  const float s = std::pow(std::max(glm::dot(n, h), 0.0f), 40.0f) * 0.25f;
  return base * (0.32f + 0.68f * diff) + glm::vec3(s);
}

}  // namespace

// The analytic sphere against a CPU ray cast through the same camera: coverage (pixel count) and mean
// colour of the sphere, for both ends of the colour map.
TEST(Image, AnalyticSphereMatchesCpuRayCast) {
  for (float a : {0.0f, 1.0f}) {
    auto s = small(CameraPreset::Side);
    s.overlay = false;
    s.draw_vial = false;
    Renderer r(context(), s);
    const FrameData f = one_sphere(a);
    const Image img{s.width_px, s.height_px, r.render(f)};
    float vm[16], pm[16];
    camera_matrices(s, f.vial_radius_m, f.vial_length_m, vm, pm);
    const glm::mat4 view = glm::make_mat4(vm), inv_proj = glm::inverse(glm::make_mat4(pm));
    const glm::vec3 c = glm::vec3(view * glm::vec4(0, 0, 0, 1));
    const auto cc = conversion_colour(a);
    const glm::vec3 base(cc[0], cc[1], cc[2]);
    const std::uint8_t bg[3] = {static_cast<std::uint8_t>(std::lround(0.11 * 255)),
                                static_cast<std::uint8_t>(std::lround(0.12 * 255)),
                                static_cast<std::uint8_t>(std::lround(0.14 * 255))};
    long cpu_px = 0, gpu_px = 0;
    glm::dvec3 cpu_sum(0), gpu_sum(0);
    for (int y = 0; y < s.height_px; ++y)
      for (int x = 0; x < s.width_px; ++x) {
        const std::uint8_t* p = &img.rgba[4 * (static_cast<std::size_t>(y) * s.width_px + x)];
        if (p[0] != bg[0] || p[1] != bg[1] || p[2] != bg[2]) {
          ++gpu_px;
          gpu_sum += glm::dvec3(p[0], p[1], p[2]);
        }
        // ray through the pixel centre (row 0 is the top)
        const glm::vec4 ndc(2.0f * (x + 0.5f) / s.width_px - 1.0f, 1.0f - 2.0f * (y + 0.5f) / s.height_px, -1.0f, 1.0f);
        glm::vec4 q = inv_proj * ndc;
        const glm::vec3 d = glm::normalize(glm::vec3(q) / q.w);
        const glm::vec3 hh = c - glm::dot(c, d) * d;
        const float disc = f.particle_radius_m * f.particle_radius_m - glm::dot(hh, hh);
        if (disc < 0) continue;
        const glm::vec3 hit = (glm::dot(c, d) - std::sqrt(disc)) * d;
        const glm::vec3 col = glm::clamp(shade(base, (hit - c) / f.particle_radius_m, d), 0.0f, 1.0f);
        ++cpu_px;
        cpu_sum += glm::dvec3(col) * 255.0;
      }
    ASSERT_GT(cpu_px, 1000);
    EXPECT_NEAR(static_cast<double>(gpu_px) / cpu_px, 1.0, 0.01) << "alpha " << a;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(gpu_sum[k] / gpu_px, cpu_sum[k] / cpu_px, 1.5) << "alpha " << a << " channel " << k;
    check_baseline(a == 0 ? "sphere_alpha0" : "sphere_alpha1", img);
  }
}

// A real small run (300 particles, 0.16 s, reaction on, design reading: it ignites within 0.16 s only
// there) drawn from each camera preset.
TEST(Image, SmallRunSnapshotChecksums) {
  const std::string text =
      "base = \"run01\"\n[charge]\nparticle_count = 300\n[reaction]\nrelaxation_periods = 0.5\n"
      "[contacts]\nreading = \"design\"\n"
      "[output]\nsnapshot_times_s = []\n";
  Scene scene = parse_scene({"image-small.toml", text});
  SimOptions opt;
  opt.track_ball_contacts = true;
  Simulation sim(scene, opt);
  ImpactLog impacts(scene.impact_gap_m);
  OnlineReaction reaction(ReactionParams::from(scene), scene.particle_count, scene.particle_radius_m(), scene.seed);
  const long steps = std::lround(0.16 / scene.dt_s);
  while (sim.step_index() < steps) {
    sim.step();
    impacts.after_step(sim);
    reaction.after_step(sim, &impacts);
  }
  ASSERT_TRUE(reaction.ignited());
  const FrameRecord fr = capture_frame(sim);
  FrameData f;
  f.centres = fr.xyz;
  f.ball_centre = fr.ball;
  f.t_s = sim.time_s();
  f.period_s = scene.period_s();
  f.particle_radius_m = static_cast<float>(scene.particle_radius_m());
  f.ball_radius_m = static_cast<float>(scene.ball_radius_m());
  const auto al = reaction.result().alphas(sim.time_s());
  f.scalar.assign(al.begin(), al.end());
  int reacting = 0;
  for (double a : al) reacting += a > 0.05;
  EXPECT_GT(reacting, 0) << "the snapshot should show some conversion";
  for (auto [cam, name] : {std::pair{CameraPreset::Side, "run_side"}, std::pair{CameraPreset::Oblique, "run_oblique"},
                           std::pair{CameraPreset::Axial, "run_axial"}}) {
    Renderer r(context(), small(cam));
    check_baseline(name, Image{320, 180, r.render(f)});
  }
}

// The MP4 by its properties, and one decoded frame against its source image.
TEST(Image, VideoPropertiesAndDecodedFrame) {
  if (!video_supported()) GTEST_SKIP() << "built without FFmpeg";
  auto s = small(CameraPreset::Oblique);
  Renderer r(context(), s);
  VideoSettings vs;
  vs.width_px = 320;
  vs.height_px = 180;
  vs.frame_rate_hz = 25;
  vs.encoder_threads = 1;
  const fs::path path = scratch_path("millviz_image_test.mp4");
  fs::remove(path);
  std::vector<Image> src;
  {
    auto w = open_video(path, vs);
    for (int k = 0; k < 12; ++k) {
      FrameData f = one_sphere(k / 11.0f);
      f.centres = {0.02f * (k / 11.0f - 0.5f), 0.0f, 0.0f};
      f.ball_centre = {-0.015f, 0.0f, 0.0f};
      f.ball_radius_m = 6.2e-3f;
      f.t_s = k * 1e-3;
      src.push_back(Image{320, 180, r.render(f)});
      w->add_frame(src.back().rgba);
    }
    EXPECT_FALSE(fs::exists(path)) << "nothing may appear at the final path before finish()";
    w->finish();
  }
  const VideoInfo info = probe_video(path);
  EXPECT_EQ(info.codec, "h264");
  EXPECT_EQ(info.pixel_format, "yuv420p");
  EXPECT_EQ(info.colour_space, "bt709");
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 180);
  EXPECT_EQ(info.frame_count, 12);
  EXPECT_NEAR(info.frame_rate_hz, 25.0, 1e-9);
  EXPECT_NEAR(info.duration_s, 12 / 25.0, 0.5 / 25);
  const Image dec = decode_video_frame(path, 6);
  const auto d = compare_images(dec, src[6], 255);
  std::cout << "decoded frame 6 vs its source: PSNR " << d.psnr_db << " dB\n";
  EXPECT_GE(d.psnr_db, 35.0);
  if (!::testing::Test::HasFailure()) fs::remove(path);
}

// Figures 2-6 drawn from a small real run (1000 particles, fast reaction, design reading: it spreads
// within 0.12 s only there) standing in for every run a
// figure names: PNG checksums under the pinned configuration (tolerance when cairo or the GL renderer
// differ), and the CSVs of the plotted data bit for bit.
TEST(Image, FigureChecksumsOnASmallRun) {
  context();  // pins the renderer configuration before figure 2 creates its context
  const Scene scene = parse_scene({"figures-small.toml",
                                   "base = \"run01\"\n[charge]\nparticle_count = 1000\n[reaction]\nrelaxation_periods = 0.5\n"
                                   "rate_constant_per_s = 2000\nalpha_min = 0.05\n[contacts]\nreading = \"design\"\n[output]\nsnapshot_times_s = [0.0, 0.1]\n"
                                   "histogram_times_s = [0.05, 0.06, 0.07]\n"});
  TrajectoryNeeds needs;
  needs.thresholds_m = {scene.ignition_gap_m};
  needs.t_relax_s = 0.5 * scene.period_s();
  for (double t : {0.0, 0.1, 0.05, 0.06, 0.07}) needs.snapshot_steps.push_back(std::lround(t / scene.dt_s));
  Trajectory tr(scene, needs, 1);
  tr.extend(std::lround(0.12 / scene.dt_s));
  const auto rep = replay_reaction(tr, ReactionParams::from(scene), scene.dt_s, scene.seed);
  ASSERT_GT(rep.result.ignited_count(), 50);
  const fs::path dir = scratch_path("millviz_fig_test");
  fs::remove_all(dir);
  fs::create_directories(dir / "snapshots");
  RunData d;
  d.scene = scene;
  d.dir = dir;
  d.t_ig = rep.result.t_ig;
  d.ignited = rep.result.ignited_count();  // as load_run counts it
  for (long st : {0L, 20000L}) {
    const auto al = rep.result.alphas(st * scene.dt_s);
    std::ofstream(dir / run_files::snapshot(st)) << vtk_snapshot(scene, tr.snapshots().at(st), &al);
  }
  for (int k = 0; k <= 120; ++k) {
    d.ac_t.push_back(k * 1e-3);
    d.ac.push_back(rep.result.alpha_cum(k * 1e-3));
    if (d.t05_s < 0 && d.ac.back() >= 0.5) d.t05_s = d.ac_t.back();
  }
  for (double t : {0.05, 0.06, 0.07}) {
    const auto h = x_histogram(scene, tr.snapshots().at(std::lround(t / scene.dt_s)), scene.histogram_bin_m);
    RunData::Hist hh{h.t_s, {}, {}};
    for (std::size_t b = 0; b < h.counts.size(); ++b) {
      hh.x_m.push_back(h.x_lo_m + (b + 0.5) * h.bin_m);
      hh.f_per_m.push_back(static_cast<double>(h.counts[b]) / scene.particle_count / h.bin_m);
    }
    d.hists.push_back(hh);
  }
  std::map<std::string, RunData> runs;
  for (const char* n : {"run01", "run02", "run04", "run05", "run06", "run09", "run10", "run13", "run16"}) {
    runs[n] = d;
    runs[n].name = n;
  }
  const std::string cairo = cairo_version_string();
  for (int f = 2; f <= 6; ++f) {
    SCOPED_TRACE("figure " + std::to_string(f));
    const FigureOutput out = make_figure(f, runs, dir);
    const std::string pdf_name = "fig" + std::to_string(f) + ".pdf";
    EXPECT_NE(std::find(out.files.begin(), out.files.end(), pdf_name), out.files.end()) << pdf_name << " not listed";
    const fs::path png = dir / ("fig" + std::to_string(f) + ".png"), csv = dir / ("fig" + std::to_string(f) + ".csv");
    std::ifstream c(csv, std::ios::binary);
    const std::string csv_text((std::istreambuf_iterator<char>(c)), std::istreambuf_iterator<char>());
    const fs::path json_path = kDir / "baselines.json";
    nlohmann::ordered_json base = nlohmann::ordered_json::parse(std::ifstream(json_path));
    const std::string key = "figure" + std::to_string(f) + "_csv";
    if (regenerating()) {
      base[key] = {{"sha256", sha256_hex(csv_text)}};
      std::ofstream(json_path) << base.dump(2) << "\n";
    } else {
      ASSERT_TRUE(base.contains(key)) << "no baseline for " << key;
      EXPECT_EQ(sha256_hex(csv_text), base[key]["sha256"].get<std::string>()) << csv << ": plotted data changed";
    }
    // the PNG: same renderer and cairo as the baseline -> checksum of the pixels, else tolerance
    Image img = read_png(png);
    check_baseline("figure" + std::to_string(f), img, "cairo " + cairo);
    check_pdf(dir / pdf_name, img.width, img.height);
    check_svg(dir / ("fig" + std::to_string(f) + ".svg"), f == 2 ? 2 : 10);  // figure 2: the panel titles
  }
  {  // the PDF's bytes do not depend on the day (a fixed creation date) nor on the run (two writes, same bytes)
    auto bytes = [&] {
      std::ifstream in(dir / "fig3.pdf", std::ios::binary);
      return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    };
    const std::string first = bytes();
    EXPECT_NE(first.find("/CreationDate (20200101000000"), std::string::npos) << "fig3.pdf: not the fixed creation date";
    make_figure(3, runs, dir);
    EXPECT_EQ(sha256_hex(bytes()), sha256_hex(first)) << "fig3.pdf differs between two writes";
  }
  // Figure 6 over three seeds (seed k: every ignition delayed by k * 10 ms): the band's median is the
  // middle seed's alpha_cum (Eq. 3 from its ignition times), and q05 <= median <= q95 on every row.
  std::map<std::string, std::vector<RunData>> seeds;
  for (const auto& [n, r] : runs)
    for (int k = 0; k < 3; ++k) {
      RunData v = r;
      for (double& t : v.t_ig) t += 0.01 * k;
      seeds[n].push_back(v);
    }
  make_band_figure(6, seeds, dir);
  const Image band = read_png(dir / "fig6_seeds.png");
  check_pdf(dir / "fig6_seeds.pdf", band.width, band.height);
  std::ifstream bc(dir / "fig6_seeds.csv");
  std::string line;
  std::getline(bc, line);
  EXPECT_EQ(line, "panel,series,t_s,median,q05,q95,seeds");
  int rows = 0, checked = 0;
  while (std::getline(bc, line)) {
    std::vector<std::string> c;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) c.push_back(x);
    ASSERT_GE(c.size(), 6u) << line;
    ++rows;
    if (c[3].empty()) continue;
    const double t = std::stod(c[2]), med = std::stod(c[3]), lo = std::stod(c[4]), hi = std::stod(c[5]);
    EXPECT_LE(lo, med + 1e-15) << line;
    EXPECT_LE(med, hi + 1e-15) << line;
    if (c[0] == "a" && c[1] == "run01" && t <= runs["run01"].ac_t.back()) {
      const RunData& mid = seeds["run01"][1];
      double sum = 0;
      for (double ti : mid.t_ig)
        if (std::isfinite(ti)) sum += jmak_alpha(mid.scene.rate_constant_per_s, mid.scene.avrami_exponent, t - ti);
      EXPECT_NEAR(med, sum / mid.scene.particle_count, 1e-12) << "t = " << t;
      ++checked;
    }
  }
  EXPECT_GT(rows, 1000);
  EXPECT_GT(checked, 100);
  fs::remove_all(dir);
}

// The fallback comparison itself, on broken variants of a real reference image (the 300-particle run
// from the side): unchanged it passes; every channel shifted by +1 level, or five particle-sized discs
// recoloured from alpha = 0 to alpha = 1, it must fail, and by the check meant to catch each.
TEST(ImageTolerance, FallbackRejectsUniformShiftAndRecolouredParticles) {
  const Image ref = read_png(kDir / "ref" / "run_side.png");
  const int W = ref.width, H = ref.height;
  ASSERT_EQ(fallback_failures(fallback_metrics(ref, ref)), "") << "the reference must pass against itself";

  Image shifted = ref;
  for (std::size_t i = 0; i < shifted.rgba.size(); ++i)
    if (i % 4 != 3) shifted.rgba[i] = static_cast<std::uint8_t>(std::min(255, shifted.rgba[i] + 1));
  const FallbackMetrics ms = fallback_metrics(shifted, ref);
  std::cout << "shift +1: within +-2 " << ms.share_within2 << ", PSNR " << ms.psnr_db << " dB, mean difference "
            << ms.mean_diff[0] << " " << ms.mean_diff[1] << " " << ms.mean_diff[2] << ", largest block "
            << ms.max_block_mad << "\n";
  const std::string ws = fallback_failures(ms);
  EXPECT_NE(ws.find("mean difference"), std::string::npos) << "a uniform +1 shift must fail the mean check: " << ws;

  // Particle pixels: bluish (the colour map's alpha = 0 end) inside the vial, away from the colour bar;
  // five of them at least 24 pixels apart, each recoloured as a disc of radius 1.5 px (9 pixels, the
  // width of a particle in this 320 x 180 view) with the alpha = 1 colour.
  std::vector<std::pair<int, int>> picked;
  for (int y = 0; y < H && picked.size() < 5; ++y)
    for (int x = 40; x < 250 && picked.size() < 5; ++x) {
      const std::uint8_t* p = &ref.rgba[4 * (static_cast<std::size_t>(y) * W + x)];
      if (p[2] < p[0] + 40) continue;
      bool far = true;
      for (auto [px, py] : picked) far = far && std::hypot(px - x, py - y) >= 24;
      if (far) picked.emplace_back(x, y);
    }
  ASSERT_EQ(picked.size(), 5u) << "the reference shows too few particles";
  const auto red = conversion_colour(1.0);
  Image discs = ref;
  int changed = 0;
  for (auto [cx, cy] : picked)
    for (int y = cy - 2; y <= cy + 2; ++y)
      for (int x = cx - 2; x <= cx + 2; ++x) {
        if (x < 0 || y < 0 || x >= W || y >= H || (x - cx) * (x - cx) + (y - cy) * (y - cy) > 2.25) continue;
        std::uint8_t* p = &discs.rgba[4 * (static_cast<std::size_t>(y) * W + x)];
        for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(std::lround(red[c] * 255));
        ++changed;
      }
  const FallbackMetrics md = fallback_metrics(discs, ref);
  std::cout << "5 recoloured discs (" << changed << " pixels): within +-2 " << md.share_within2 << ", PSNR "
            << md.psnr_db << " dB, mean difference " << md.mean_diff[0] << " " << md.mean_diff[1] << " "
            << md.mean_diff[2] << ", largest block " << md.max_block_mad << "\n";
  const std::string wd = fallback_failures(md);
  EXPECT_NE(wd.find("block"), std::string::npos) << "five recoloured particles must fail the block check: " << wd;
}

// ---- plots (figures/plot.cpp): text as text with real symbols, legends off the data, clear refusals ----

// A fresh scratch folder and a one-panel figure of a single column (8.5 x 6 cm) for the plot tests.
fs::path plot_scratch(const std::string& name, Figure& f) {
  const fs::path dir = scratch_path(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  f.width_cm = kSingleColumnCm, f.height_cm = 6;
  return dir;
}

// "α" and a subscript in a label: a Pango glyph in the PNG's raster, a <text> with a <tspan> in the SVG,
// and extractable text in the PDF.
TEST(Plot, GreekLabelIsTextInEveryFormat) {
  Figure f;
  const fs::path dir = plot_scratch("millviz_plot_greek", f);
  Panel p;
  p.xlabel = "t [s]", p.ylabel = "\u03b1<sub>cum</sub> [\u2013]";
  p.series.push_back({"d<sub>ig</sub> = 7\u00d710<sup>\u22124</sup> m", {0, 1, 2}, {0, 0.5, 1}});
  f.panels = {p};
  write_figure(f, dir / "greek");
  const std::string svg = slurp(dir / "greek.svg");
  EXPECT_NE(svg.find(">\u03b1<tspan font-size=\"5.6\" dy=\"1.76\">cum</tspan>"), std::string::npos) << svg.substr(0, 4000);
  EXPECT_NE(svg.find("<tspan font-size=\"4.9\" dy=\"-2.66\">\u22124</tspan>"), std::string::npos);  // 7 pt legend
  const fs::path txt = dir / "greek.txt";
  ASSERT_EQ(std::system(("pdftotext '" + (dir / "greek.pdf").string() + "' '" + txt.string() + "'").c_str()), 0);
  EXPECT_NE(slurp(txt).find("\u03b1"), std::string::npos) << "the PDF's text has no \u03b1: " << slurp(txt);
  const Image png = read_png(dir / "greek.png");
  EXPECT_EQ(png.width, 1004);  // 8.5 cm at 300 ppi
  check_pdf(dir / "greek.pdf", png.width, png.height);
  fs::remove_all(dir);
}

// The SVG position of a legend label [pt] (its <text> element's x and y).
std::pair<double, double> svg_text_at(const std::string& svg, const std::string& text) {
  const std::size_t e = svg.find(">" + text + "</text>");
  if (e == std::string::npos) return {-1, -1};
  const std::size_t s = svg.rfind("<text ", e);
  double x = -1, y = -1;
  std::sscanf(svg.c_str() + s, "<text x=\"%lf\" y=\"%lf\"", &x, &y);
  return {x, y};
}

// A curve along the top of the axes' left half: the legend does not go top left (its default) but to
// a free corner; a panel with no free corner puts it below the axes.
TEST(Plot, LegendGoesWhereNoDataIs) {
  Figure f;
  const fs::path dir = plot_scratch("millviz_plot_legend", f);
  Panel p;
  p.xlabel = "x", p.ylabel = "y", p.xmin = 0, p.xmax = 1, p.ymin = 0, p.ymax = 1;
  p.series.push_back({"upper left", {0, 0.1, 0.2, 0.3, 0.4, 0.5}, {0.98, 0.95, 0.97, 0.95, 0.97, 0.95}});
  f.panels = {p};
  write_figure(f, dir / "a");
  const auto [x, y] = svg_text_at(slurp(dir / "a.svg"), "upper left");
  ASSERT_GE(x, 0) << "no legend text";
  const double w = kSingleColumnCm / 2.54 * 72;
  EXPECT_GT(x, 0.5 * w) << "the legend sits on the curve at the upper left";
  // every corner taken: a curve through all four
  f.panels[0].series[0] = {"everywhere", {0, 0.02, 0.98, 1, 1, 0.98, 0.02, 0}, {0.02, 0.98, 0.98, 0.02, 0.98, 0.02, 0.02, 0.98}};
  write_figure(f, dir / "b");
  const auto [bx, by] = svg_text_at(slurp(dir / "b.svg"), "everywhere");
  const auto [lx, ly] = svg_text_at(slurp(dir / "b.svg"), "x");  // the x axis label
  ASSERT_GE(by, 0);
  EXPECT_GT(by, ly) << "a legend with no free corner goes below the axes, under the x label";
  fs::remove_all(dir);
}

TEST(Plot, RefusesBadMarkupAndAnImageBelow300Ppi) {
  const fs::path dir = scratch_path("millviz_plot_refuse");
  fs::create_directories(dir);
  Figure f;
  Panel p;
  p.xlabel = "a < b";  // not markup: must be escaped
  f.panels = {p};
  try {
    write_figure(f, dir / "bad");
    ADD_FAILURE() << "unescaped < accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a < b"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "bad.png")) << "a refused figure left a file";
  f.panels[0].xlabel = markup_escape("a < b");
  EXPECT_NO_THROW(write_figure(f, dir / "ok"));
  // a 200-pixel image across half a double column (8.6 cm): 59 ppi
  write_png(dir / "small.png", Image{200, 100, std::vector<std::uint8_t>(200 * 100 * 4, 255)});
  Figure g;
  g.cols = 2;
  g.panels = {Panel{}, Panel{}};
  g.panels[0].image_png = (dir / "small.png").string();
  try {
    write_figure(g, dir / "lowres");
    ADD_FAILURE() << "a 59 ppi render accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ppi"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Overlay, ScaleBarIsARoundLengthUpToASixthOfTheWidth) {
  EXPECT_DOUBLE_EQ(scale_bar_length_m(13300, 1280), 1e-2);  // 1280/6 px = 16 mm at 13.3 px/mm -> 10 mm
  EXPECT_DOUBLE_EQ(scale_bar_length_m(13300, 700), 5e-3);   // 8.8 mm -> 5 mm
  EXPECT_DOUBLE_EQ(scale_bar_length_m(1e6, 1280), 2e-4);    // 213 um -> 200 um
  EXPECT_EQ(scale_bar_length_m(0, 1280), 0);
}
