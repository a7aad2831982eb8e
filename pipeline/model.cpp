#include "pipeline/model.h"

#include <algorithm>
#include <cmath>

namespace mepack {

size_t Mesh::vertexCount() const {
  size_t count = 0;
  for (const Primitive& p : primitives) count += p.vertexCount();
  return count;
}

size_t Mesh::triangleCount() const {
  size_t count = 0;
  for (const Primitive& p : primitives) count += p.triangleCount();
  return count;
}

size_t Model::triangleCount() const {
  size_t count = 0;
  for (const Mesh& m : meshes) count += m.triangleCount();
  return count;
}

size_t Model::instancedTriangleCount() const {
  size_t count = 0;
  for (const Component& c : components)
    if (c.mesh >= 0 && size_t(c.mesh) < meshes.size()) count += meshes[c.mesh].triangleCount();
  return count;
}

size_t Model::vertexCount() const {
  size_t count = 0;
  for (const Mesh& m : meshes) count += m.vertexCount();
  return count;
}

Transform multiply(const Transform& a, const Transform& b) {
  Transform r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double sum = 0;
      for (int k = 0; k < 4; ++k) sum += a[k * 4 + row] * b[c * 4 + k];
      r[c * 4 + row] = sum;
    }
  return r;
}

Transform translation(double x, double y, double z) {
  Transform t = kIdentityTransform;
  t[12] = x;
  t[13] = y;
  t[14] = z;
  return t;
}

bool invert(const Transform& m, Transform& out) {
  // General 4x4 inverse by cofactors (as in MESA's gluInvertMatrix), column-major.
  Transform inv;
  inv[0] = m[5] * m[10] * m[15] - m[5] * m[11] * m[14] - m[9] * m[6] * m[15] + m[9] * m[7] * m[14] +
           m[13] * m[6] * m[11] - m[13] * m[7] * m[10];
  inv[4] = -m[4] * m[10] * m[15] + m[4] * m[11] * m[14] + m[8] * m[6] * m[15] - m[8] * m[7] * m[14] -
           m[12] * m[6] * m[11] + m[12] * m[7] * m[10];
  inv[8] = m[4] * m[9] * m[15] - m[4] * m[11] * m[13] - m[8] * m[5] * m[15] + m[8] * m[7] * m[13] +
           m[12] * m[5] * m[11] - m[12] * m[7] * m[9];
  inv[12] = -m[4] * m[9] * m[14] + m[4] * m[10] * m[13] + m[8] * m[5] * m[14] - m[8] * m[6] * m[13] -
            m[12] * m[5] * m[10] + m[12] * m[6] * m[9];
  inv[1] = -m[1] * m[10] * m[15] + m[1] * m[11] * m[14] + m[9] * m[2] * m[15] - m[9] * m[3] * m[14] -
           m[13] * m[2] * m[11] + m[13] * m[3] * m[10];
  inv[5] = m[0] * m[10] * m[15] - m[0] * m[11] * m[14] - m[8] * m[2] * m[15] + m[8] * m[3] * m[14] +
           m[12] * m[2] * m[11] - m[12] * m[3] * m[10];
  inv[9] = -m[0] * m[9] * m[15] + m[0] * m[11] * m[13] + m[8] * m[1] * m[15] - m[8] * m[3] * m[13] -
           m[12] * m[1] * m[11] + m[12] * m[3] * m[9];
  inv[13] = m[0] * m[9] * m[14] - m[0] * m[10] * m[13] - m[8] * m[1] * m[14] + m[8] * m[2] * m[13] +
            m[12] * m[1] * m[10] - m[12] * m[2] * m[9];
  inv[2] = m[1] * m[6] * m[15] - m[1] * m[7] * m[14] - m[5] * m[2] * m[15] + m[5] * m[3] * m[14] +
           m[13] * m[2] * m[7] - m[13] * m[3] * m[6];
  inv[6] = -m[0] * m[6] * m[15] + m[0] * m[7] * m[14] + m[4] * m[2] * m[15] - m[4] * m[3] * m[14] -
           m[12] * m[2] * m[7] + m[12] * m[3] * m[6];
  inv[10] = m[0] * m[5] * m[15] - m[0] * m[7] * m[13] - m[4] * m[1] * m[15] + m[4] * m[3] * m[13] +
            m[12] * m[1] * m[7] - m[12] * m[3] * m[5];
  inv[14] = -m[0] * m[5] * m[14] + m[0] * m[6] * m[13] + m[4] * m[1] * m[14] - m[4] * m[2] * m[13] -
            m[12] * m[1] * m[6] + m[12] * m[2] * m[5];
  inv[3] = -m[1] * m[6] * m[11] + m[1] * m[7] * m[10] + m[5] * m[2] * m[11] - m[5] * m[3] * m[10] -
           m[9] * m[2] * m[7] + m[9] * m[3] * m[6];
  inv[7] = m[0] * m[6] * m[11] - m[0] * m[7] * m[10] - m[4] * m[2] * m[11] + m[4] * m[3] * m[10] +
           m[8] * m[2] * m[7] - m[8] * m[3] * m[6];
  inv[11] = -m[0] * m[5] * m[11] + m[0] * m[7] * m[9] + m[4] * m[1] * m[11] - m[4] * m[3] * m[9] -
            m[8] * m[1] * m[7] + m[8] * m[3] * m[5];
  inv[15] = m[0] * m[5] * m[10] - m[0] * m[6] * m[9] - m[4] * m[1] * m[10] + m[4] * m[2] * m[9] +
            m[8] * m[1] * m[6] - m[8] * m[2] * m[5];
  double det = m[0] * inv[0] + m[1] * inv[4] + m[2] * inv[8] + m[3] * inv[12];
  if (!(std::fabs(det) > 1e-300) || !std::isfinite(det)) {
    out = kIdentityTransform;
    return false;
  }
  for (int i = 0; i < 16; ++i) out[i] = inv[i] / det;
  return true;
}

