// The verify report: slices, colour scale, histogram, index.html (bake_report.h).
#include "cagebake/verify/bake_report.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <locale>
#include <sstream>

#include "cagebake/bake/mean_value.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/number_text.h"

namespace cagebake {
namespace {

constexpr Rgb kOutside = {232, 232, 232};
constexpr Rgb kBlack = {0, 0, 0};
constexpr Rgb kWhite = {255, 255, 255};

double component(const Vec3& p, int a) { return a == 0 ? p.x : (a == 1 ? p.y : p.z); }

Rgb mix(Rgb a, Rgb b, double t) {
  Rgb c;
  for (int k = 0; k < 3; ++k) c[k] = std::uint8_t(std::lround(a[k] + t * (double(b[k]) - a[k])));
  return c;
}

// Piecewise-linear through evenly spaced anchors, t in [0, 1].
template <std::size_t N>
Rgb ramp(const Rgb (&anchors)[N], double t) {
  t = std::clamp(t, 0.0, 1.0) * double(N - 1);
  const std::size_t k = std::min<std::size_t>(N - 2, std::size_t(t));
  return mix(anchors[k], anchors[k + 1], t - double(k));
}

constexpr Rgb kViridis[] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
constexpr Rgb kReds[] = {{252, 187, 161}, {239, 59, 44}, {103, 0, 13}};

std::string shortNumber(double v) {
  return formatDouble(v, 3);  // %.3g in the C locale, whatever the process's
}

std::string html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Smallest 1, 2 or 5 x 10^k >= x.
double niceCeiling(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= x * (1 - 1e-12)) return m * p;
  return 10.0 * p;
}

struct SliceFrame {
  int scale = 1;
  int width = 0, height = 0;  // pixels
};

SliceFrame frameOf(const WeightSlice& s) {
  SliceFrame f;
  f.scale = std::clamp(360 / std::max(1, std::max(s.width, s.height)), 1, 16);
  f.width = s.width * f.scale;
  f.height = s.height * f.scale;
  return f;
}

// A dark line on the pixel edge between two interior samples of different levels.
void drawLevelOutlines(const WeightSlice& s, const SliceFrame& f, RgbImage& img) {
  const auto levelAt = [&](int u, int v) { return s.level[std::size_t(v) * std::size_t(s.width) + std::size_t(u)]; };
  constexpr Rgb kLine = {20, 20, 20};
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      const int a = levelAt(u, v);
      if (a < 0) continue;
      const int x0 = u * f.scale, y0 = (s.height - 1 - v) * f.scale;
      if (u + 1 < s.width && levelAt(u + 1, v) >= 0 && levelAt(u + 1, v) != a)  // right edge
        img.fillRect(x0 + f.scale - 1, y0, x0 + f.scale + 1, y0 + f.scale, kLine);
      if (v + 1 < s.height && levelAt(u, v + 1) >= 0 && levelAt(u, v + 1) != a)  // top edge (v up)
        img.fillRect(x0, y0 - 1, x0 + f.scale, y0 + 1, kLine);
    }
}

