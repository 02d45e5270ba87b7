// RGB rasters and PNG output (png_image.h).
#include "cagebake/verify/png_image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

// 5x7 glyphs, one byte per row, bit 4 = leftmost column.
struct Glyph {
  char c;
  std::uint8_t rows[7];
};
constexpr Glyph kFont[] = {
    {'0', {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e}}, {'1', {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'2', {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f}}, {'3', {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e}},
    {'4', {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02}}, {'5', {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e}},
    {'6', {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e}}, {'7', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e}}, {'9', {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c}},
    {'+', {0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00}}, {'-', {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c}}, {'e', {0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e}},
    {'x', {0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11}}, {'=', {0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00}},
};

const Glyph* glyphOf(char c) {
  for (const Glyph& g : kFont)
    if (g.c == c) return &g;
  return nullptr;
}

}  // namespace

RgbImage::RgbImage(int w, int h, Rgb fill) : width(w), height(h), pixels(std::size_t(w) * std::size_t(h) * 3) {
  for (std::size_t p = 0; p < pixels.size(); p += 3) std::copy(fill.begin(), fill.end(), pixels.begin() + std::ptrdiff_t(p));
}

void RgbImage::set(int x, int y, Rgb c) {
  if (!contains(x, y)) return;
  std::uint8_t* p = &pixels[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3];
  p[0] = c[0], p[1] = c[1], p[2] = c[2];
}

Rgb RgbImage::get(int x, int y) const {
  const std::uint8_t* p = &pixels[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3];
  return {p[0], p[1], p[2]};
}

void RgbImage::blend(int x, int y, Rgb c, double alpha) {
  if (!contains(x, y) || !(alpha > 0.0)) return;
  alpha = std::min(alpha, 1.0);
  const Rgb old = get(x, y);
  Rgb mixed;
  for (int k = 0; k < 3; ++k) mixed[k] = std::uint8_t(std::lround(old[k] + alpha * (double(c[k]) - old[k])));
  set(x, y, mixed);
}

void RgbImage::fillRect(int x0, int y0, int x1, int y1, Rgb c) {
  for (int y = std::max(0, y0); y < std::min(height, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(width, x1); ++x) set(x, y, c);
}

void RgbImage::line(double xa, double ya, double xb, double yb, Rgb c, double w) {
  const double r = 0.5 * w + 1.0;
  const int x0 = int(std::floor(std::min(xa, xb) - r)), x1 = int(std::ceil(std::max(xa, xb) + r));
  const int y0 = int(std::floor(std::min(ya, yb) - r)), y1 = int(std::ceil(std::max(ya, yb) + r));
  const double dx = xb - xa, dy = yb - ya, len2 = dx * dx + dy * dy;
  for (int y = std::max(0, y0); y <= std::min(height - 1, y1); ++y)
    for (int x = std::max(0, x0); x <= std::min(width - 1, x1); ++x) {
      const double px = x + 0.5, py = y + 0.5;  // pixel centre
      double t = len2 > 0.0 ? ((px - xa) * dx + (py - ya) * dy) / len2 : 0.0;
      t = std::clamp(t, 0.0, 1.0);
      const double ex = xa + t * dx - px, ey = ya + t * dy - py;
      const double d = std::sqrt(ex * ex + ey * ey);
      blend(x, y, c, std::clamp(0.5 * w + 0.5 - d, 0.0, 1.0));
    }
}

void RgbImage::text(int x, int y, const std::string& s, Rgb c, int scale) {
  for (std::size_t k = 0; k < s.size(); ++k) {
    const Glyph* g = glyphOf(s[k]);
    if (!g) continue;
    const int left = x + int(k) * 6 * scale;
    for (int row = 0; row < 7; ++row)
      for (int col = 0; col < 5; ++col)
        if (g->rows[row] & (0x10 >> col)) fillRect(left + col * scale, y + row * scale, left + (col + 1) * scale, y + (row + 1) * scale, c);
  }
}

void writePng(const std::string& path, const RgbImage& image) {
  AtomicOutput out(path);
  std::FILE* f = std::fopen(out.temporaryPath().c_str(), "wb");
  if (!f) throw Error(ExitCode::CannotCreate, path, "cannot create the picture");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  volatile bool ok = png && info;
  // libpng reports errors by longjmp: nothing with a destructor may live between here and the
  // end of the writing block.
  if (ok && setjmp(png_jmpbuf(png)) == 0) {
    png_init_io(png, f);
    png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < image.height; ++y)
      png_write_row(png, const_cast<png_bytep>(&image.pixels[std::size_t(y) * std::size_t(image.width) * 3]));
    png_write_end(png, nullptr);
  } else {
    ok = false;
  }
  png_destroy_write_struct(png ? &png : nullptr, info ? &info : nullptr);
  if (std::fclose(f) != 0) ok = false;
  if (!ok) throw Error(ExitCode::CannotCreate, path, "cannot write the picture");
  out.commit();
}

}  // namespace cagebake
