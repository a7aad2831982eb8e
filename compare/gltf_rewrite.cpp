#include "compare/gltf_rewrite.h"

#include <functional>

namespace mepack::compare {
namespace {

using nlohmann::json;

// Calls f on every json value that holds an accessor index.
void forEachAccessorRef(json& j, const std::function<void(json&)>& f) {
  for (json& mesh : j["meshes"]) {
    for (json& prim : mesh["primitives"]) {
      if (prim.contains("indices")) f(prim["indices"]);
      if (prim.contains("attributes")) for (auto& [k, v] : prim["attributes"].items()) f(v);
      if (prim.contains("targets")) for (json& t : prim["targets"]) for (auto& [k, v] : t.items()) f(v);
    }
  }
  for (json& node : j["nodes"]) {
    if (node.contains("extensions") && node["extensions"].contains("EXT_mesh_gpu_instancing")) {
      json& ext = node["extensions"]["EXT_mesh_gpu_instancing"];
      if (ext.contains("attributes")) for (auto& [k, v] : ext["attributes"].items()) f(v);
    }
  }
  for (json& skin : j["skins"]) if (skin.contains("inverseBindMatrices")) f(skin["inverseBindMatrices"]);
  for (json& anim : j["animations"]) {
    for (json& s : anim["samplers"]) {
      if (s.contains("input")) f(s["input"]);
      if (s.contains("output")) f(s["output"]);
    }
  }
}

void forEachViewRef(json& j, const std::function<void(json&)>& f) {
  for (json& a : j["accessors"]) {
    if (a.contains("bufferView")) f(a["bufferView"]);
    if (a.contains("sparse")) {
      f(a["sparse"]["indices"]["bufferView"]);
      f(a["sparse"]["values"]["bufferView"]);
    }
  }
  for (json& img : j["images"]) if (img.contains("bufferView")) f(img["bufferView"]);
  for (json& mesh : j["meshes"])
    for (json& prim : mesh["primitives"])
      if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression"))
        f(prim["extensions"]["KHR_draco_mesh_compression"]["bufferView"]);
}

// Makes sure the arrays the walkers index exist, so json's operator[] does not insert nulls.
void ensureArrays(json& j) {
  for (const char* k : {"meshes", "nodes", "skins", "animations", "accessors", "images", "bufferViews"})
    if (!j.contains(k)) j[k] = json::array();
}

void dropEmptyArrays(json& j) {
  for (const char* k : {"meshes", "nodes", "skins", "animations", "accessors", "images", "bufferViews"})
    if (j.contains(k) && j[k].is_array() && j[k].empty()) j.erase(k);
}

}  // namespace

size_t appendBufferView(GltfAsset& asset, const std::vector<uint8_t>& bytes, int target, size_t stride) {
  if (asset.buffers.empty()) {
    asset.buffers.emplace_back();
    asset.json["buffers"] = json::array({json{{"byteLength", 0}}});
  }
  std::vector<uint8_t>& bin = asset.buffers[0];
  while (bin.size() % 4) bin.push_back(0);
  json view = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes.size()}};
  if (target) view["target"] = target;
  if (stride) view["byteStride"] = stride;
  bin.insert(bin.end(), bytes.begin(), bytes.end());
  asset.json["buffers"][0]["byteLength"] = bin.size();
  if (!asset.json.contains("bufferViews")) asset.json["bufferViews"] = json::array();
  asset.json["bufferViews"].push_back(view);
  return asset.json["bufferViews"].size() - 1;
}

size_t appendAccessor(GltfAsset& asset, json accessor) {
  if (!asset.json.contains("accessors")) asset.json["accessors"] = json::array();
  asset.json["accessors"].push_back(std::move(accessor));
  return asset.json["accessors"].size() - 1;
}

void pruneAndCompact(GltfAsset& asset) {
  json& j = asset.json;
  ensureArrays(j);
  // Accessors.
  std::vector<int> used(j["accessors"].size(), 0);
  forEachAccessorRef(j, [&](json& v) { if (v.is_number() && v.get<size_t>() < used.size()) used[v.get<size_t>()] = 1; });
  std::vector<int> remap(used.size(), -1);
  json accessors = json::array();
  for (size_t i = 0; i < used.size(); ++i)
    if (used[i]) { remap[i] = int(accessors.size()); accessors.push_back(j["accessors"][i]); }
  j["accessors"] = accessors;
  forEachAccessorRef(j, [&](json& v) { if (v.is_number()) v = remap[v.get<size_t>()]; });
  // BufferViews, and buffer 0 rebuilt from the views that remain.
  std::vector<int> vused(j["bufferViews"].size(), 0);
  forEachViewRef(j, [&](json& v) { if (v.is_number() && v.get<size_t>() < vused.size()) vused[v.get<size_t>()] = 1; });
  std::vector<int> vremap(vused.size(), -1);
  json views = json::array();
  std::vector<uint8_t> bin;
  const std::vector<uint8_t> empty;
  const std::vector<uint8_t>& old_bin = asset.buffers.empty() ? empty : asset.buffers[0];
  for (size_t i = 0; i < vused.size(); ++i) {
    if (!vused[i]) continue;
    json view = j["bufferViews"][i];
    if (view.value("buffer", 0) == 0) {
      size_t off = view.value("byteOffset", size_t(0)), len = view.value("byteLength", size_t(0));
      while (bin.size() % 4) bin.push_back(0);
      view["byteOffset"] = bin.size();
      if (off <= old_bin.size() && len <= old_bin.size() - off)
        bin.insert(bin.end(), old_bin.begin() + std::ptrdiff_t(off), old_bin.begin() + std::ptrdiff_t(off + len));
    }
    vremap[i] = int(views.size());
    views.push_back(view);
  }
  j["bufferViews"] = views;
  forEachViewRef(j, [&](json& v) { if (v.is_number()) v = vremap[v.get<size_t>()]; });
  if (!asset.buffers.empty()) {
    asset.buffers[0] = bin;
    j["buffers"][0]["byteLength"] = bin.size();
  }
  dropEmptyArrays(j);
}

void addExtensionUsed(GltfAsset& asset, const std::string& name, bool required) {
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (std::string(key) == "extensionsRequired" && !required) continue;
    json& list = asset.json[key];
    if (!list.is_array()) list = json::array();
    bool found = false;
    for (const json& e : list) found = found || e == name;
    if (!found) list.push_back(name);
  }
}

}  // namespace mepack::compare