RgbImage drawSlice(const WeightSlice& s, const std::vector<double>& values, double negativeScale, double deadZone,
                   const BakeGridTable& table, const Cage& cage) {
  const SliceFrame f = frameOf(s);
  RgbImage img(f.width, f.height, kOutside);
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      const std::size_t k = std::size_t(v) * std::size_t(s.width) + std::size_t(u);
      if (!s.inside[k]) continue;
      const int y0 = (s.height - 1 - v) * f.scale;
      img.fillRect(u * f.scale, y0, (u + 1) * f.scale, y0 + f.scale, weightColour(values[k], negativeScale, deadZone));
    }
  if (s.levels > 1) drawLevelOutlines(s, f, img);
  const auto px = [&](double u) { return (u + 0.5) * f.scale; };
  const auto py = [&](double v) { return (s.height - v - 0.5) * f.scale; };
  for (const auto& seg : s.segments) img.line(px(seg[0]), py(seg[1]), px(seg[2]), py(seg[3]), kBlack, 3.0);
  for (const auto& seg : s.segments) img.line(px(seg[0]), py(seg[1]), px(seg[2]), py(seg[3]), kWhite, 1.2);
  // The vertex: a ring.
  const BakeGridLayout& L = table.layout();
  const Vec3& c = cage.vertices[s.vertex];
  const double cx = px((component(c, s.axisU) - component(L.origin, s.axisU)) / L.voxelSize);
  const double cy = py((component(c, s.axisV) - component(L.origin, s.axisV)) / L.voxelSize);
  for (int k = 0; k < 24; ++k) {
    const double a0 = 2 * M_PI * k / 24, a1 = 2 * M_PI * (k + 1) / 24;
    img.line(cx + 6 * std::cos(a0), cy + 6 * std::sin(a0), cx + 6 * std::cos(a1), cy + 6 * std::sin(a1), kBlack, 3.0);
    img.line(cx + 6 * std::cos(a0), cy + 6 * std::sin(a0), cx + 6 * std::cos(a1), cy + 6 * std::sin(a1), {255, 0, 255}, 1.5);
  }
  return img;
}

// The samples coloured by level, the outlines and the cage's cross-section over them.
RgbImage drawLevels(const WeightSlice& s) {
  const SliceFrame f = frameOf(s);
  RgbImage img(f.width, f.height, kOutside);
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      const int level = s.level[std::size_t(v) * std::size_t(s.width) + std::size_t(u)];
      if (level < 0) continue;
      const int y0 = (s.height - 1 - v) * f.scale;
      img.fillRect(u * f.scale, y0, (u + 1) * f.scale, y0 + f.scale, levelColour(level, s.levels));
    }
  drawLevelOutlines(s, f, img);
  const auto px = [&](double u) { return (u + 0.5) * f.scale; };
  const auto py = [&](double v) { return (s.height - v - 0.5) * f.scale; };
  for (const auto& seg : s.segments) img.line(px(seg[0]), py(seg[1]), px(seg[2]), py(seg[3]), kBlack, 3.0);
  for (const auto& seg : s.segments) img.line(px(seg[0]), py(seg[1]), px(seg[2]), py(seg[3]), kWhite, 1.2);
  return img;
}

RgbImage drawColourBar(double negativeScale, double deadZone) {
  const int width = 480, height = 46, left = 20, right = 20, barTop = 4, barHeight = 18;
  const int inner = width - left - right, negative = inner / 4;
  RgbImage img(width, height, kWhite);
  for (int x = 0; x < inner; ++x) {
    const double w = x < negative ? -negativeScale * (1.0 - (x + 0.5) / negative)
                                  : (x - negative + 0.5) / double(inner - negative);
    img.fillRect(left + x, barTop, left + x + 1, barTop + barHeight, weightColour(w, negativeScale, deadZone));
  }
  const auto tick = [&](int x, const std::string& label) {
    img.fillRect(x, barTop + barHeight, x + 1, barTop + barHeight + 4, kBlack);
    const int tw = RgbImage::textWidth(label, 2);
    img.text(std::clamp(x - tw / 2, 0, width - tw), barTop + barHeight + 6, label, kBlack, 2);
  };
  tick(left, "-" + shortNumber(negativeScale));
  tick(left + negative, "0");
  tick(left + negative + (inner - negative) / 2, "0.5");
  tick(left + inner - 1, "1");
  return img;
}

