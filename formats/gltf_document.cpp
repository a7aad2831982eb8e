#include "formats/gltf_document.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include <cstdio>
#include <unistd.h>

namespace mepack {

using nlohmann::json;

namespace {

constexpr uint32_t kGlbMagic = 0x46546C67, kChunkJson = 0x4E4F534A, kChunkBin = 0x004E4942;

uint32_t readU32(const uint8_t* p) { return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; }
void putU32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

int componentSize(int type) {
  switch (type) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    case 5125: case 5126: return 4;
    default: return 0;
  }
}
int componentCount(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4" || type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  return 0;
}

bool decodeBase64(const std::string& in, std::vector<uint8_t>& out) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  uint32_t acc = 0;
  int bits = 0;
  for (char c : in) {
    if (c == '=') break;
    int v = val(c);
    if (v < 0) return false;
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(uint8_t(acc >> bits));
    }
  }
  return true;
}

Result<std::vector<uint8_t>> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return bytes;
}

// Temporary file in the same folder, then rename: a failure never leaves a half-written output.
Status writeAtomically(const std::string& path, const void* data, size_t size) {
  std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Status::error(path + ": cannot write");
  bool ok = std::fwrite(data, 1, size, f) == size;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Status::error(path + ": cannot write");
  }
  return Status();
}

}  // namespace

Result<GltfDocument> parseGlb(const uint8_t* data, size_t size) {
  if (size < 20 || readU32(data) != kGlbMagic) return Status::error("not a GLB file (bad magic)");
  if (readU32(data + 4) != 2) return Status::error("GLB version is not 2");
  size_t length = readU32(data + 8);
  if (length > size) return Status::error("truncated GLB: header length past end of file");
  if (length < 20) return Status::error("GLB: header length shorter than the header");
  size_t json_length = readU32(data + 12);
  if (readU32(data + 16) != kChunkJson) return Status::error("GLB: first chunk is not JSON");
  if (json_length > length - 20) return Status::error("truncated GLB: JSON chunk past end");
  GltfDocument doc;
  doc.json = json::parse(data + 20, data + 20 + json_length, nullptr, false);
  if (doc.json.is_discarded() || !doc.json.is_object()) return Status::error("GLB: JSON chunk is not a JSON object");
  size_t pos = 20 + ((json_length + 3) & ~size_t(3));
  if (pos + 8 <= length) {
    size_t bin_length = readU32(data + pos);
    if (readU32(data + pos + 4) == kChunkBin) {
      if (bin_length > length - pos - 8) return Status::error("truncated GLB: BIN chunk past end");
      doc.bin.assign(data + pos + 8, data + pos + 8 + bin_length);
    }
  }
  return doc;
}

Result<GltfDocument> readGltfDocument(const std::string& path) {
  Result<std::vector<uint8_t>> bytes = readFile(path);
  if (!bytes.ok()) return bytes.status();
  const std::vector<uint8_t>& b = bytes.value();
  if (b.size() >= 4 && readU32(b.data()) == kGlbMagic) {
    Result<GltfDocument> doc = parseGlb(b.data(), b.size());
    if (!doc.ok()) return Status::error(path + ": " + doc.error());
    return doc;
  }
  GltfDocument doc;
  doc.json = json::parse(b.begin(), b.end(), nullptr, false);
  if (doc.json.is_discarded() || !doc.json.is_object()) return Status::error(path + ": not glTF JSON or GLB");
  const json buffers = doc.json.value("buffers", json::array());
  if (buffers.size() > 1) return Status::error(path + ": more than one buffer is not supported");
  if (buffers.size() == 1 && buffers[0].contains("uri") && buffers[0]["uri"].is_string()) {
    std::string uri = buffers[0]["uri"];
    if (uri.rfind("data:", 0) == 0) {
      size_t comma = uri.find(',');
      if (comma == std::string::npos || !decodeBase64(uri.substr(comma + 1), doc.bin)) {
        return Status::error(path + ": bad data URI in buffer 0");
      }
    } else {
      std::filesystem::path bin = std::filesystem::path(path).parent_path() / uri;
      Result<std::vector<uint8_t>> data = readFile(bin.string());
      if (!data.ok()) return Status::error(path + ": buffer 0: " + data.error());
      doc.bin = data.take();
    }
    doc.json["buffers"][0].erase("uri");
  }
  return doc;
}

