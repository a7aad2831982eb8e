#include "formats/mesh_stream_codec_normals.h"

#include <algorithm>
#include <cmath>
#include <string>

// The corner-angle loop calls these for every corner; GCC stopped inlining angleOf once it had
// two call sites (8 % of 2CylinderEngine's decode as a call, perf, session 7).
#if defined(__GNUC__)
#define MEPACK_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define MEPACK_ALWAYS_INLINE inline
#endif

namespace mepack {
namespace {

// atan(t) for t in [0, 1]: a fixed polynomial (error below 1e-5 rad) made of + and * only, so
// that C++ and JavaScript (formats/js/mepack_decoder.js) compute the same bits; Math.atan and
// std::atan may differ in the last place.
MEPACK_ALWAYS_INLINE double atanUnit(double t) {
  const double t2 = t * t;
  return t * (0.9998660 + t2 * (-0.3302995 + t2 * (0.1801410 + t2 * (-0.0851330 + t2 * 0.0208351))));
}

// The angle atan2(y, x) for y >= 0, in [0, pi].
MEPACK_ALWAYS_INLINE double angleOf(double y, double x) {
  const double ax = x < 0 ? -x : x;
  if (y == 0 && ax == 0) return 0;
  double a = ax >= y ? atanUnit(y / ax) : 1.5707963267948966 - atanUnit(ax / y);
  return x < 0 ? 3.141592653589793 - a : a;
}

// Unit face normals (zero for a degenerate triangle) and the angle at every corner, in double
// precision from the float positions; shared by the regeneration and the normal prediction.
void facesAndCornerAngles(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                          std::vector<double>& unit, std::vector<double>& corner_angle) {
  const size_t triangle_count = indices.size() / 3;
  unit.assign(triangle_count * 3, 0.0);
  corner_angle.assign(indices.size(), 0.0);
  for (size_t t = 0; t < triangle_count; ++t) {
    const float* p0 = &positions[size_t(indices[t * 3]) * 3];
    const float* p1 = &positions[size_t(indices[t * 3 + 1]) * 3];
    const float* p2 = &positions[size_t(indices[t * 3 + 2]) * 3];
    const double ax = double(p1[0]) - double(p0[0]), ay = double(p1[1]) - double(p0[1]), az = double(p1[2]) - double(p0[2]);
    const double bx = double(p2[0]) - double(p0[0]), by = double(p2[1]) - double(p0[1]), bz = double(p2[2]) - double(p0[2]);
    const double nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
    const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (len > 0) {
      unit[t * 3] = nx / len;
      unit[t * 3 + 1] = ny / len;
      unit[t * 3 + 2] = nz / len;
    }
    // Corner 0's edges are a and b, so its cross product is (nx, ny, nz) bit for bit (same
    // operations, same order) and its length is len: one square root less per triangle.
    corner_angle[t * 3] = angleOf(len, ax * bx + ay * by + az * bz);
    const float* p[3] = {p0, p1, p2};
    for (int k = 1; k < 3; ++k) {
      const float* o = p[k];
      const float* e = p[(k + 1) % 3];
      const float* f = p[(k + 2) % 3];
      const double ux = double(e[0]) - double(o[0]), uy = double(e[1]) - double(o[1]), uz = double(e[2]) - double(o[2]);
      const double vx = double(f[0]) - double(o[0]), vy = double(f[1]) - double(o[1]), vz = double(f[2]) - double(o[2]);
      const double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
      corner_angle[t * 3 + k] = angleOf(std::sqrt(cx * cx + cy * cy + cz * cz), ux * vx + uy * vy + uz * vz);
    }
  }
}

}  // namespace

void streamFacesAndCornerAngles(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                std::vector<double>& unit, std::vector<double>& corner_angle) {
  facesAndCornerAngles(positions, indices, unit, corner_angle);
}

Result<Primitive> regenerateStreamNormals(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                          float crease_cos) {
  const size_t vertex_count = positions.size() / 3;
  // Triangles around every position, in triangle order (CSR).
  std::vector<uint32_t> start(vertex_count + 1, 0);
  for (uint32_t v : indices) ++start[v + 1];
  for (size_t v = 0; v < vertex_count; ++v) {
    if (start[v + 1] > kMaxRegenerationValence) {
      return Status::error("mesh stream: a position is used by " + std::to_string(start[v + 1]) +
                           " corners, more than " + std::to_string(kMaxRegenerationValence) + " for regenerated normals");
    }
    start[v + 1] += start[v];
  }
  std::vector<uint32_t> fan(indices.size());
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t c = 0; c < indices.size(); ++c) fan[fill[indices[c]]++] = uint32_t(c);
  }
  std::vector<double> unit, corner_angle;
  facesAndCornerAngles(positions, indices, unit, corner_angle);
  const double threshold = double(crease_cos);
  Primitive out;
  out.indices.resize(indices.size());
  // Output vertices created so far at each position (ids into out), searched linearly: at most
  // the valence.
  std::vector<std::vector<uint32_t>> created(vertex_count);
  for (size_t c = 0; c < indices.size(); ++c) {
    const uint32_t v = indices[c];
    const size_t t = c / 3;
    const double tx = unit[t * 3], ty = unit[t * 3 + 1], tz = unit[t * 3 + 2];
    double sx = 0, sy = 0, sz = 0;
    for (uint32_t i = start[v]; i < start[v + 1]; ++i) {
      const uint32_t corner = fan[i];
      const uint32_t u = corner / 3;
      const double dot = tx * unit[u * 3] + ty * unit[u * 3 + 1] + tz * unit[u * 3 + 2];
      if (u == t || dot >= threshold) {
        const double w = corner_angle[corner];
        sx += w * unit[u * 3];
        sy += w * unit[u * 3 + 1];
        sz += w * unit[u * 3 + 2];
      }
    }
    const double len = std::sqrt(sx * sx + sy * sy + sz * sz);
    float n[3] = {0.f, 0.f, 1.f};
    if (len > 0) {
      n[0] = float(sx / len);
      n[1] = float(sy / len);
      n[2] = float(sz / len);
    }
    uint32_t id = UINT32_MAX;
    for (uint32_t k : created[v]) {
      const float* m = &out.normals[size_t(k) * 3];
      if (m[0] == n[0] && m[1] == n[1] && m[2] == n[2]) {
        id = k;
        break;
      }
    }
    if (id == UINT32_MAX) {
      id = uint32_t(out.positions.size() / 3);
      created[v].push_back(id);
      out.positions.insert(out.positions.end(), {positions[v * 3], positions[v * 3 + 1], positions[v * 3 + 2]});
      out.normals.insert(out.normals.end(), {n[0], n[1], n[2]});
    }
    out.indices[c] = id;
  }
  return out;
}