// Histogram of log10(error), 4 bins per decade.
RgbImage drawHistogram(const std::vector<double>& errors, double threshold, int& zeros, int& firstDecade, int& lastDecade,
                       std::size_t& tallest) {
  zeros = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (double e : errors) {
    if (!(e > 0.0)) {
      ++zeros;
      continue;
    }
    lo = std::min(lo, e);
    hi = std::max(hi, e);
  }
  firstDecade = std::isfinite(lo) ? std::max(-17, int(std::floor(std::log10(lo)))) : -12;
  lastDecade = std::max(hi > 0 ? int(std::ceil(std::log10(hi))) : firstDecade + 1,
                        threshold > 0 ? int(std::ceil(std::log10(threshold))) + 1 : firstDecade + 1);
  lastDecade = std::max(lastDecade, firstDecade + 1);
  const int binsPerDecade = 4, bins = (lastDecade - firstDecade) * binsPerDecade;
  std::vector<std::size_t> count(std::size_t(bins), 0);
  for (double e : errors) {
    if (!(e > 0.0)) continue;
    const int b = std::clamp(int(std::floor((std::log10(e) - firstDecade) * binsPerDecade)), 0, bins - 1);
    ++count[std::size_t(b)];
  }
  if (zeros > 0) count[0] += std::size_t(zeros);
  tallest = 1;
  for (std::size_t c : count) tallest = std::max(tallest, c);

  const int width = 720, height = 280, left = 70, right = 20, top = 16, bottom = 40;
  const int plotW = width - left - right, plotH = height - top - bottom;
  RgbImage img(width, height, kWhite);
  const auto xOf = [&](double decade) { return left + int(std::lround((decade - firstDecade) / (lastDecade - firstDecade) * plotW)); };
  for (int b = 0; b < bins; ++b) {
    const int x0 = xOf(firstDecade + double(b) / binsPerDecade), x1 = xOf(firstDecade + double(b + 1) / binsPerDecade);
    const int h = count[std::size_t(b)] ? std::max(1, int(std::lround(double(count[std::size_t(b)]) / double(tallest) * plotH))) : 0;
    img.fillRect(x0 + 1, top + plotH - h, x1, top + plotH, {70, 110, 180});
  }
  img.fillRect(left, top + plotH, left + plotW, top + plotH + 1, kBlack);   // x axis
  img.fillRect(left - 1, top, left, top + plotH + 1, kBlack);               // y axis
  for (int d = firstDecade; d <= lastDecade; ++d) {
    const int x = xOf(d);
    img.fillRect(x, top + plotH, x + 1, top + plotH + 5, kBlack);
    const std::string label = "1e" + std::to_string(d);
    const int tw = RgbImage::textWidth(label, 2);
    img.text(std::clamp(x - tw / 2, 0, width - tw), top + plotH + 10, label, kBlack, 2);
  }
  const std::string maxLabel = std::to_string(tallest);
  img.text(std::max(0, left - 8 - RgbImage::textWidth(maxLabel, 2)), top, maxLabel, kBlack, 2);
  img.fillRect(left - 5, top, left - 1, top + 1, kBlack);
  img.text(std::max(0, left - 8 - RgbImage::textWidth("0", 2)), top + plotH - 14, "0", kBlack, 2);
  if (threshold > 0) {
    const double d = std::log10(threshold);
    const int x = xOf(d);
    img.fillRect(x - 1, top, x + 1, top + plotH, {200, 20, 20});
  }
  return img;
}

// True when it created the directory.
bool makeDirectory(const std::string& dir) {
  struct stat st {};
  if (stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw Error(ExitCode::CannotCreate, dir, "cannot write the report: not a directory");
    return false;
  }
  if (mkdir(dir.c_str(), 0777) != 0)
    throw Error(ExitCode::CannotCreate, dir, std::string("cannot create the report directory: ") + std::strerror(errno));
  return true;
}

void writeText(const std::string& path, const std::string& text) {
  writeFileAtomically(path, text, "cannot write the report");
}

std::string vertexName(std::size_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "w%03zu", v);
  return buf;
}

const char* kAxisNames[] = {"x", "y", "z"};

}  // namespace

Rgb levelColour(int level, int levels) {
  // Warm (fine) to cool (coarse), distinct from the weights' viridis.
  static constexpr Rgb kLevels[] = {{253, 174, 97}, {255, 255, 191}, {171, 217, 233}, {44, 123, 182}, {60, 60, 140}};
  if (levels <= 1) return kLevels[0];
  return ramp(kLevels, double(level) / double(levels - 1));
}

