// The meshoptimizer codec through libmeshoptimizer 0.18, as EXT_meshopt_compression on the
// raw baseline, with KHR_mesh_quantization (the layout gltfpack -c writes, minus its scene
// changes: nodes, names and extras stay as in the baseline).
//
// Per primitive: vertex cache and fetch order (meshopt_optimizeVertexCache, ...FetchRemap),
// positions as 14-bit integers in int16 (the mesh's bounding cube, dequantized by the node's
// matrix, uniform scale so normals stay valid), normals as int8 normalized, colours as uint8
// normalized, texture coordinates kept float; then every vertex stream goes through
// meshopt_encodeVertexBuffer and indices through meshopt_encodeIndexBuffer. The transmission
// cost is the file after gzip, which the harness measures for every contender.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include <meshoptimizer.h>

#include "compare/contender.h"
#include "compare/gltf_asset.h"
#include "compare/gltf_rewrite.h"
#include "compare/io_util.h"
#include "compare/standard_codecs.h"

namespace mepack::compare {
namespace {

using nlohmann::json;

constexpr int kPositionBits = 14;
constexpr float kPositionMax = float((1 << (kPositionBits - 1)) - 1);  // 8191

template <class T>
std::vector<uint8_t> asBytes(const std::vector<T>& v) {
  std::vector<uint8_t> out(v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
  return out;
}

int8_t snorm8(float v) { return int8_t(std::lround(std::clamp(v, -1.f, 1.f) * 127.f)); }
uint8_t unorm8(float v) { return uint8_t(std::lround(std::clamp(v, 0.f, 1.f) * 255.f)); }

std::array<double, 16> mul(const std::array<double, 16>& a, const std::array<double, 16>& b) {
  std::array<double, 16> r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row)
      for (int k = 0; k < 4; ++k) r[c * 4 + row] += a[k * 4 + row] * b[c * 4 + k];
  return r;
}

// Step 1: quantize and reorder every primitive; the new views carry a marker for step 2.
Status quantize(GltfAsset& out, const GltfAsset& raw) {
  AccessorReader reader(raw);
  json& meshes = out.json["meshes"];
  json& nodes = out.json["nodes"];
  for (const json& node : nodes)
    if (node.contains("extensions") && node["extensions"].contains("EXT_mesh_gpu_instancing"))
      return Status::error("raw GLB uses EXT_mesh_gpu_instancing; this adapter dequantizes through node matrices");
  for (size_t m = 0; m < meshes.size(); ++m) {
    json& prims = meshes[m]["primitives"];
    // The mesh's bounding cube: one dequantization transform shared by its primitives.
    std::array<float, 3> lo = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
    std::array<float, 3> hi = {-lo[0], -lo[1], -lo[2]};
    std::vector<std::vector<float>> positions(prims.size());
    for (size_t p = 0; p < prims.size(); ++p) {
      if (!prims[p]["attributes"].contains("POSITION")) return Status::error("primitive without POSITION");
      int c = 0;
      MEPACK_RETURN_IF_ERROR(reader.readFloats(prims[p]["attributes"]["POSITION"].get<size_t>(), positions[p], c));
      for (size_t i = 0; i + 2 < positions[p].size(); i += 3)
        for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], positions[p][i + k]); hi[k] = std::max(hi[k], positions[p][i + k]); }
    }
    double center[3], half = 0;
    for (int k = 0; k < 3; ++k) {
      center[k] = lo[k] <= hi[k] ? 0.5 * (double(lo[k]) + hi[k]) : 0.0;
      half = std::max(half, lo[k] <= hi[k] ? 0.5 * (double(hi[k]) - lo[k]) : 0.0);
    }
    if (half <= 0) half = 1;
    double step = half / kPositionMax;
    for (size_t p = 0; p < prims.size(); ++p) {
      json& prim = prims[p];
      if (prim.value("mode", 4) != 4) return Status::error("non-triangle primitive");
      const json old_attrs = prim["attributes"];
      size_t n = positions[p].size() / 3;
      std::vector<uint32_t> idx;
      if (prim.contains("indices")) MEPACK_RETURN_IF_ERROR(reader.readIndices(prim["indices"].get<size_t>(), idx));
      else { idx.resize(n); for (size_t i = 0; i < n; ++i) idx[i] = uint32_t(i); }
      for (uint32_t i : idx) if (i >= n) return Status::error("index out of range in raw GLB");
      std::vector<float> normals, uvs, colors;
      int nc = 0, uc = 0, cc = 0;
      if (old_attrs.contains("NORMAL")) MEPACK_RETURN_IF_ERROR(reader.readFloats(old_attrs["NORMAL"].get<size_t>(), normals, nc));
      if (old_attrs.contains("TEXCOORD_0")) MEPACK_RETURN_IF_ERROR(reader.readFloats(old_attrs["TEXCOORD_0"].get<size_t>(), uvs, uc));
      if (old_attrs.contains("COLOR_0")) MEPACK_RETURN_IF_ERROR(reader.readFloats(old_attrs["COLOR_0"].get<size_t>(), colors, cc));
      // Reorder for the vertex cache, then vertices in first-use order (helps the codec).
      if (!idx.empty()) meshopt_optimizeVertexCache(idx.data(), idx.data(), idx.size(), n);
      std::vector<uint32_t> remap(n);
      size_t unique = idx.empty() ? n : meshopt_optimizeVertexFetchRemap(remap.data(), idx.data(), idx.size(), n);
      if (idx.empty()) for (size_t i = 0; i < n; ++i) remap[i] = uint32_t(i);
      for (uint32_t& i : idx) i = remap[i];
      auto remapStream = [&](const std::vector<float>& src, int comps) {
        std::vector<float> dst(unique * size_t(comps));
        for (size_t v = 0; v < n; ++v)
          if (remap[v] != ~0u) std::copy_n(&src[v * comps], comps, &dst[size_t(remap[v]) * comps]);
        return dst;
      };
      std::vector<float> pos = remapStream(positions[p], 3);
      json attrs = json::object();
      std::vector<int16_t> qpos(unique * 4, 0);
      int16_t qmin[3] = {32767, 32767, 32767}, qmax[3] = {-32767, -32767, -32767};
      for (size_t v = 0; v < unique; ++v)
        for (int k = 0; k < 3; ++k) {
          int16_t q = int16_t(std::lround(std::clamp((pos[v * 3 + k] - center[k]) / step, -double(kPositionMax), double(kPositionMax))));
          qpos[v * 4 + k] = q;
          qmin[k] = std::min(qmin[k], q);
          qmax[k] = std::max(qmax[k], q);
        }
      auto marked = [&](size_t view, const char* mode) { out.json["bufferViews"][view]["extras"] = {{"mepack_meshopt", mode}}; };
      size_t view = appendBufferView(out, asBytes(qpos), 34962, 8);
      marked(view, "ATTRIBUTES");
      attrs["POSITION"] = appendAccessor(out, {{"bufferView", view}, {"componentType", 5122}, {"count", unique}, {"type", "VEC3"},
                                               {"min", {qmin[0], qmin[1], qmin[2]}}, {"max", {qmax[0], qmax[1], qmax[2]}}});
      if (nc == 3) {
        std::vector<float> nrm = remapStream(normals, 3);
        std::vector<int8_t> qn(unique * 4, 0);
        for (size_t v = 0; v < unique; ++v)
          for (int k = 0; k < 3; ++k) qn[v * 4 + k] = snorm8(nrm[v * 3 + k]);
        view = appendBufferView(out, asBytes(qn), 34962, 4);
        marked(view, "ATTRIBUTES");
        attrs["NORMAL"] = appendAccessor(out, {{"bufferView", view}, {"componentType", 5120}, {"normalized", true}, {"count", unique}, {"type", "VEC3"}});
      }
      if (uc == 2) {
        std::vector<float> uv = remapStream(uvs, 2);
        view = appendBufferView(out, asBytes(uv), 34962, 8);
        marked(view, "ATTRIBUTES");
        attrs["TEXCOORD_0"] = appendAccessor(out, {{"bufferView", view}, {"componentType", 5126}, {"count", unique}, {"type", "VEC2"}});
      }
      if (cc == 3 || cc == 4) {
        std::vector<float> col = remapStream(colors, cc);
        std::vector<uint8_t> qc(unique * 4, 255);
        for (size_t v = 0; v < unique; ++v)
          for (int k = 0; k < cc; ++k) qc[v * 4 + k] = unorm8(col[v * cc + k]);
        view = appendBufferView(out, qc, 34962, 4);
        marked(view, "ATTRIBUTES");
        attrs["COLOR_0"] = appendAccessor(out, {{"bufferView", view}, {"componentType", 5121}, {"normalized", true}, {"count", unique}, {"type", "VEC4"}});
      }
      prim["attributes"] = attrs;
      if (!idx.empty()) {
        std::vector<uint8_t> bytes;
        int type = 5125;
        if (unique < 65536) {
          std::vector<uint16_t> i16(idx.begin(), idx.end());
          bytes = asBytes(i16);
          type = 5123;
        } else {
          bytes = asBytes(idx);
        }
        view = appendBufferView(out, bytes, 34963);
        marked(view, idx.size() % 3 == 0 ? "TRIANGLES" : "INDICES");
        prim["indices"] = appendAccessor(out, {{"bufferView", view}, {"componentType", type}, {"count", idx.size()}, {"type", "SCALAR"}});
      }
    }
    // Dequantization in the nodes that draw this mesh: local * T(center) * S(step).
    std::array<double, 16> dequant = {step, 0, 0, 0, 0, step, 0, 0, 0, 0, step, 0, center[0], center[1], center[2], 1};
    size_t node_count = nodes.size();
    for (size_t i = 0; i < node_count; ++i) {
      if (!nodes[i].contains("mesh") || nodes[i]["mesh"].get<size_t>() != m) continue;
      if (nodes[i].contains("children") && !nodes[i]["children"].empty()) {
        // A child keeps the dequantization away from the node's own children.
        json child = {{"mesh", m}, {"matrix", dequant}};
        nodes[i].erase("mesh");
        nodes.push_back(child);
        nodes[i]["children"].push_back(nodes.size() - 1);
        continue;
      }
      std::array<double, 16> local = nodeLocalMatrix(nodes[i]);
      nodes[i].erase("translation");
      nodes[i].erase("rotation");
      nodes[i].erase("scale");
      nodes[i]["matrix"] = mul(local, dequant);
    }
  }
  pruneAndCompact(out);
  addExtensionUsed(out, "KHR_mesh_quantization", true);
  return {};
}