std::array<double, 3> transformPoint(const Transform& t, const std::array<double, 3>& p) {
  return {t[0] * p[0] + t[4] * p[1] + t[8] * p[2] + t[12], t[1] * p[0] + t[5] * p[1] + t[9] * p[2] + t[13],
          t[2] * p[0] + t[6] * p[1] + t[10] * p[2] + t[14]};
}

std::array<double, 3> transformDirection(const Transform& t, const std::array<double, 3>& d) {
  return {t[0] * d[0] + t[4] * d[1] + t[8] * d[2], t[1] * d[0] + t[5] * d[1] + t[9] * d[2],
          t[2] * d[0] + t[6] * d[1] + t[10] * d[2]};
}

bool isIdentity(const Transform& t, double tolerance) {
  for (int i = 0; i < 16; ++i)
    if (std::fabs(t[i] - kIdentityTransform[i]) > tolerance) return false;
  return true;
}

static void extend(Bounds& b, const Primitive& p) {
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    const float* q = &p.positions[v * 3];
    if (b.empty) {
      b.min = {q[0], q[1], q[2]};
      b.max = b.min;
      b.empty = false;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      b.min[k] = std::min(b.min[k], q[k]);
      b.max[k] = std::max(b.max[k], q[k]);
    }
  }
}

Bounds computeBounds(const Primitive& primitive) {
  Bounds b;
  extend(b, primitive);
  return b;
}

Bounds computeBounds(const Mesh& mesh) {
  Bounds b;
  for (const Primitive& p : mesh.primitives) extend(b, p);
  return b;
}

ByteBreakdown byteBreakdown(const Model& model) {
  ByteBreakdown bytes;
  for (const Mesh& m : model.meshes)
    for (const Primitive& p : m.primitives) {
      bytes.positions += p.positions.size() * sizeof(float);
      bytes.normals += p.normals.size() * sizeof(float);
      bytes.uvs += p.uvs.size() * sizeof(float);
      bytes.colors += p.colors.size() * sizeof(float);
      bytes.indices += p.indices.size() * sizeof(uint32_t);
    }
  for (const Component& c : model.components)
    for (const Property& p : c.properties) bytes.properties += p.set.size() + p.name.size() + p.value.size() + p.unit.size();
  return bytes;
}

}  // namespace mepack
