#include "compare/gltf_decode.h"

#include <cmath>
#include <cstring>
#include <set>

#include <draco/compression/decode.h>
#include <meshoptimizer.h>

#include "compare/io_util.h"
#include "formats/gltf_decode.h"
#include "pipeline/mesh_geometry.h"

namespace mepack::compare {
namespace {

using nlohmann::json;

const std::set<std::string>& decodableExtensions() {
  static const std::set<std::string> kSet = {
      "KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression",
      "KHR_mesh_quantization",      "EXT_mesh_gpu_instancing", "KHR_materials_unlit",
      "KHR_texture_transform",      "KHR_materials_emissive_strength", "KHR_materials_specular",
      "KHR_materials_ior",          "KHR_texture_basisu",      "EXT_texture_webp",
      "MSFT_lod",                   "KHR_materials_variants",  "KHR_lights_punctual"};
  return kSet;
}

// Decodes every EXT_meshopt_compression bufferView into `reader`'s overrides.
Status decodeMeshoptViews(const GltfAsset& asset, AccessorReader& reader) {
  const json& views = arrayMember(asset.json, "bufferViews");
  for (size_t i = 0; i < views.size(); ++i) {
    const json* ext = nullptr;
    if (views[i].contains("extensions")) {
      const json& e = views[i]["extensions"];
      if (e.contains("EXT_meshopt_compression")) ext = &e["EXT_meshopt_compression"];
      else if (e.contains("KHR_meshopt_compression")) ext = &e["KHR_meshopt_compression"];
    }
    if (!ext) continue;
    size_t buffer = ext->value("buffer", size_t(0));
    size_t offset = ext->value("byteOffset", size_t(0));
    size_t length = ext->value("byteLength", size_t(0));
    size_t stride = ext->value("byteStride", size_t(0));
    size_t count = ext->value("count", size_t(0));
    std::string mode = ext->value("mode", "ATTRIBUTES");
    std::string filter = ext->value("filter", "NONE");
    if (buffer >= asset.buffers.size() || offset > asset.buffers[buffer].size() ||
        length > asset.buffers[buffer].size() - offset)
      return Status::error("meshopt bufferView " + std::to_string(i) + ": compressed data past end");
    if (stride == 0 || stride > 256 || count > (size_t(1) << 30))
      return Status::error("meshopt bufferView " + std::to_string(i) + ": bad stride or count");
    std::vector<uint8_t> out(count * stride);
    const uint8_t* src = asset.buffers[buffer].data() + offset;
    int rc = -1;
    if (mode == "ATTRIBUTES") rc = meshopt_decodeVertexBuffer(out.data(), count, stride, src, length);
    else if (mode == "TRIANGLES") rc = meshopt_decodeIndexBuffer(out.data(), count, stride, src, length);
    else if (mode == "INDICES") rc = meshopt_decodeIndexSequence(out.data(), count, stride, src, length);
    if (rc != 0) return Status::error("meshopt bufferView " + std::to_string(i) + ": decode failed (" + mode + ")");
    if (filter == "OCTAHEDRAL") meshopt_decodeFilterOct(out.data(), count, stride);
    else if (filter == "QUATERNION") meshopt_decodeFilterQuat(out.data(), count, stride);
    else if (filter == "EXPONENTIAL") meshopt_decodeFilterExp(out.data(), count, stride);
    else if (filter != "NONE") return Status::error("meshopt bufferView " + std::to_string(i) + ": unknown filter " + filter);
    reader.overrideView(i, std::move(out));
  }
  return {};
}

Status decodeDracoPrimitive(const GltfAsset& asset, const AccessorReader& reader, const json& ext, LocalPrimitive& out) {
  auto view = reader.view(ext.value("bufferView", size_t(0)));
  if (!view.ok()) return view.status();
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(view.value().data), view.value().size);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) return Status::error(std::string("Draco decode failed: ") + decoded.status().error_msg());
  std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  const json& attributes = ext.value("attributes", json::object());
  auto readAttribute = [&](const char* name, std::vector<float>& dst) -> Status {
    if (!attributes.contains(name)) return {};
    const draco::PointAttribute* attr = mesh->GetAttributeByUniqueId(attributes[name].get<uint32_t>());
    if (!attr) return Status::error(std::string("Draco stream lacks attribute ") + name);
    dst.resize(size_t(mesh->num_points()) * 3);
    for (uint32_t p = 0; p < mesh->num_points(); ++p) {
      float v[4] = {0, 0, 0, 0};
      attr->ConvertValue<float>(attr->mapped_index(draco::PointIndex(p)), 3, v);
      std::memcpy(&dst[size_t(p) * 3], v, sizeof(float) * 3);
    }
    return {};
  };
  MEPACK_RETURN_IF_ERROR(readAttribute("POSITION", out.positions));
  MEPACK_RETURN_IF_ERROR(readAttribute("NORMAL", out.normals));
  out.indices.resize(size_t(mesh->num_faces()) * 3);
  for (uint32_t f = 0; f < mesh->num_faces(); ++f) {
    const draco::Mesh::Face& face = mesh->face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) out.indices[size_t(f) * 3 + k] = face[k].value();
  }
  (void)asset;
  return {};
}