// Step 2: meshopt-encode every marked view into buffer 0; their plain bytes move to a
// fallback buffer without data, as EXT_meshopt_compression's required mode specifies.
Status compressViews(GltfAsset& out) {
  json& views = out.json["bufferViews"];
  const std::vector<uint8_t> old = out.buffers[0];
  std::vector<uint8_t> bin;
  size_t fallback = 0;
  // Index views: the accessor's component size is the view's element size.
  std::vector<size_t> element_size(views.size(), 4);
  for (const json& a : out.json["accessors"])
    if (a.contains("bufferView") && a["bufferView"].get<size_t>() < views.size())
      element_size[a["bufferView"].get<size_t>()] = size_t(componentBytes(a.value("componentType", 5125)));
  for (size_t vi = 0; vi < views.size(); ++vi) {
    json& v = views[vi];
    size_t off = v.value("byteOffset", size_t(0)), len = v.value("byteLength", size_t(0));
    if (off > old.size() || len > old.size() - off) return Status::error("bufferView past end");
    const uint8_t* src = old.data() + off;
    while (bin.size() % 4) bin.push_back(0);
    std::string mode = v.contains("extras") ? v["extras"].value("mepack_meshopt", "") : "";
    if (mode.empty()) {
      v["byteOffset"] = bin.size();
      bin.insert(bin.end(), src, src + len);
      continue;
    }
    v.erase("extras");
    std::vector<uint8_t> enc;
    size_t stride, count;
    if (mode == "ATTRIBUTES") {
      stride = v.value("byteStride", size_t(4));
      count = len / stride;
      enc.resize(meshopt_encodeVertexBufferBound(count, stride));
      enc.resize(meshopt_encodeVertexBuffer(enc.data(), enc.size(), src, count, stride));
    } else {
      stride = element_size[vi];
      count = len / stride;
      std::vector<uint32_t> idx(count);
      for (size_t i = 0; i < count; ++i) {
        if (stride == 2) { uint16_t x; std::memcpy(&x, src + i * 2, 2); idx[i] = x; }
        else std::memcpy(&idx[i], src + i * 4, 4);
      }
      uint32_t max_index = idx.empty() ? 0 : *std::max_element(idx.begin(), idx.end());
      if (mode == "TRIANGLES") {
        enc.resize(meshopt_encodeIndexBufferBound(count, size_t(max_index) + 1));
        enc.resize(meshopt_encodeIndexBuffer(enc.data(), enc.size(), idx.data(), count));
      } else {
        enc.resize(meshopt_encodeIndexSequenceBound(count, size_t(max_index) + 1));
        enc.resize(meshopt_encodeIndexSequence(enc.data(), enc.size(), idx.data(), count));
      }
    }
    if (enc.empty()) return Status::error("meshopt encode failed");
    json ext = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", enc.size()}, {"byteStride", stride}, {"count", count}, {"mode", mode}};
    bin.insert(bin.end(), enc.begin(), enc.end());
    fallback = (fallback + 3) / 4 * 4;
    v["buffer"] = 1;
    v["byteOffset"] = fallback;
    fallback += len;
    v["extensions"]["EXT_meshopt_compression"] = ext;
  }
  out.buffers[0] = bin;
  out.json["buffers"][0]["byteLength"] = bin.size();
  out.json["buffers"][1] = {{"byteLength", fallback}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}};
  out.buffers.resize(2);
  out.buffers[1].clear();
  addExtensionUsed(out, "EXT_meshopt_compression", true);
  return {};
}

}  // namespace