Rgb weightColour(double w, double negativeScale, double deadZone) {
  if (!std::isfinite(w)) return {255, 0, 255};
  if (w < -deadZone) return ramp(kReds, -w / negativeScale);
  return ramp(kViridis, std::max(0.0, w));
}

namespace {
void fillPlane(const BakeGridTable& t, const Cage& cage, WeightSlice& s, bool withValues);
}  // namespace

WeightSlice makeWeightSlice(const BakeGridTable& t, const Cage& cage, std::size_t vertex) {
  const BakeGridLayout& L = t.layout();
  WeightSlice s;
  s.vertex = vertex;
  const Vec3& p = cage.vertices[vertex];
  // The sample planes within a voxel of the vertex, along each axis (the two on either side, or
  // the one through it and its two neighbours); keep the one with most stored values of w_vertex
  // at interior samples (what the picture shows), ties to the plane nearer the vertex, then to
  // the lower axis.
  std::size_t best = 0;
  int bestAxis = -1, bestIndex = 0;
  double bestDistance = 0.0;
  for (int a = 0; a < 3; ++a) {
    const int n = L.dims[std::size_t(a)];
    const double u = (component(p, a) - component(L.origin, a)) / L.voxelSize;
    const int au = a == 0 ? 1 : 0, av = a == 2 ? 1 : 2;
    for (int index = int(std::ceil(u - 1.0)); index <= int(std::floor(u + 1.0)); ++index) {
      if (index < 0 || index >= n) continue;
      const double distance = std::abs(index - u);
      std::size_t stored = 0;
      for (int v = 0; v < L.dims[std::size_t(av)]; ++v)
        for (int w = 0; w < L.dims[std::size_t(au)]; ++w) {
          std::int32_t c[3];
          c[a] = index, c[au] = w, c[av] = v;
          const std::int64_t r = t.rowAt(c[0], c[1], c[2]);
          if (r >= 0 && t.rowInside[std::size_t(r)] && t.row(r)[vertex] != 0.0f) ++stored;
        }
      if (bestAxis < 0 || stored > best || (stored == best && distance < bestDistance))
        best = stored, bestAxis = a, bestIndex = index, bestDistance = distance;
    }
  }
  if (bestAxis < 0) bestAxis = 2, bestIndex = 0;  // never: the vertex is inside the grid
  s.axis = bestAxis;
  s.index = bestIndex;
  s.axisU = bestAxis == 0 ? 1 : 0;
  s.axisV = bestAxis == 2 ? 1 : 2;
  s.storedInPlane = best;
  fillPlane(t, cage, s, true);
  return s;
}