// Triangle lists from modes 4 (triangles), 5 (strip), 6 (fan); other modes give no triangles.
std::vector<uint32_t> toTriangleList(const std::vector<uint32_t>& idx, int mode) {
  if (mode == 4) return idx;
  std::vector<uint32_t> out;
  if (idx.size() < 3) return out;
  for (size_t i = 2; i < idx.size(); ++i) {
    if (mode == 5) {
      if (i % 2 == 0) out.insert(out.end(), {idx[i - 2], idx[i - 1], idx[i]});
      else out.insert(out.end(), {idx[i - 1], idx[i - 2], idx[i]});
    } else if (mode == 6) {
      out.insert(out.end(), {idx[0], idx[i - 1], idx[i]});
    }
  }
  return out;
}

std::array<double, 16> mul(const std::array<double, 16>& a, const std::array<double, 16>& b) {
  std::array<double, 16> r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[c * 4 + k];
      r[c * 4 + row] = s;
    }
  return r;
}

// Normal matrix: inverse transpose of the upper 3x3 (row-major 3x3 out).
std::array<double, 9> normalMatrix(const std::array<double, 16>& m) {
  double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
  double A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  double D = -(b * i - c * h), E = a * i - c * g, F = -(a * h - b * g);
  double G = b * f - c * e, H = -(a * f - c * d), I = a * e - b * d;
  double det = a * A + b * B + c * C;
  if (std::fabs(det) < 1e-300) det = 1;
  // inverse = adj^T / det; inverse transpose = cofactor matrix / det, row-major.
  return {A / det, B / det, C / det, D / det, E / det, F / det, G / det, H / det, I / det};
}

// A primitive without NORMAL is drawn with flat normals (glTF 2.0, 3.7.2.1: "client
// implementations MUST calculate flat normals"), so that is what its surface is measured with:
// its triangles are emitted unshared, each corner carrying the face normal.
// A transform with a negative determinant (a mirror) reverses the winding order (glTF 2.0,
// 3.5.3: clients flip front faces then), so its triangles are emitted reversed: face normals
// from the winding then point where the drawn front face does.
void appendInstance(const LocalPrimitive& prim, const std::array<double, 16>& m, Primitive& soup, bool& had_normals) {
  std::array<double, 9> nm = normalMatrix(m);
  double det = m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
  const int order[2][3] = {{0, 1, 2}, {0, 2, 1}};
  const int* corner = order[det < 0 ? 1 : 0];
  auto put = [&](std::vector<float>& dst, double x, double y, double z) {
    dst.push_back(float(x));
    dst.push_back(float(y));
    dst.push_back(float(z));
  };
  auto transformPosition = [&](const float* p) {
    double x = p[0], y = p[1], z = p[2];
    return Vec3{m[0] * x + m[4] * y + m[8] * z + m[12], m[1] * x + m[5] * y + m[9] * z + m[13], m[2] * x + m[6] * y + m[10] * z + m[14]};
  };
  if (prim.normals.size() != prim.positions.size()) {
    had_normals = false;
    for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
      Vec3 c[3];
      for (int k = 0; k < 3; ++k) c[k] = transformPosition(&prim.positions[size_t(prim.indices[t + corner[k]]) * 3]);
      Vec3 n = normalized(cross(sub(c[1], c[0]), sub(c[2], c[0])));
      uint32_t base = uint32_t(soup.positions.size() / 3);
      for (int k = 0; k < 3; ++k) {
        put(soup.positions, c[k][0], c[k][1], c[k][2]);
        put(soup.normals, n[0], n[1], n[2]);
        soup.indices.push_back(base + uint32_t(k));
      }
    }
    return;
  }
  uint32_t base = uint32_t(soup.positions.size() / 3);
  size_t n = prim.positions.size() / 3;
  for (size_t v = 0; v < n; ++v) {
    Vec3 p = transformPosition(&prim.positions[v * 3]);
    put(soup.positions, p[0], p[1], p[2]);
    Vec3 nl{prim.normals[v * 3], prim.normals[v * 3 + 1], prim.normals[v * 3 + 2]};
    Vec3 nw = normalized({nm[0] * nl[0] + nm[1] * nl[1] + nm[2] * nl[2], nm[3] * nl[0] + nm[4] * nl[1] + nm[5] * nl[2],
                          nm[6] * nl[0] + nm[7] * nl[1] + nm[8] * nl[2]});
    put(soup.normals, nw[0], nw[1], nw[2]);
  }
  for (size_t t = 0; t + 2 < prim.indices.size(); t += 3)
    for (int k = 0; k < 3; ++k) soup.indices.push_back(base + prim.indices[t + corner[k]]);
}