std::vector<uint8_t> serializeGlb(GltfDocument& doc) {
  if (!doc.bin.empty()) {
    if (!doc.json.contains("buffers") || doc.json["buffers"].empty()) doc.json["buffers"] = json::array({json::object()});
    doc.json["buffers"][0]["byteLength"] = doc.bin.size();
  }
  std::string text = doc.json.dump();
  while (text.size() % 4) text += ' ';
  size_t bin_padded = (doc.bin.size() + 3) & ~size_t(3);
  std::vector<uint8_t> out;
  size_t total = 12 + 8 + text.size() + (doc.bin.empty() ? 0 : 8 + bin_padded);
  out.reserve(total);
  putU32(out, kGlbMagic);
  putU32(out, 2);
  putU32(out, uint32_t(total));
  putU32(out, uint32_t(text.size()));
  putU32(out, kChunkJson);
  out.insert(out.end(), text.begin(), text.end());
  if (!doc.bin.empty()) {
    putU32(out, uint32_t(bin_padded));
    putU32(out, kChunkBin);
    out.insert(out.end(), doc.bin.begin(), doc.bin.end());
    out.resize(total, 0);
  }
  return out;
}

Status writeGltfDocument(GltfDocument& doc, const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext == ".gltf") {
    if (!doc.bin.empty()) {
      std::string bin_name = std::filesystem::path(path).stem().string() + ".bin";
      std::string bin_path = (std::filesystem::path(path).parent_path() / bin_name).string();
      doc.json["buffers"][0]["byteLength"] = doc.bin.size();
      doc.json["buffers"][0]["uri"] = bin_name;
      MEPACK_RETURN_IF_ERROR(writeAtomically(bin_path, doc.bin.data(), doc.bin.size()));
    }
    std::string text = doc.json.dump();
    if (!doc.bin.empty()) doc.json["buffers"][0].erase("uri");
    return writeAtomically(path, text.data(), text.size());
  }
  std::vector<uint8_t> bytes = serializeGlb(doc);
  return writeAtomically(path, bytes.data(), bytes.size());
}

Result<AccessorData> readAccessor(const GltfDocument& doc, size_t index) {
  static const json kEmpty = json::array();
  const json& accessors = doc.json.contains("accessors") ? doc.json["accessors"] : kEmpty;
  if (index >= accessors.size() || !accessors[index].is_object()) return Status::error("accessor index out of range");
  const json& a = accessors[index];
  AccessorData out;
  out.component_type = a.value("componentType", 0);
  out.components = componentCount(a.value("type", ""));
  int csize = componentSize(out.component_type);
  if (!csize || !out.components) return Status::error("accessor " + std::to_string(index) + ": bad type");
  if (!a.contains("count") || !isIndex(a["count"])) return Status::error("accessor " + std::to_string(index) + ": bad count");
  out.count = a["count"].get<size_t>();
  bool normalized = a.value("normalized", false);
  size_t element = size_t(csize) * size_t(out.components);
  if (!a.contains("bufferView")) {
    if (out.count > (size_t(1) << 24)) return Status::error("accessor without data is too large");
    out.values.assign(out.count * size_t(out.components), 0.0);
    return out;
  }
  const json& views = doc.json.contains("bufferViews") ? doc.json["bufferViews"] : kEmpty;
  size_t vi = a.value("bufferView", size_t(-1));
  if (vi >= views.size()) return Status::error("accessor " + std::to_string(index) + ": bufferView out of range");
  const json& v = views[vi];
  if (v.value("buffer", 0) != 0) return Status::error("accessor " + std::to_string(index) + ": data not in buffer 0");
  size_t view_offset = v.value("byteOffset", size_t(0)), view_length = v.value("byteLength", size_t(0));
  size_t stride = v.value("byteStride", size_t(0));
  if (!stride) stride = element;
  size_t offset = a.value("byteOffset", size_t(0));
  if (view_offset > doc.bin.size() || view_length > doc.bin.size() - view_offset) {
    return Status::error("bufferView " + std::to_string(vi) + " past the end of the buffer");
  }
  if (out.count && (offset > view_length || (out.count - 1) > (view_length - offset) / stride ||
                    (out.count - 1) * stride + element > view_length - offset)) {
    return Status::error("accessor " + std::to_string(index) + " past the end of its bufferView");
  }
  out.values.resize(out.count * size_t(out.components));
  const uint8_t* base = doc.bin.data() + view_offset + offset;
  for (size_t i = 0; i < out.count; ++i) {
    const uint8_t* e = base + i * stride;
    for (int c = 0; c < out.components; ++c) {
      const uint8_t* p = e + c * csize;
      double x = 0;
      switch (out.component_type) {
        case 5120: { int8_t t; std::memcpy(&t, p, 1); x = normalized ? std::max(-1.0, t / 127.0) : t; break; }
        case 5121: { uint8_t t = *p; x = normalized ? t / 255.0 : t; break; }
        case 5122: { int16_t t; std::memcpy(&t, p, 2); x = normalized ? std::max(-1.0, t / 32767.0) : t; break; }
        case 5123: { uint16_t t; std::memcpy(&t, p, 2); x = normalized ? t / 65535.0 : t; break; }
        case 5125: { uint32_t t; std::memcpy(&t, p, 4); x = t; break; }
        case 5126: { float t; std::memcpy(&t, p, 4); x = t; break; }
      }
      out.values[i * size_t(out.components) + size_t(c)] = x;
    }
  }
  return out;
}

