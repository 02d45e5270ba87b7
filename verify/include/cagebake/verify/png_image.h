// RgbImage: an 8-bit RGB raster, and writing it as PNG (libpng) for the verify report.
//
//   RgbImage img(320, 240, {255, 255, 255});
//   img.set(x, y, {255, 0, 0});        // x right, y down, (0, 0) the top-left pixel
//   writePng("dir/picture.png", img);  // atomic (grids/atomic_file.h)
//
// The file is deterministic: the same pixels give the same bytes (no time or text chunks).
// Errors: Error(CannotCreate, path, ...) when the file cannot be written.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cagebake {

using Rgb = std::array<std::uint8_t, 3>;

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // height rows of width x (r, g, b), top row first

  RgbImage() = default;
  RgbImage(int w, int h, Rgb fill);
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  void set(int x, int y, Rgb c);
  Rgb get(int x, int y) const;
  // c blended over the pixel with opacity alpha in [0, 1].
  void blend(int x, int y, Rgb c, double alpha);
  void fillRect(int x0, int y0, int x1, int y1, Rgb c);  // [x0, x1) x [y0, y1), clipped
  // An anti-aliased line of the given width (pixels) between two points in pixel units
  // (pixel (x, y) covers [x, x+1) x [y, y+1)).
  void line(double xa, double ya, double xb, double yb, Rgb c, double width = 1.5);
  // Text in a built-in 5x7 pixel font (digits, '+', '-', '.', 'e', 'x', '=', and ' '; other
  // characters are drawn as blanks), `scale` pixels per font pixel, top-left corner at (x, y).
  void text(int x, int y, const std::string& s, Rgb c, int scale = 1);
  static int textWidth(const std::string& s, int scale = 1) { return int(s.size()) * 6 * scale; }
};

void writePng(const std::string& path, const RgbImage& image);

}  // namespace cagebake