void predictNormalCodes(const std::vector<float>& positions, const std::vector<uint32_t>& indices, int bits,
                        std::vector<uint32_t>& u, std::vector<uint32_t>& v) {
  const size_t vertex_count = positions.size() / 3;
  std::vector<double> unit, corner_angle;
  facesAndCornerAngles(positions, indices, unit, corner_angle);
  std::vector<double> sum(vertex_count * 3, 0.0);
  for (size_t c = 0; c < indices.size(); ++c) {
    const size_t t = c / 3, x = size_t(indices[c]) * 3;
    const double w = corner_angle[c];
    sum[x] += w * unit[t * 3];
    sum[x + 1] += w * unit[t * 3 + 1];
    sum[x + 2] += w * unit[t * 3 + 2];
  }
  const int32_t range = (1 << (bits - 1)) - 1;
  u.assign(vertex_count, uint32_t(range));
  v.assign(vertex_count, uint32_t(range));
  for (size_t i = 0; i < vertex_count; ++i) {
    const double x = sum[i * 3], y = sum[i * 3 + 1], z = sum[i * 3 + 2];
    const double l1 = std::fabs(x) + std::fabs(y) + std::fabs(z);
    if (!(l1 > 0)) continue;  // no triangle: predict +Y
    double px = x / l1, pz = z / l1;
    if (y < 0) {
      const double ox = px, oz = pz;
      px = (1.0 - std::fabs(oz)) * (ox >= 0 ? 1 : -1);
      pz = (1.0 - std::fabs(ox)) * (oz >= 0 ? 1 : -1);
    }
    const double cu = std::max(-double(range), std::min(double(range), std::floor(px * range + 0.5)));
    const double cv = std::max(-double(range), std::min(double(range), std::floor(pz * range + 0.5)));
    u[i] = uint32_t(int32_t(cu) + range);
    v[i] = uint32_t(int32_t(cv) + range);
  }
}

}  // namespace mepack
