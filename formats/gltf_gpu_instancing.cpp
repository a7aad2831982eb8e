#include "formats/gltf_gpu_instancing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>

#include "formats/gltf_metadata.h"

namespace mepack {

using nlohmann::json;

bool decomposeTrs(const Transform& t, std::array<double, 3>& translation, std::array<double, 4>& rotation,
                  std::array<double, 3>& scale) {
  if (std::fabs(t[3]) > 1e-12 || std::fabs(t[7]) > 1e-12 || std::fabs(t[11]) > 1e-12 || std::fabs(t[15] - 1) > 1e-12)
    return false;
  double r[3][3];  // r[row][col]
  for (int c = 0; c < 3; ++c) {
    double len = std::sqrt(t[c * 4] * t[c * 4] + t[c * 4 + 1] * t[c * 4 + 1] + t[c * 4 + 2] * t[c * 4 + 2]);
    if (!(len > 0) || !std::isfinite(len)) return false;
    scale[size_t(c)] = len;
    for (int row = 0; row < 3; ++row) r[row][c] = t[c * 4 + row] / len;
  }
  // Orthogonal columns (no shear) and a proper rotation (no mirror).
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      if (std::fabs(r[0][a] * r[0][b] + r[1][a] * r[1][b] + r[2][a] * r[2][b]) > 1e-6) return false;
  double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
               r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
  if (det < 0) return false;
  translation = {t[12], t[13], t[14]};
  // Rotation matrix -> quaternion (Shepperd's method: the largest diagonal term first).
  double trace = r[0][0] + r[1][1] + r[2][2];
  double x, y, z, w;
  if (trace > 0) {
    double s = std::sqrt(trace + 1.0) * 2;
    w = 0.25 * s, x = (r[2][1] - r[1][2]) / s, y = (r[0][2] - r[2][0]) / s, z = (r[1][0] - r[0][1]) / s;
  } else if (r[0][0] > r[1][1] && r[0][0] > r[2][2]) {
    double s = std::sqrt(1.0 + r[0][0] - r[1][1] - r[2][2]) * 2;
    w = (r[2][1] - r[1][2]) / s, x = 0.25 * s, y = (r[0][1] + r[1][0]) / s, z = (r[0][2] + r[2][0]) / s;
  } else if (r[1][1] > r[2][2]) {
    double s = std::sqrt(1.0 + r[1][1] - r[0][0] - r[2][2]) * 2;
    w = (r[0][2] - r[2][0]) / s, x = (r[0][1] + r[1][0]) / s, y = 0.25 * s, z = (r[1][2] + r[2][1]) / s;
  } else {
    double s = std::sqrt(1.0 + r[2][2] - r[0][0] - r[1][1]) * 2;
    w = (r[1][0] - r[0][1]) / s, x = (r[0][2] + r[2][0]) / s, y = (r[1][2] + r[2][1]) / s, z = 0.25 * s;
  }
  double n = std::sqrt(x * x + y * y + z * z + w * w);
  rotation = {x / n, y / n, z / n, w / n};
  return true;
}

GpuInstanceGroups planGpuInstancing(const Model& model, const WriteOptions& options) {
  GpuInstanceGroups plan;
  plan.group_of.assign(model.components.size(), -1);
  if (!options.gpu_instancing) return plan;
  std::map<int32_t, std::vector<uint32_t>> by_mesh;
  for (size_t c = 0; c < model.components.size(); ++c) {
    const Component& comp = model.components[c];
    if (comp.mesh < 0 || size_t(comp.mesh) >= model.meshes.size() || !comp.lod_meshes.empty()) continue;
    std::array<double, 3> t, s;
    std::array<double, 4> q;
    if (!decomposeTrs(comp.transform, t, q, s)) continue;
    by_mesh[comp.mesh].push_back(uint32_t(c));
  }
  size_t min_instances = size_t(std::max(2, options.min_instances));
  // Groups in the order of their first component, so the output follows the component order.
  std::vector<std::vector<uint32_t>> groups;
  for (auto& [mesh, members] : by_mesh)
    if (members.size() >= min_instances) groups.push_back(std::move(members));
  std::sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  for (size_t g = 0; g < groups.size(); ++g)
    for (uint32_t c : groups[g]) plan.group_of[c] = int32_t(g);
  plan.groups = std::move(groups);
  return plan;
}

Status writeGpuInstancedNode(const Model& model, const std::vector<uint32_t>& group, int gltf_mesh,
                             GltfBuilder& builder, json& node) {
  size_t n = group.size();
  std::vector<float> translations(n * 3), rotations(n * 4), scales(n * 3);
  bool any_rotation = false, any_scale = false;
  std::vector<double> tmin(3, 1e300), tmax(3, -1e300);
  json instances = json::array();
  for (size_t i = 0; i < n; ++i) {
    const Component& comp = model.components[group[i]];
    std::array<double, 3> t, s;
    std::array<double, 4> q;
    if (!decomposeTrs(comp.transform, t, q, s)) return Status::error("EXT_mesh_gpu_instancing: transform is not TRS");
    for (int k = 0; k < 3; ++k) {
      translations[i * 3 + k] = float(t[size_t(k)]);
      scales[i * 3 + k] = float(s[size_t(k)]);
      any_scale = any_scale || std::fabs(s[size_t(k)] - 1.0) > 1e-7;
      tmin[size_t(k)] = std::min(tmin[size_t(k)], double(translations[i * 3 + k]));
      tmax[size_t(k)] = std::max(tmax[size_t(k)], double(translations[i * 3 + k]));
    }
    for (int k = 0; k < 4; ++k) rotations[i * 4 + k] = float(q[size_t(k)]);
    any_rotation = any_rotation || std::fabs(q[3]) < 1.0 - 1e-7;
    json entry = componentExtras(comp);
    if (!entry.is_object()) entry = json::object();
    if (!comp.name.empty()) entry["name"] = comp.name;
    instances.push_back(std::move(entry));
  }
  auto addVec = [&](const std::vector<float>& values, const char* type, size_t width, bool with_bounds) {
    std::vector<uint8_t> bytes(values.size() * sizeof(float));
    std::memcpy(bytes.data(), values.data(), bytes.size());
    int view = builder.addBufferView(std::move(bytes), 0);
    return builder.addAccessor(view, 0, gltf::kFloat, values.size() / width, type, false,
                               with_bounds ? tmin : std::vector<double>{}, with_bounds ? tmax : std::vector<double>{});
  };
  json attributes = {{"TRANSLATION", addVec(translations, "VEC3", 3, true)}};
  // Identity rotations and unit scales are the extension's defaults and need no accessor.
  if (any_rotation) attributes["ROTATION"] = addVec(rotations, "VEC4", 4, false);
  if (any_scale) attributes["SCALE"] = addVec(scales, "VEC3", 3, false);
  builder.addExtensionUsed("EXT_mesh_gpu_instancing", true);
  const Mesh& mesh = model.meshes[size_t(model.components[group.front()].mesh)];
  node["name"] = (mesh.name.empty() ? std::string("mesh") : mesh.name) + " x" + std::to_string(n);
  node["mesh"] = gltf_mesh;
  node["extensions"]["EXT_mesh_gpu_instancing"] = {{"attributes", std::move(attributes)}};
  node["extras"][kMepackExtrasKey]["instances"] = std::move(instances);
  return Status();
}

Status expandGpuInstances(const std::vector<float>& translations, const std::vector<float>& rotations,
                          const std::vector<float>& scales, const json& extras, const Transform& world,
                          const Component& base, std::vector<Component>& out) {
  size_t count = std::max({translations.size() / 3, rotations.size() / 4, scales.size() / 3});
  if ((!translations.empty() && translations.size() != count * 3) || (!rotations.empty() && rotations.size() != count * 4) ||
      (!scales.empty() && scales.size() != count * 3))
    return Status::error("EXT_mesh_gpu_instancing: attribute counts differ");
  const json* instances = nullptr;
  if (extras.is_object())
    if (auto it = extras.find(kMepackExtrasKey); it != extras.end() && it->is_object())
      if (auto list = it->find("instances"); list != it->end() && list->is_array()) instances = &*list;
  for (size_t i = 0; i < count; ++i) {
    double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, sc[3] = {1, 1, 1};
    for (int k = 0; k < 3 && !translations.empty(); ++k) t[k] = translations[i * 3 + size_t(k)];
    for (int k = 0; k < 4 && !rotations.empty(); ++k) q[k] = rotations[i * 4 + size_t(k)];
    for (int k = 0; k < 3 && !scales.empty(); ++k) sc[k] = scales[i * 3 + size_t(k)];
    double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double v : {t[0], t[1], t[2], sc[0], sc[1], sc[2], n})
      if (!std::isfinite(v)) return Status::error("EXT_mesh_gpu_instancing: non-finite instance transform");
    if (!(n > 0)) return Status::error("EXT_mesh_gpu_instancing: zero rotation quaternion");
    double x = q[0] / n, y = q[1] / n, z = q[2] / n, w = q[3] / n;
    double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                      {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                      {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
    Transform local = kIdentityTransform;
    for (int c = 0; c < 3; ++c)
      for (int row = 0; row < 3; ++row) local[size_t(c * 4 + row)] = r[row][c] * sc[c];
    for (int k = 0; k < 3; ++k) local[size_t(12 + k)] = t[k];
    Component c = base;
    c.transform = multiply(world, local);
    if (instances && i < instances->size() && (*instances)[i].is_object()) {
      const json& entry = (*instances)[i];
      Component parsed;
      if (componentFromExtras(entry, parsed).empty()) {
        c.id = parsed.id, c.ifc_class = parsed.ifc_class, c.predefined_type = parsed.predefined_type;
        c.object_type = parsed.object_type, c.type_name = parsed.type_name, c.storey = parsed.storey;
        c.systems = std::move(parsed.systems);
        c.properties = std::move(parsed.properties);
      }
      if (auto name = entry.find("name"); name != entry.end() && name->is_string()) c.name = name->get<std::string>();
    } else {
      c.id = base.id + "#" + std::to_string(i);  // ids stay unique without metadata
    }
    out.push_back(std::move(c));
  }
  return Status();
}

}  // namespace mepack