// Instance attributes may themselves be meshopt-compressed (gltfpack -c): `reader` holds the
// decoded views.
Status readInstanceMatrices(const AccessorReader& reader, const json& ext, std::vector<std::array<double, 16>>& out) {
  const json& attrs = ext.value("attributes", json::object());
  std::vector<float> t, r, s;
  int ct = 0, cr = 0, cs = 0;
  if (attrs.contains("TRANSLATION")) MEPACK_RETURN_IF_ERROR(reader.readFloats(attrs["TRANSLATION"].get<size_t>(), t, ct));
  if (attrs.contains("ROTATION")) MEPACK_RETURN_IF_ERROR(reader.readFloats(attrs["ROTATION"].get<size_t>(), r, cr));
  if (attrs.contains("SCALE")) MEPACK_RETURN_IF_ERROR(reader.readFloats(attrs["SCALE"].get<size_t>(), s, cs));
  size_t count = std::max({ct ? t.size() / size_t(ct) : 0, cr ? r.size() / size_t(cr) : 0, cs ? s.size() / size_t(cs) : 0});
  out.clear();
  for (size_t i = 0; i < count; ++i) {
    json node = json::object();
    if (ct == 3 && i * 3 + 2 < t.size()) node["translation"] = {t[i * 3], t[i * 3 + 1], t[i * 3 + 2]};
    if (cr == 4 && i * 4 + 3 < r.size()) node["rotation"] = {r[i * 4], r[i * 4 + 1], r[i * 4 + 2], r[i * 4 + 3]};
    if (cs == 3 && i * 3 + 2 < s.size()) node["scale"] = {s[i * 3], s[i * 3 + 1], s[i * 3 + 2]};
    out.push_back(nodeLocalMatrix(node));
  }
  return {};
}

}  // namespace

Result<DecodedGeometry> decodeGeometry(const GltfAsset& asset) {
  for (const json& name : arrayMember(asset.json, "extensionsRequired")) {
    std::string n = name.is_string() ? name.get<std::string>() : "";
    if (!decodableExtensions().count(n)) return Status::error("required extension " + n + " is not decodable here");
  }
  AccessorReader reader(asset);
  MEPACK_RETURN_IF_ERROR(decodeMeshoptViews(asset, reader));
  DecodedGeometry out;
  const json& meshes = arrayMember(asset.json, "meshes");
  out.meshes.resize(meshes.size());
  for (size_t m = 0; m < meshes.size(); ++m) {
    const json& prims = arrayMember(meshes[m], "primitives");
    for (size_t p = 0; p < prims.size(); ++p) {
      const json& prim = prims[p];
      LocalPrimitive lp;
      int mode = prim.value("mode", 4);
      if (mode != 4 && mode != 5 && mode != 6) {
        out.warnings.push_back("mesh " + std::to_string(m) + ": non-triangle primitive ignored");
        out.meshes[m].push_back(std::move(lp));
        continue;
      }
      const json& attrs = prim.value("attributes", json::object());
      const json* draco = nullptr;
      if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression"))
        draco = &prim["extensions"]["KHR_draco_mesh_compression"];
      if (draco) {
        Status s = decodeDracoPrimitive(asset, reader, *draco, lp);
        if (!s.ok()) return Status::error("mesh " + std::to_string(m) + ": " + s.message());
      }
      int comps = 0;
      if (lp.positions.empty() && attrs.contains("POSITION")) {
        MEPACK_RETURN_IF_ERROR(reader.readFloats(attrs["POSITION"].get<size_t>(), lp.positions, comps));
        if (comps != 3) return Status::error("mesh " + std::to_string(m) + ": POSITION is not VEC3");
      }
      if (lp.normals.empty() && attrs.contains("NORMAL")) {
        MEPACK_RETURN_IF_ERROR(reader.readFloats(attrs["NORMAL"].get<size_t>(), lp.normals, comps));
        if (comps != 3) lp.normals.clear();
      }
      if (!draco) {
        std::vector<uint32_t> idx;
        if (prim.contains("indices")) {
          MEPACK_RETURN_IF_ERROR(reader.readIndices(prim["indices"].get<size_t>(), idx));
        } else {
          idx.resize(lp.positions.size() / 3);
          for (size_t i = 0; i < idx.size(); ++i) idx[i] = uint32_t(i);
        }
        lp.indices = toTriangleList(idx, mode);
      }
      lp.indices.resize(lp.indices.size() / 3 * 3);
      size_t vc = lp.positions.size() / 3;
      for (uint32_t i : lp.indices)
        if (i >= vc) return Status::error("mesh " + std::to_string(m) + ": index out of range");
      out.meshes[m].push_back(std::move(lp));
    }
  }
  const json& nodes = arrayMember(asset.json, "nodes");
  for (size_t n = 0; n < nodes.size(); ++n) {
    const json& node = nodes[n];
    if (!node.is_object() || !node.contains("extensions") || !node["extensions"].contains("EXT_mesh_gpu_instancing")) continue;
    MEPACK_RETURN_IF_ERROR(readInstanceMatrices(reader, node["extensions"]["EXT_mesh_gpu_instancing"], out.node_instances[n]));
  }
  return out;
}

