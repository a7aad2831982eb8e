#include "formats/normal_codec.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace mepack {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kPackSize = 255;  // the paper's PackSize

void normalise(double& x, double& y, double& z) {
  double l = std::sqrt(x * x + y * y + z * z);
  if (l > 0) {
    x /= l;
    y /= l;
    z /= l;
  } else {
    x = 0;
    y = 1;
    z = 0;
  }
}

void encodeSpherical(double x, double y, double z, uint32_t& u, uint32_t& v) {
  double lon = std::atan2(z, x);                        // -pi..pi
  double lat = std::acos(std::max(-1.0, std::min(1.0, y)));  // 0..pi
  u = uint32_t(std::lround((lon + kPi) / (2 * kPi) * kPackSize));
  v = uint32_t(std::lround(lat / kPi * kPackSize));
  u = std::min<uint32_t>(u, kPackSize);
  v = std::min<uint32_t>(v, kPackSize);
}

void decodeSpherical(uint32_t u, uint32_t v, double& x, double& y, double& z) {
  double lon = double(u & 255) / kPackSize * 2 * kPi - kPi;
  double lat = double(v & 255) / kPackSize * kPi;
  x = std::sin(lat) * std::cos(lon);
  y = std::cos(lat);
  z = std::sin(lat) * std::sin(lon);
  normalise(x, y, z);
}

// Octahedral: the stored coordinates are the projection's (x, z) with y as the folded axis, so
// that the common +-Y normals of IFC floors and pipe caps are exact.
void decodeOct(int bits, uint32_t u, uint32_t v, double& x, double& y, double& z) {
  const int32_t range = (1 << (bits - 1)) - 1;
  const uint32_t mask = (1u << bits) - 1;
  // Codes are stored offset by `range` so that they are unsigned: 0..2*range.
  int32_t su = std::min<int32_t>(int32_t(u & mask), 2 * range) - range;
  int32_t sv = std::min<int32_t>(int32_t(v & mask), 2 * range) - range;
  double px = double(su) / range, pz = double(sv) / range;
  double py = 1.0 - std::fabs(px) - std::fabs(pz);
  if (py < 0) {
    double ox = px, oz = pz;
    px = (1.0 - std::fabs(oz)) * (ox >= 0 ? 1 : -1);
    pz = (1.0 - std::fabs(ox)) * (oz >= 0 ? 1 : -1);
  }
  x = px;
  y = py;
  z = pz;
  normalise(x, y, z);
}

void encodeOct(int bits, double x, double y, double z, uint32_t& u, uint32_t& v) {
  const int32_t range = (1 << (bits - 1)) - 1;
  double s = std::fabs(x) + std::fabs(y) + std::fabs(z);
  double px = x / s, pz = z / s;
  if (y < 0) {
    double ox = px, oz = pz;
    px = (1.0 - std::fabs(oz)) * (ox >= 0 ? 1 : -1);
    pz = (1.0 - std::fabs(ox)) * (oz >= 0 ? 1 : -1);
  }
  // Try the four grid points around the projection; keep the one that decodes closest.
  double fx = std::floor(px * range), fz = std::floor(pz * range);
  double best_dot = -2;
  for (int dx = 0; dx < 2; ++dx) {
    for (int dz = 0; dz < 2; ++dz) {
      int32_t cu = std::max<int32_t>(-range, std::min<int32_t>(range, int32_t(fx) + dx));
      int32_t cv = std::max<int32_t>(-range, std::min<int32_t>(range, int32_t(fz) + dz));
      double rx, ry, rz;
      decodeOct(bits, uint32_t(cu + range), uint32_t(cv + range), rx, ry, rz);
      double d = rx * x + ry * y + rz * z;
      if (d > best_dot) {
        best_dot = d;
        u = uint32_t(cu + range);
        v = uint32_t(cv + range);
      }
    }
  }
}

}  // namespace

int normalCodecBits(NormalCodec codec) { return codec == NormalCodec::Oct12 ? 12 : 8; }

const char* normalCodecName(NormalCodec codec) {
  switch (codec) {
    case NormalCodec::Spherical8: return "spherical";
    case NormalCodec::Oct8: return "oct8";
    case NormalCodec::Oct12: return "oct12";
  }
  return "unknown";
}

bool parseNormalCodec(const char* name, NormalCodec& out) {
  for (NormalCodec c : {NormalCodec::Spherical8, NormalCodec::Oct8, NormalCodec::Oct12}) {
    if (std::strcmp(name, normalCodecName(c)) == 0) {
      out = c;
      return true;
    }
  }
  return false;
}

void encodeNormal(NormalCodec codec, const float normal[3], uint32_t& u, uint32_t& v) {
  double x = normal[0], y = normal[1], z = normal[2];
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) x = y = z = 0;
  normalise(x, y, z);
  u = v = 0;
  if (codec == NormalCodec::Spherical8) {
    encodeSpherical(x, y, z, u, v);
  } else {
    encodeOct(normalCodecBits(codec), x, y, z, u, v);
  }
}

void decodeNormal(NormalCodec codec, uint32_t u, uint32_t v, float normal[3]) {
  double x, y, z;
  if (codec == NormalCodec::Spherical8) {
    decodeSpherical(u, v, x, y, z);
  } else {
    decodeOct(normalCodecBits(codec), u, v, x, y, z);
  }
  normal[0] = float(x);
  normal[1] = float(y);
  normal[2] = float(z);
}

NormalErrorStats measureNormalError(NormalCodec codec, const float* normals, size_t count) {
  NormalErrorStats stats;
  double sum = 0;
  for (size_t i = 0; i < count; ++i) {
    const float* n = normals + i * 3;
    double l = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
    if (!(l > 0) || !std::isfinite(l)) continue;
    uint32_t u, v;
    encodeNormal(codec, n, u, v);
    float r[3];
    decodeNormal(codec, u, v, r);
    double d = (n[0] * double(r[0]) + n[1] * double(r[1]) + n[2] * double(r[2])) / l;
    double angle = std::acos(std::max(-1.0, std::min(1.0, d))) * 180.0 / kPi;
    sum += angle;
    stats.max_degrees = std::max(stats.max_degrees, angle);
    ++stats.count;
  }
  stats.mean_degrees = stats.count ? sum / double(stats.count) : 0;
  return stats;
}

}  // namespace mepack
