#include "pipeline/check_model.h"

#include <cmath>

namespace mepack {

static bool allFinite(const std::vector<float>& values) {
  for (float v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

static std::string checkPrimitive(const Model& model, const Primitive& p, const std::string& where) {
  if (p.positions.size() % 3 != 0) return where + ": position array is not a multiple of 3";
  size_t n = p.vertexCount();
  if (!p.normals.empty() && p.normals.size() != n * 3) return where + ": normal count differs from vertex count";
  if (!p.uvs.empty() && p.uvs.size() != n * 2) return where + ": uv count differs from vertex count";
  if (!p.colors.empty() && p.colors.size() != n * 4) return where + ": colour count differs from vertex count";
  if (p.indices.size() % 3 != 0) return where + ": index count is not a multiple of 3";
  if (!allFinite(p.positions)) return where + ": non-finite (NaN or infinite) position";
  if (!allFinite(p.normals)) return where + ": non-finite normal";
  if (!allFinite(p.uvs) || !allFinite(p.colors)) return where + ": non-finite attribute";
  for (uint32_t i : p.indices)
    if (i >= n) return where + ": index " + std::to_string(i) + " out of range (" + std::to_string(n) + " vertices)";
  if (p.material < -1 || p.material >= int32_t(model.materials.size())) return where + ": material index out of range";
  return "";
}

std::string transformProblem(const Transform& t) {
  for (double v : t)
    if (!std::isfinite(v)) return "non-finite transform";
  for (double v : t)
    if (std::fabs(v) > kMaxTransformMagnitude) return "transform out of range";
  if (t[3] != 0 || t[7] != 0 || t[11] != 0 || t[15] != 1) return "transform is not affine";
  // Determinant of the linear part (column-major: element (r, c) is t[c * 4 + r]).
  double det = t[0] * (t[5] * t[10] - t[9] * t[6]) - t[4] * (t[1] * t[10] - t[9] * t[2]) +
               t[8] * (t[1] * t[6] - t[5] * t[2]);
  if (!(std::fabs(det) > 1e-30)) return "singular transform (zero scale)";
  return "";
}

std::string checkModel(const Model& model) {
  for (size_t m = 0; m < model.meshes.size(); ++m)
    for (size_t k = 0; k < model.meshes[m].primitives.size(); ++k) {
      std::string e = checkPrimitive(model, model.meshes[m].primitives[k],
                                     "mesh " + std::to_string(m) + " primitive " + std::to_string(k));
      if (!e.empty()) return e;
    }
  for (size_t c = 0; c < model.components.size(); ++c) {
    const Component& comp = model.components[c];
    std::string where = "component " + std::to_string(c) + " (" + comp.name + ")";
    if (comp.mesh < -1 || comp.mesh >= int32_t(model.meshes.size())) return where + ": mesh index out of range";
    for (int32_t lod : comp.lod_meshes)
      if (lod < 0 || lod >= int32_t(model.meshes.size())) return where + ": LOD mesh index out of range";
    for (double v : comp.transform)
      if (!std::isfinite(v)) return where + ": non-finite transform";
  }
  return "";
}

}  // namespace mepack