Result<WorldSoup> flattenToWorld(const GltfAsset& asset, const DecodedGeometry& geometry) {
  WorldSoup out;
  const json& nodes = arrayMember(asset.json, "nodes");
  out.counts.nodes = nodes.size();
  const json& scenes = arrayMember(asset.json, "scenes");
  std::vector<size_t> roots;
  if (!scenes.empty()) {
    size_t scene = asset.json.value("scene", size_t(0));
    if (scene >= scenes.size()) scene = 0;
    for (const json& r : arrayMember(scenes[scene], "nodes")) roots.push_back(r.get<size_t>());
  } else {
    for (size_t i = 0; i < nodes.size(); ++i) roots.push_back(i);  // no scene: every node is drawn
  }
  std::set<size_t> used_meshes;
  std::vector<std::pair<size_t, std::array<double, 16>>> stack;
  for (size_t r : roots) stack.emplace_back(r, nodeLocalMatrix(json::object()));
  size_t visited = 0;
  while (!stack.empty()) {
    auto [index, parent] = stack.back();
    stack.pop_back();
    if (index >= nodes.size()) return Status::error("node index out of range");
    if (++visited > nodes.size() * 4 + 16) return Status::error("node hierarchy has a cycle");
    const json& node = nodes[index];
    std::array<double, 16> world = mul(parent, nodeLocalMatrix(node));
    for (const json& c : arrayMember(node, "children")) stack.emplace_back(c.get<size_t>(), world);
    if (!node.contains("mesh")) continue;
    size_t mesh = node["mesh"].get<size_t>();
    if (mesh >= geometry.meshes.size()) return Status::error("node mesh index out of range");
    used_meshes.insert(mesh);
    std::vector<std::array<double, 16>> instances;
    auto found = geometry.node_instances.find(index);
    if (found != geometry.node_instances.end()) {
      instances = found->second;
      ++out.counts.instanced_nodes;
    } else {
      instances.push_back(nodeLocalMatrix(json::object()));
    }
    out.counts.draw_calls += geometry.meshes[mesh].size();
    for (const auto& inst : instances) {
      std::array<double, 16> m = mul(world, inst);
      for (const LocalPrimitive& prim : geometry.meshes[mesh]) {
        appendInstance(prim, m, out.soup, out.had_normals);
        out.counts.drawn_triangles += prim.indices.size() / 3;
      }
    }
  }
  out.counts.unique_meshes = used_meshes.size();
  for (size_t m : used_meshes)
    for (const LocalPrimitive& prim : geometry.meshes[m]) out.counts.stored_triangles += prim.indices.size() / 3;
  return out;
}