namespace {

// The samples, levels, weights of `vertex` (withValues) and the cage's cross-section of the plane
// s.axis = s.index (s.axisU, s.axisV set).
void fillPlane(const BakeGridTable& t, const Cage& cage, WeightSlice& s, bool withValues) {
  const BakeGridLayout& L = t.layout();
  const std::size_t V = t.vertexCount;
  const std::size_t vertex = s.vertex;
  s.position = component(L.origin, s.axis) + L.voxelSize * s.index;
  s.width = L.dims[std::size_t(s.axisU)];
  s.height = L.dims[std::size_t(s.axisV)];
  const std::size_t n = std::size_t(s.width) * std::size_t(s.height);
  s.inside.assign(n, 0);
  s.bake.assign(n, 0.0);
  s.mvc.assign(n, 0.0);
  s.level.assign(n, -1);
  s.levels = t.levels();
  s.levelSamples.assign(std::size_t(s.levels), 0);
  std::vector<Vec3> points;
  std::vector<std::size_t> pixelOf;
  std::vector<double> w;
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      std::array<std::int32_t, 3> c;
      c[std::size_t(s.axis)] = s.index, c[std::size_t(s.axisU)] = u, c[std::size_t(s.axisV)] = v;
      const int level = sampleLevel(t, c, w);
      if (level < 0) continue;
      const std::size_t k = std::size_t(v) * std::size_t(s.width) + std::size_t(u);
      s.inside[k] = 1;
      s.level[k] = std::int8_t(level);
      ++s.levelSamples[std::size_t(level)];
      if (!withValues) continue;
      s.bake[k] = w[vertex];
      points.push_back(t.position(t.flatIndex(c[0], c[1], c[2])));
      pixelOf.push_back(k);
    }
  if (!points.empty()) {
    const MeanValueCoordinates mvc(cage);
    const std::vector<double> lambda = mvc.evaluate(points);
    for (std::size_t q = 0; q < points.size(); ++q) s.mvc[pixelOf[q]] = lambda[q * V + vertex];
    s.bakeMin = s.mvcMin = std::numeric_limits<double>::infinity();
    s.bakeMax = s.mvcMax = -std::numeric_limits<double>::infinity();
    for (std::size_t k : pixelOf) {
      s.bakeMin = std::min(s.bakeMin, s.bake[k]), s.bakeMax = std::max(s.bakeMax, s.bake[k]);
      s.mvcMin = std::min(s.mvcMin, s.mvc[k]), s.mvcMax = std::max(s.mvcMax, s.mvc[k]);
    }
  }
  // The cage's cross-section with the plane.
  const auto toPlane = [&](const Vec3& q) -> std::array<double, 2> {
    return {(component(q, s.axisU) - component(L.origin, s.axisU)) / L.voxelSize,
            (component(q, s.axisV) - component(L.origin, s.axisV)) / L.voxelSize};
  };
  for (const Triangle& tri : cage.triangles) {
    const Vec3* P[3] = {&cage.vertices[tri[0]], &cage.vertices[tri[1]], &cage.vertices[tri[2]]};
    double d[3];
    for (int k = 0; k < 3; ++k) d[k] = component(*P[k], s.axis) - s.position;
    if ((d[0] > 0 && d[1] > 0 && d[2] > 0) || (d[0] < 0 && d[1] < 0 && d[2] < 0)) continue;
    // A triangle in the plane adds nothing: the outline of such a region is drawn by the
    // neighbouring triangles that leave the plane (each has that edge in the plane).
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) continue;
    std::vector<std::array<double, 2>> hits;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0) hits.push_back(toPlane(*P[k]));
      const int m = (k + 1) % 3;
      if ((d[k] < 0 && d[m] > 0) || (d[k] > 0 && d[m] < 0)) {
        const double f = d[k] / (d[k] - d[m]);
        hits.push_back(toPlane(*P[k] + f * (*P[m] - *P[k])));
      }
    }
    if (hits.size() >= 2 && (hits[0][0] != hits[1][0] || hits[0][1] != hits[1][1]))
      s.segments.push_back({hits[0][0], hits[0][1], hits[1][0], hits[1][1]});
  }
}

}  // namespace

WeightSlice makeLevelSlice(const BakeGridTable& t, const Cage& cage, int axis) {
  WeightSlice s;
  s.axis = axis;
  s.index = t.layout().dims[std::size_t(axis)] / 2;
  s.axisU = axis == 0 ? 1 : 0;
  s.axisV = axis == 2 ? 1 : 2;
  fillPlane(t, cage, s, false);
  return s;
}

std::vector<std::size_t> largestSupportVertices(const BakeGridTable& t, std::size_t count) {
  const std::size_t V = t.vertexCount;
  std::vector<std::size_t> support(V, 0);
  for (std::int64_t r = 0; r < t.rows(); ++r) {
    if (!t.rowInside[std::size_t(r)]) continue;
    const float* w = t.row(r);
    for (std::size_t i = 0; i < V; ++i) support[i] += w[i] >= 1e-3f;
  }
  std::vector<std::size_t> order(V);
  for (std::size_t i = 0; i < V; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return support[a] > support[b]; });
  order.resize(std::min(count, V));
  return order;
}

