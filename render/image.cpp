#include "image.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <cmath>
#include <limits>

#include "gl_context.h"
#include "io.h"

namespace millviz {

std::string encode_png(const Image& img) {
  std::string out;
  auto sink = [](void* ctx, void* data, int size) { static_cast<std::string*>(ctx)->append(static_cast<char*>(data), size); };
  if (!stbi_write_png_to_func(sink, &out, img.width, img.height, 4, img.rgba.data(), img.width * 4))
    throw RenderError("PNG encoding failed");
  return out;
}

void write_png(const std::filesystem::path& p, const Image& img) { write_file_atomic(p, encode_png(img)); }

bool image_size(const std::filesystem::path& p, int& width, int& height) {
  int comp = 0;
  return stbi_info(p.string().c_str(), &width, &height, &comp) != 0;
}

Image read_png(const std::filesystem::path& p) {
  Image img;
  int comp = 0;
  unsigned char* data = stbi_load(p.string().c_str(), &img.width, &img.height, &comp, 4);
  if (!data) throw RenderError(p.string() + ": cannot read PNG (" + stbi_failure_reason() + ")");
  img.rgba.assign(data, data + static_cast<std::size_t>(img.width) * img.height * 4);
  stbi_image_free(data);
  return img;
}

ImageDiff compare_images(const Image& a, const Image& b, int tol) {
  ImageDiff d;
  if (a.width != b.width || a.height != b.height) return d;
  const std::size_t px = static_cast<std::size_t>(a.width) * a.height;
  std::size_t within = 0;
  double se = 0;
  for (std::size_t i = 0; i < px; ++i) {
    bool ok = true;
    for (int c = 0; c < 4; ++c) {
      const int e = static_cast<int>(a.rgba[4 * i + c]) - static_cast<int>(b.rgba[4 * i + c]);
      if (std::abs(e) > tol) ok = false;
      if (c < 3) se += static_cast<double>(e) * e;
    }
    within += ok;
  }
  d.share_within = static_cast<double>(within) / static_cast<double>(px);
  const double mse = se / (3.0 * static_cast<double>(px));
  d.psnr_db = mse == 0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(255.0 * 255.0 / mse);
  return d;
}

}  // namespace millviz