size_t storedTriangles(const GltfAsset& asset) {
  // A node stream (mepack's required mode) is expanded first: its mesh table may hold the meshes
  // and accessors (docs/extensions/MEPACK_nodes.md).
  json expanded;
  const json* source = &asset.json;
  if (asset.json.contains("extensions") && asset.json["extensions"].is_object() &&
      asset.json["extensions"].contains("MEPACK_nodes") && asset.json["extensions"]["MEPACK_nodes"].is_object() &&
      (asset.json["extensions"]["MEPACK_nodes"].contains("bufferView") ||
       asset.json["extensions"]["MEPACK_nodes"].value("compression", json()) == "properties") &&
      !asset.buffers.empty()) {
    GltfDocument doc{asset.json, asset.buffers[0]};
    if (expandMepackTables(doc).ok()) {
      expanded = std::move(doc.json);
      source = &expanded;
    }
  }
  const json& document = *source;
  const json& accessors = arrayMember(document, "accessors");
  const json& meshes = arrayMember(document, "meshes");
  auto accessorIndex = [&](const json& v) -> long long {
    return v.is_number_unsigned() && v.get<size_t>() < accessors.size() ? (long long)v.get<size_t>() : -1;
  };
  auto count = [&](long long a) -> size_t {
    if (a < 0 || !accessors[size_t(a)].is_object()) return 0;
    const json& c = accessors[size_t(a)].value("count", json());
    return c.is_number_unsigned() ? c.get<size_t>() : 0;
  };
  std::set<size_t> used;
  for (const json& node : arrayMember(document, "nodes"))
    if (node.is_object() && node.contains("mesh") && node["mesh"].is_number_unsigned() && node["mesh"].get<size_t>() < meshes.size())
      used.insert(node["mesh"].get<size_t>());
  // mepack's required mode sends its nodes as the MEPACK_nodes table: the meshes of its "mesh" column.
  if (document.contains("extensions") && document["extensions"].is_object() &&
      document["extensions"].contains("MEPACK_nodes") && document["extensions"]["MEPACK_nodes"].is_object()) {
    const json column = document["extensions"]["MEPACK_nodes"].value("mesh", json::array());
    for (const json& m : column)
      if (m.is_number_unsigned() && m.get<size_t>() < meshes.size()) used.insert(m.get<size_t>());
  }
  std::set<std::pair<long long, long long>> seen;  // (POSITION, indices) accessors
  size_t triangles = 0;
  for (size_t m : used) {
    if (!meshes[m].is_object()) continue;
    for (const json& prim : arrayMember(meshes[m], "primitives")) {
      if (!prim.is_object()) continue;
      const json& attributes = prim.value("attributes", json::object());
      const long long position = attributes.is_object() ? accessorIndex(attributes.value("POSITION", json())) : -1;
      const long long indices = accessorIndex(prim.value("indices", json()));
      if (position < 0) continue;
      if (!seen.insert({position, indices}).second) continue;
      const size_t n = indices >= 0 ? count(indices) : count(position);
      const json& mode_value = prim.value("mode", json(4));
      const int mode = mode_value.is_number_integer() ? mode_value.get<int>() : 4;
      if (mode == 4) triangles += n / 3;
      else if (mode == 5 || mode == 6) triangles += n >= 3 ? n - 2 : 0;
    }
  }
  return triangles;
}

Status decodeBytesForTiming(const std::vector<uint8_t>& bytes) {
  auto asset = parseGlb(bytes);
  if (!asset.ok()) return asset.status();
  auto geometry = decodeGeometry(asset.value());
  return geometry.ok() ? Status() : geometry.status();
}

Result<WorldSoup> decodeFileToWorld(const std::string& path, double* decode_seconds) {
  double start = nowSeconds();
  auto asset = readGltfAsset(path);
  if (!asset.ok()) return asset.status();
  auto geometry = decodeGeometry(asset.value());
  if (!geometry.ok()) return Status::error(path + ": " + geometry.error());
  if (decode_seconds) *decode_seconds = nowSeconds() - start;
  return flattenToWorld(asset.value(), geometry.value());
}

WorldSoup modelToWorld(const Model& model) {
  WorldSoup out;
  std::set<int32_t> used;
  for (const Component& c : model.components) {
    if (c.mesh < 0 || size_t(c.mesh) >= model.meshes.size()) continue;
    used.insert(c.mesh);
    const Mesh& mesh = model.meshes[size_t(c.mesh)];
    out.counts.draw_calls += mesh.primitives.size();
    std::array<double, 16> m;
    std::copy(c.transform.begin(), c.transform.end(), m.begin());
    for (const Primitive& p : mesh.primitives) {
      LocalPrimitive lp{p.positions, p.normals, p.indices};
      appendInstance(lp, m, out.soup, out.had_normals);
      out.counts.drawn_triangles += p.triangleCount();
    }
  }
  out.counts.nodes = model.components.size();
  out.counts.unique_meshes = used.size();
  for (int32_t m : used) out.counts.stored_triangles += model.meshes[size_t(m)].triangleCount();
  return out;
}

}  // namespace mepack::compare
