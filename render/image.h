// PNG encoding through stb_image_write, and decoding through stb_image (for reference-image comparisons).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace millviz {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // rows top to bottom
};

std::string encode_png(const Image& img);             // PNG file contents
void write_png(const std::filesystem::path& p, const Image& img);  // atomic (temporary file, then rename)
Image read_png(const std::filesystem::path& p);        // throws RenderError naming the file
// An image file's width and height [px] from its header, without decoding it; false when unreadable.
bool image_size(const std::filesystem::path& p, int& width, int& height);

// Comparison of two images of the same size: share of pixels whose every channel is within `tol`, and
// PSNR [dB] over the RGB channels (infinite when identical).
struct ImageDiff {
  double share_within = 0;
  double psnr_db = 0;
};
ImageDiff compare_images(const Image& a, const Image& b, int tol);

}  // namespace millviz
