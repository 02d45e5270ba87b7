// PC2 and MDD point caches (point_cache.h).
#include "cagebake/export/point_cache.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "cagebake/grids/error.h"
#include "cagebake/grids/input_file.h"

namespace cagebake {
namespace {

constexpr char kPc2Magic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};

// 4 bytes of a 32-bit value in the requested byte order.
void put32(std::string& out, std::uint32_t v, bool bigEndian) {
  for (int i = 0; i < 4; ++i) out.push_back(char((v >> (bigEndian ? 24 - 8 * i : 8 * i)) & 0xff));
}
void putInt(std::string& out, std::int32_t v, bool bigEndian) { put32(out, std::uint32_t(v), bigEndian); }
void putFloat(std::string& out, float f, bool bigEndian) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  put32(out, v, bigEndian);
}
std::uint32_t get32(const std::string& in, std::size_t at, bool bigEndian) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(std::uint8_t(in[at + std::size_t(i)])) << (bigEndian ? 24 - 8 * i : 8 * i);
  return v;
}
float getFloat(const std::string& in, std::size_t at, bool bigEndian) {
  const std::uint32_t v = get32(in, at, bigEndian);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}

void putFrames(std::string& out, const std::vector<std::vector<Vec3>>& frames, bool bigEndian) {
  for (const auto& frame : frames)
    for (const Vec3& p : frame) {
      putFloat(out, float(p.x), bigEndian);
      putFloat(out, float(p.y), bigEndian);
      putFloat(out, float(p.z), bigEndian);
    }
}

std::vector<std::vector<Vec3>> getFrames(const std::string& in, std::size_t at, std::size_t frames, std::size_t points,
                                         bool bigEndian) {
  std::vector<std::vector<Vec3>> out(frames, std::vector<Vec3>(points));
  for (auto& frame : out)
    for (Vec3& p : frame) {
      p = {getFloat(in, at, bigEndian), getFloat(in, at + 4, bigEndian), getFloat(in, at + 8, bigEndian)};
      at += 12;
    }
  return out;
}

}  // namespace

bool pointCacheFormatOf(const std::string& path, PointCacheFormat& format) {
  auto endsWith = [&](const char* ext) {
    const std::size_t n = std::strlen(ext);
    if (path.size() <= n) return false;
    for (std::size_t i = 0; i < n; ++i)
      if (std::tolower(static_cast<unsigned char>(path[path.size() - n + i])) != ext[i]) return false;
    return true;
  };
  if (endsWith(".pc2")) format = PointCacheFormat::Pc2;
  else if (endsWith(".mdd")) format = PointCacheFormat::Mdd;
  else return false;
  return true;
}

std::string pointCacheBytes(PointCacheFormat format, const std::vector<std::vector<Vec3>>& frames, double fps) {
  if (frames.empty()) throw std::invalid_argument("pointCacheBytes: no frames");
  if (!(fps > 0.0)) throw std::invalid_argument("pointCacheBytes: fps must be positive");
  const std::size_t points = frames.front().size();
  for (const auto& f : frames)
    if (f.size() != points) throw std::invalid_argument("pointCacheBytes: frames of different sizes");
  if (points > 0x7fffffff || frames.size() > 0x7fffffff) throw std::invalid_argument("pointCacheBytes: too large");
  std::string out;
  out.reserve(32 + 4 * frames.size() + 12 * points * frames.size());
  if (format == PointCacheFormat::Pc2) {
    out.append(kPc2Magic, 12);
    putInt(out, 1, false);
    putInt(out, std::int32_t(points), false);
    putFloat(out, 0.0f, false);  // start frame
    putFloat(out, 1.0f, false);  // sample rate: one sample per frame
    putInt(out, std::int32_t(frames.size()), false);
    putFrames(out, frames, false);
  } else {
    putInt(out, std::int32_t(frames.size()), true);
    putInt(out, std::int32_t(points), true);
    for (std::size_t k = 0; k < frames.size(); ++k) putFloat(out, float(double(k) / fps), true);
    putFrames(out, frames, true);
  }
  return out;
}

std::vector<std::vector<Vec3>> readPointCache(const std::string& path, PointCacheFormat format) {
  checkInputFile(path);
  std::ifstream file(path, std::ios::binary);
  const std::string in((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (!file && !file.eof()) throw Error(ExitCode::NoInput, path, "cannot read");
  if (format == PointCacheFormat::Pc2) {
    if (in.size() < 32 || std::memcmp(in.data(), kPc2Magic, 12) != 0 || get32(in, 12, false) != 1)
      throw Error(ExitCode::DataError, path, "not a PC2 point cache (version 1)");
    const std::size_t points = get32(in, 16, false), samples = get32(in, 28, false);
    if (in.size() != 32 + 12 * points * samples) throw Error(ExitCode::DataError, path, "PC2 size does not match its header");
    return getFrames(in, 32, samples, points, false);
  }
  if (in.size() < 8) throw Error(ExitCode::DataError, path, "not an MDD point cache");
  const std::size_t frames = get32(in, 0, true), points = get32(in, 4, true);
  if (in.size() != 8 + 4 * frames + 12 * points * frames) throw Error(ExitCode::DataError, path, "MDD size does not match its header");
  return getFrames(in, 8 + 4 * frames, frames, points, true);
}

}  // namespace cagebake