int appendBufferView(GltfDocument& doc, const void* data, size_t size, int target) {
  size_t offset = (doc.bin.size() + 3) & ~size_t(3);
  doc.bin.resize(offset + size);
  if (size) std::memcpy(doc.bin.data() + offset, data, size);
  json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", size}};
  if (target) view["target"] = target;
  if (!doc.json.contains("buffers") || doc.json["buffers"].empty()) doc.json["buffers"] = json::array({json::object()});
  doc.json["buffers"][0]["byteLength"] = doc.bin.size();
  doc.json["bufferViews"].push_back(std::move(view));
  return int(doc.json["bufferViews"].size() - 1);
}

int appendAccessor(GltfDocument& doc, json accessor) {
  doc.json["accessors"].push_back(std::move(accessor));
  return int(doc.json["accessors"].size() - 1);
}

void compactDocument(GltfDocument& doc) {
  json& j = doc.json;
  size_t accessor_count = j.contains("accessors") ? j["accessors"].size() : 0;
  size_t view_count = j.contains("bufferViews") ? j["bufferViews"].size() : 0;
  std::vector<char> used_accessor(accessor_count, 0), used_view(view_count, 0);
  auto markAccessor = [&](const json& v) {
    if (isIndex(v) && v.get<size_t>() < accessor_count) used_accessor[v.get<size_t>()] = 1;
  };
  // Accessor references.
  static const json kNone;
  auto field = [](const json& obj, const char* key) -> const json& {
    return obj.is_object() && obj.contains(key) ? obj[key] : kNone;
  };
  for (const json& mesh : field(j, "meshes")) {
    for (const json& prim : field(mesh, "primitives")) {
      for (const auto& item : field(prim, "attributes").items()) markAccessor(item.value());
      markAccessor(field(prim, "indices"));
      for (const json& target : field(prim, "targets"))
        for (const auto& item : target.items()) markAccessor(item.value());
    }
  }
  for (const json& node : field(j, "nodes")) {
    const json& inst = field(field(node, "extensions"), "EXT_mesh_gpu_instancing");
    for (const auto& item : field(inst, "attributes").items()) markAccessor(item.value());
  }
  for (const json& skin : field(j, "skins")) markAccessor(field(skin, "inverseBindMatrices"));
  for (const json& anim : field(j, "animations")) {
    for (const json& s : field(anim, "samplers")) {
      markAccessor(field(s, "input"));
      markAccessor(field(s, "output"));
    }
  }
  // Accessor renumbering.
  std::vector<int64_t> accessor_map(accessor_count, -1);
  json accessors = json::array();
  for (size_t i = 0; i < accessor_count; ++i) {
    if (!used_accessor[i]) continue;
    accessor_map[i] = int64_t(accessors.size());
    accessors.push_back(j["accessors"][i]);
  }
  auto remapAccessor = [&](json& v) {
    if (isIndex(v) && v.get<size_t>() < accessor_count) v = accessor_map[v.get<size_t>()];
  };
  if (j.contains("meshes")) for (json& mesh : j["meshes"]) {
    if (mesh.contains("primitives")) for (json& prim : mesh["primitives"]) {
      if (prim.contains("attributes")) for (auto& [k, v] : prim["attributes"].items()) remapAccessor(v);
      if (prim.contains("indices")) remapAccessor(prim["indices"]);
      if (prim.contains("targets")) for (json& target : prim["targets"]) for (auto& [k, v] : target.items()) remapAccessor(v);
    }
  }
  if (j.contains("nodes")) {
    for (json& node : j["nodes"]) {
      if (node.contains("extensions") && node["extensions"].contains("EXT_mesh_gpu_instancing")) {
        json& inst = node["extensions"]["EXT_mesh_gpu_instancing"];
        if (inst.contains("attributes")) for (auto& [k, v] : inst["attributes"].items()) remapAccessor(v);
      }
    }
  }
  if (j.contains("skins")) for (json& skin : j["skins"]) if (skin.contains("inverseBindMatrices")) remapAccessor(skin["inverseBindMatrices"]);
  if (j.contains("animations")) {
    for (json& anim : j["animations"]) {
      if (!anim.contains("samplers")) continue;
      for (json& s : anim["samplers"]) {
        if (s.contains("input")) remapAccessor(s["input"]);
        if (s.contains("output")) remapAccessor(s["output"]);
      }
    }
  }
  if (accessor_count) {
    if (accessors.empty()) j.erase("accessors");
    else j["accessors"] = std::move(accessors);
  }

  // BufferView references: accessors, images, and any "bufferView" inside extensions.
  auto markView = [&](const json& v) {
    if (isIndex(v) && v.get<size_t>() < view_count) used_view[v.get<size_t>()] = 1;
  };
  std::function<void(json&, const std::function<void(json&)>&)> walkExtensionViews =
      [&](json& node, const std::function<void(json&)>& fn) {
        if (node.is_object()) {
          for (auto& [k, v] : node.items()) {
            if (k == "bufferView") fn(v);
            else if (k != "extras") walkExtensionViews(v, fn);  // extras are application data, never references
          }
        } else if (node.is_array()) {
          for (json& e : node) walkExtensionViews(e, fn);
        }
      };
  auto forEachViewRef = [&](const std::function<void(json&)>& fn) {
    if (j.contains("accessors")) for (json& a : j["accessors"]) if (a.contains("bufferView")) fn(a["bufferView"]);
    if (j.contains("images")) for (json& im : j["images"]) if (im.contains("bufferView")) fn(im["bufferView"]);
    for (auto& [key, value] : j.items()) {
      if (key == "bufferViews" || key == "accessors" || key == "images") continue;
      walkExtensionViews(value, fn);
    }
  };
  forEachViewRef([&](json& v) { markView(v); });
  bool single_buffer = j.value("buffers", json::array()).size() <= 1;
  if (!single_buffer) return;
  std::vector<int64_t> view_map(view_count, -1);
  json views = json::array();
  std::vector<uint8_t> bin;
  for (size_t i = 0; i < view_count; ++i) {
    if (!used_view[i]) continue;
    json v = j["bufferViews"][i];
    size_t off = v.value("byteOffset", size_t(0)), len = v.value("byteLength", size_t(0));
    if (off > doc.bin.size() || len > doc.bin.size() - off) return;  // broken input: leave as is
    size_t at = (bin.size() + 3) & ~size_t(3);
    bin.resize(at);
    bin.insert(bin.end(), doc.bin.begin() + off, doc.bin.begin() + off + len);
    v["byteOffset"] = at;
    view_map[i] = int64_t(views.size());
    views.push_back(std::move(v));
  }
  forEachViewRef([&](json& v) {
    if (isIndex(v) && v.get<size_t>() < view_count) v = view_map[v.get<size_t>()];
  });
  if (view_count) {
    if (views.empty()) j.erase("bufferViews");
    else j["bufferViews"] = std::move(views);
  }
  doc.bin = std::move(bin);
  if (doc.bin.empty()) {
    j.erase("buffers");
  } else {
    j["buffers"][0]["byteLength"] = doc.bin.size();
  }
}

void addExtensionUsed(GltfDocument& doc, const std::string& name, bool required) {
  auto add = [&](const char* key) {
    json& list = doc.json[key];
    if (std::find(list.begin(), list.end(), name) == list.end()) list.push_back(name);
  };
  add("extensionsUsed");
  if (required) add("extensionsRequired");
}

void removeExtensionUsed(GltfDocument& doc, const std::string& name) {
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (!doc.json.contains(key)) continue;
    json& list = doc.json[key];
    list.erase(std::remove(list.begin(), list.end(), name), list.end());
    if (list.empty()) doc.json.erase(key);
  }
}

}  // namespace mepack