std::unique_ptr<CreatedDirectory> writeBakeReport(const std::string& dir, const BakeGridTable& t, const Cage& cage,
                                                  const BakeReportInput& in) {
  // A directory this run created goes again, with what was written into it, on a failure or
  // an interrupt.
  std::unique_ptr<CreatedDirectory> created;
  if (makeDirectory(dir)) created = std::make_unique<CreatedDirectory>(dir);
  const auto output = [&](const std::string& name) {
    if (created) created->add(dir + "/" + name);
    return dir + "/" + name;
  };

  // Slices, with one colour scale for all of them.
  std::vector<WeightSlice> slices;
  for (std::size_t v : in.vertices) slices.push_back(makeWeightSlice(t, cage, v));
  double mostNegative = 0.0;
  for (const WeightSlice& s : slices)
    for (std::size_t k = 0; k < s.inside.size(); ++k)
      if (s.inside[k]) {
        if (s.bake[k] < -in.deadZone) mostNegative = std::max(mostNegative, -s.bake[k]);
        if (s.mvc[k] < -in.deadZone) mostNegative = std::max(mostNegative, -s.mvc[k]);
      }
  const double negativeScale = niceCeiling(std::max(mostNegative, 1e-2));
  for (const WeightSlice& s : slices) {
    writePng(output("slice_" + vertexName(s.vertex) + "_bake.png"), drawSlice(s, s.bake, negativeScale, in.deadZone, t, cage));
    writePng(output("slice_" + vertexName(s.vertex) + "_mvc.png"), drawSlice(s, s.mvc, negativeScale, in.deadZone, t, cage));
    if (t.levels() > 1) writePng(output("slice_" + vertexName(s.vertex) + "_levels.png"), drawLevels(s));
  }
  std::vector<WeightSlice> levelSlices;  // version 2: the mid-planes, where the coarse levels are
  if (t.levels() > 1)
    for (int axis = 0; axis < 3; ++axis) {
      levelSlices.push_back(makeLevelSlice(t, cage, axis));
      writePng(output(std::string("levels_") + kAxisNames[axis] + ".png"), drawLevels(levelSlices.back()));
    }
  writePng(output("colorbar.png"), drawColourBar(negativeScale, in.deadZone));
  int zeros = 0, firstDecade = 0, lastDecade = 0;
  std::size_t tallest = 0;
  static const std::vector<double> kNone;
  const std::vector<double>& errors = in.linearErrors ? *in.linearErrors : kNone;
  const RgbImage histogram = drawHistogram(errors, in.linearThreshold, zeros, firstDecade, lastDecade, tallest);
  writePng(output("linear_error_histogram.png"), histogram);

  std::size_t failed = 0;
  for (const BakeCheck& c : in.checks) failed += !c.passed;
  std::ostringstream h;
  h.imbue(std::locale::classic());  // integers (widths, counts) without a host locale's grouping
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<title>cagebake verify: " << html(in.file) << "</title>\n"
    << "<style>\n"
       "body{font-family:sans-serif;margin:24px;color:#222;max-width:1150px}\n"
       "h1{font-size:22px;margin-bottom:4px}h2{font-size:18px;margin-top:28px;border-bottom:1px solid #ccc}\n"
       "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}\n"
       "th{background:#f0f0f0}td.num{font-family:monospace;text-align:right}\n"
       "tr.pass td.result{background:#d8f0d8;color:#145214;font-weight:bold}\n"
       "tr.fail td.result{background:#f8d0d0;color:#8a1010;font-weight:bold}\n"
       ".verdict{display:inline-block;padding:4px 12px;border-radius:4px;font-weight:bold}\n"
       ".verdict.pass{background:#d8f0d8;color:#145214}.verdict.fail{background:#f8d0d0;color:#8a1010}\n"
       ".slices{display:flex;flex-wrap:wrap;gap:18px}\n"
       "figure{margin:0;border:1px solid #ddd;padding:8px}figcaption{font-size:12px;max-width:760px}\n"
       ".pair{display:flex;gap:8px}.pair div{font-size:12px;text-align:center}\n"
       "img{image-rendering:pixelated;display:block}\n"
       "code{font-size:12px}\n"
       "</style>\n</head>\n<body>\n";
  h << "<h1>cagebake verify: <code>" << html(in.file) << "</code></h1>\n"
    << "<p><span id=\"verdict\" class=\"verdict " << (failed ? "fail\">" : "pass\">")
    << (failed ? std::to_string(failed) + " of " + std::to_string(in.checks.size()) + " checks failed"
               : "all " + std::to_string(in.checks.size()) + " checks passed")
    << "</span></p>\n";

  h << "<h2>Checks</h2>\n<table id=\"checks\">\n<tr><th>check</th><th>measured</th><th>value</th><th>threshold</th><th>where</th><th>result</th></tr>\n";
  for (const BakeCheck& c : in.checks)
    h << "<tr class=\"" << (c.passed ? "pass" : "fail") << "\" data-check=\"" << html(c.key) << "\"><td>" << html(c.name)
      << "</td><td>" << html(c.quantity) << "</td><td class=\"num\">" << scientific(c.value) << "</td><td class=\"num\">"
      << (c.lowerBound ? "&ge; " : "&le; ") << scientific(c.threshold) << "</td><td>" << html(c.where)
      << "</td><td class=\"result\">" << (c.passed ? "pass" : "FAIL") << "</td></tr>\n";
  h << "</table>\n";

  h << "<h2>Figures</h2>\n<table id=\"figures\">\n";
  for (const auto& kv : in.figures) h << "<tr><th>" << html(kv.first) << "</th><td>" << html(kv.second) << "</td></tr>\n";
  h << "</table>\n";

  h << "<h2>Weights on slices through cage vertices</h2>\n"
    << "<p>Left: the stored harmonic coordinate w<sub>i</sub> of the bake; right: the mean value coordinate "
       "&lambda;<sub>i</sub> of the same vertex at the same samples (computed from the rest cage). One pixel block per "
       "sample, interior samples only (grey: outside the cage); white lines: the cage's cross-section with the plane; "
       "ring: the vertex. Negative values are red (|w| &le; "
    << scientific(in.deadZone, 1) << " is drawn as 0).</p>\n";
  h << "<p><img src=\"colorbar.png\" width=\"480\" height=\"46\" alt=\"colour scale from -" << shortNumber(negativeScale)
    << " (red) through 0 to 1\"></p>\n";
  if (t.levels() > 1) {
    h << "<p id=\"levels-legend\">Adaptive bake, " << t.levels()
      << " levels: in coarse regions the pictures show the coarse level's trilinear field at the samples, the "
         "dark lines outline each level's region, and the third picture colours the samples by the level the runtime "
         "samples there:";
    for (int k = 0; k < t.levels(); ++k) {
      const Rgb c = levelColour(k, t.levels());
      char colour[8];
      std::snprintf(colour, sizeof colour, "#%02x%02x%02x", c[0], c[1], c[2]);
      h << " <span style=\"background:" << colour << ";padding:0 6px;border:1px solid #999\">level " << k << " (voxel "
        << shortNumber(std::ldexp(t.layout().voxelSize, k)) << ")</span>";
    }
    h << ".</p>\n";
  }
  h << "<div class=\"slices\">\n";
  for (const WeightSlice& s : slices) {
    const SliceFrame f = frameOf(s);
    const std::string name = vertexName(s.vertex);
    h << "<figure id=\"slice-" << s.vertex << "\">\n<div class=\"pair\">\n"
      << "<div><img src=\"slice_" << name << "_bake.png\" width=\"" << f.width << "\" height=\"" << f.height
      << "\" alt=\"harmonic w" << s.vertex << "\">harmonic (bake)</div>\n"
      << "<div><img src=\"slice_" << name << "_mvc.png\" width=\"" << f.width << "\" height=\"" << f.height
      << "\" alt=\"mean value lambda" << s.vertex << "\">mean value</div>\n";
    if (s.levels > 1)
      h << "<div><img src=\"slice_" << name << "_levels.png\" width=\"" << f.width << "\" height=\"" << f.height
        << "\" alt=\"levels of the slice of w" << s.vertex << "\">levels</div>\n";
    h << "</div>\n"
      << "<figcaption>cage vertex " << s.vertex << ": plane " << kAxisNames[s.axis] << " = " << shortNumber(s.position)
      << " (sample index " << s.index << "), " << kAxisNames[s.axisU] << " to the right, " << kAxisNames[s.axisV]
      << " up; " << s.storedInPlane << " stored values in the plane. Bake: " << shortNumber(s.bakeMin) << " &hellip; "
      << shortNumber(s.bakeMax) << "; mean value: " << shortNumber(s.mvcMin) << " &hellip; " << shortNumber(s.mvcMax) << ".";
    if (s.levels > 1) {
      h << " Samples per level:";
      for (std::size_t k = 0; k < s.levelSamples.size(); ++k) h << (k ? ", " : " ") << s.levelSamples[k];
      h << ".";
    }
    h << "</figcaption>\n</figure>\n";
  }
  h << "</div>\n";

  if (!levelSlices.empty()) {
    h << "<h2>Levels on the mid-planes</h2>\n<p>The samples of the middle plane along each axis, coloured by the "
         "level the runtime samples there (legend above), dark lines between levels, the cage's cross-section in "
         "white.</p>\n<div class=\"slices\">\n";
    for (const WeightSlice& s : levelSlices) {
      const SliceFrame f = frameOf(s);
      h << "<figure id=\"levels-" << kAxisNames[s.axis] << "\"><img src=\"levels_" << kAxisNames[s.axis] << ".png\" width=\""
        << f.width << "\" height=\"" << f.height << "\" alt=\"levels on the plane " << kAxisNames[s.axis] << " = "
        << shortNumber(s.position) << "\">\n<figcaption>plane " << kAxisNames[s.axis] << " = " << shortNumber(s.position)
        << " (sample index " << s.index << "), " << kAxisNames[s.axisU] << " to the right, " << kAxisNames[s.axisV]
        << " up; samples per level:";
      for (std::size_t k = 0; k < s.levelSamples.size(); ++k) h << (k ? ", " : " ") << s.levelSamples[k];
      h << ".</figcaption></figure>\n";
    }
    h << "</div>\n";
  }

  h << "<h2>Linear-precision error over interior samples</h2>\n"
    << "<figure id=\"histogram\"><img src=\"linear_error_histogram.png\" width=\"" << histogram.width << "\" height=\""
    << histogram.height << "\" alt=\"histogram of the linear-precision error\">\n"
    << "<figcaption>|&Sigma; w<sub>i</sub> v<sub>i</sub> &minus; x| / diagonal at the " << errors.size()
    << " interior samples, 4 bins per decade (tallest bin: " << tallest << " samples"
    << (zeros ? ", " + std::to_string(zeros) + " exact zeros in the first bin" : std::string()) << "); red line: the threshold "
    << scientific(in.linearThreshold) << ".</figcaption></figure>\n";

  h << "<p style=\"font-size:11px;color:#777\">Written by cagebake " << html(in.toolVersion)
    << " verify; see docs/verify.md for every check.</p>\n"
    << "<script>window.addEventListener('load',function(){var b=0,n=0;document.querySelectorAll('img').forEach("
       "function(i){n++;if(!(i.complete&&i.naturalWidth>0))b++;});document.body.setAttribute('data-images',n+' '+b);});"
       "</script>\n</body>\n</html>\n";
  writeText(output("index.html"), h.str());
  return created;
}

}  // namespace cagebake