Result<GltfAsset> encodeMeshoptAsset(const GltfAsset& raw) {
  if (raw.buffers.size() != 1) return Status::error("input GLB must have exactly one buffer");
  GltfAsset out = raw;
  MEPACK_RETURN_IF_ERROR(quantize(out, raw));
  MEPACK_RETURN_IF_ERROR(compressViews(out));
  return out;
}

namespace {

class MeshoptContender : public Contender {
 public:
  std::string name() const override { return "meshopt"; }
  std::string family() const override { return "meshopt"; }
  std::string description() const override {
    return "libmeshoptimizer 0.18 vertex/index codec, 14-bit positions, 8-bit normals, KHR_mesh_quantization + EXT_meshopt_compression";
  }
  ContenderRun run(const ContenderInput& in) const override {
    ContenderRun r;
    r.output_path = (std::filesystem::path(in.work_dir) / "meshopt.glb").string();
    r.command = "meshopt_optimizeVertexCache/FetchRemap + meshopt_encodeVertexBuffer/IndexBuffer per stream";
    auto raw = readGltfAsset(in.raw_glb);
    if (!raw.ok()) { r.status = raw.status(); return r; }
    Result<GltfAsset> out = Status::error("not run");
    for (int i = 0; anotherRun(in, r.encode_seconds); ++i) {
      double t = nowSeconds();
      out = encodeMeshoptAsset(raw.value());
      r.encode_seconds.push_back(nowSeconds() - t);
      if (!out.ok()) { r.status = out.status(); return r; }
    }
    r.status = writeGlb(out.value(), r.output_path);
    return r;
  }
};

}  // namespace

ContenderList makeMeshoptContenders() {
  ContenderList list;
  list.push_back(std::make_unique<MeshoptContender>());
  return list;
}

}  // namespace mepack::compare
