#include "compare/gltf_asset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "compare/io_util.h"

namespace mepack::compare {
namespace {

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;
constexpr size_t kMaxFileBytes = size_t(4) << 30;

uint32_t readU32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

Result<std::vector<uint8_t>> readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open");
  in.seekg(0, std::ios::end);
  std::streamoff size = in.tellg();
  if (size < 0 || size_t(size) > kMaxFileBytes) return Status::error(path + ": unreadable size");
  in.seekg(0);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) return Status::error(path + ": read failed");
  return bytes;
}

Result<std::vector<uint8_t>> decodeBase64(const std::string& text) {
  static const std::string kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<uint8_t> out;
  out.reserve(text.size() * 3 / 4);
  uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    size_t v = kAlphabet.find(c);
    if (v == std::string::npos) return Status::error("bad base64 in data URI");
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(uint8_t((acc >> bits) & 0xff));
    }
  }
  return out;
}

// Loads every buffer's bytes: GLB BIN chunk for buffer 0 without uri, data: URIs, files.
Status loadBuffers(GltfAsset& asset, const std::string& base_dir, const std::vector<uint8_t>* bin_chunk) {
  const nlohmann::json& buffers = arrayMember(asset.json, "buffers");
  if (!buffers.is_array()) return Status::error("buffers is not an array");
  asset.buffers.assign(buffers.size(), {});
  for (size_t i = 0; i < buffers.size(); ++i) {
    const nlohmann::json& b = buffers[i];
    if (!b.is_object()) return Status::error("buffer " + std::to_string(i) + " is not an object");
    size_t length = b.value("byteLength", size_t(0));
    if (!b.contains("uri")) {
      if (i == 0 && bin_chunk) {
        if (bin_chunk->size() < length) return Status::error("GLB BIN chunk shorter than buffer 0");
        asset.buffers[i].assign(bin_chunk->begin(), bin_chunk->begin() + std::ptrdiff_t(length));
      }
      continue;  // no data: e.g. EXT_meshopt_compression fallback buffer
    }
    std::string uri = b["uri"].get<std::string>();
    std::vector<uint8_t> bytes;
    if (uri.rfind("data:", 0) == 0) {
      size_t comma = uri.find(',');
      if (comma == std::string::npos || uri.find(";base64") == std::string::npos)
        return Status::error("unsupported data URI in buffer " + std::to_string(i));
      auto decoded = decodeBase64(uri.substr(comma + 1));
      if (!decoded.ok()) return decoded.status();
      bytes = decoded.take();
    } else {
      auto file = readFileBytes((std::filesystem::path(base_dir) / uri).string());
      if (!file.ok()) return file.status();
      bytes = file.take();
    }
    if (bytes.size() < length) return Status::error("buffer " + std::to_string(i) + " shorter than byteLength");
    bytes.resize(length);
    asset.buffers[i] = std::move(bytes);
  }
  return {};
}

Result<GltfAsset> parseGlbWithBase(const std::vector<uint8_t>& bytes, const std::string& base_dir) {
  if (bytes.size() < 20 || readU32(bytes.data()) != kGlbMagic) return Status::error("not a GLB file");
  uint32_t total = readU32(bytes.data() + 8);
  if (total > bytes.size()) return Status::error("truncated GLB");
  size_t offset = 12;
  std::string json_text;
  std::vector<uint8_t> bin;
  bool have_bin = false;
  while (offset + 8 <= total) {
    uint32_t length = readU32(bytes.data() + offset);
    uint32_t type = readU32(bytes.data() + offset + 4);
    offset += 8;
    if (length > total - offset) return Status::error("truncated GLB: chunk past end");
    if (type == kChunkJson && json_text.empty()) {
      json_text.assign(reinterpret_cast<const char*>(bytes.data() + offset), length);
    } else if (type == kChunkBin && !have_bin) {
      bin.assign(bytes.begin() + std::ptrdiff_t(offset), bytes.begin() + std::ptrdiff_t(offset + length));
      have_bin = true;
    }
    offset += length;
  }
  if (json_text.empty()) return Status::error("GLB without JSON chunk");
  GltfAsset asset;
  asset.json = nlohmann::json::parse(json_text, nullptr, false);
  if (asset.json.is_discarded() || !asset.json.is_object()) return Status::error("GLB JSON chunk is not valid JSON");
  MEPACK_RETURN_IF_ERROR(loadBuffers(asset, base_dir, have_bin ? &bin : nullptr));
  return asset;
}

template <class T>
float toFloat(const uint8_t* p, bool normalized) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (!normalized || std::is_floating_point<T>::value) return float(v);
  if (std::is_signed<T>::value) return std::max(float(v) / float(std::numeric_limits<T>::max()), -1.f);
  return float(v) / float(std::numeric_limits<T>::max());
}

float componentToFloat(const uint8_t* p, int component_type, bool normalized) {
  switch (component_type) {
    case 5120: return toFloat<int8_t>(p, normalized);
    case 5121: return toFloat<uint8_t>(p, normalized);
    case 5122: return toFloat<int16_t>(p, normalized);
    case 5123: return toFloat<uint16_t>(p, normalized);
    case 5125: return toFloat<uint32_t>(p, normalized);
    case 5126: return toFloat<float>(p, false);
    default: return 0.f;
  }
}

uint32_t componentToIndex(const uint8_t* p, int component_type) {
  switch (component_type) {
    case 5121: return *p;
    case 5123: { uint16_t v; std::memcpy(&v, p, 2); return v; }
    case 5125: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    default: return 0;
  }
}

}  // namespace

const nlohmann::json& arrayMember(const nlohmann::json& object, const char* key) {
  static const nlohmann::json kEmpty = nlohmann::json::array();
  if (!object.is_object()) return kEmpty;
  auto it = object.find(key);
  return it == object.end() ? kEmpty : *it;
}

int accessorComponents(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  return 0;
}

int componentBytes(int component_type) {
  switch (component_type) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    case 5125: case 5126: return 4;
    default: return 0;
  }
}

Result<GltfAsset> parseGlb(const std::vector<uint8_t>& bytes) { return parseGlbWithBase(bytes, "."); }

Result<GltfAsset> readGltfAsset(const std::string& path) {
  auto bytes = readFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  std::string base = std::filesystem::path(path).parent_path().string();
  if (base.empty()) base = ".";
  if (bytes.value().size() >= 4 && readU32(bytes.value().data()) == kGlbMagic) {
    auto asset = parseGlbWithBase(bytes.value(), base);
    if (!asset.ok()) return Status::error(path + ": " + asset.error());
    return asset;
  }
  GltfAsset asset;
  asset.json = nlohmann::json::parse(bytes.value().begin(), bytes.value().end(), nullptr, false);
  if (asset.json.is_discarded() || !asset.json.is_object()) return Status::error(path + ": not glTF JSON or GLB");
  Status s = loadBuffers(asset, base, nullptr);
  if (!s.ok()) return Status::error(path + ": " + s.message());
  return asset;
}

std::vector<uint8_t> encodeGlb(const GltfAsset& asset) {
  nlohmann::json json = asset.json;
  std::vector<uint8_t> bin = asset.buffers.empty() ? std::vector<uint8_t>() : asset.buffers[0];
  if (json.contains("buffers") && !json["buffers"].empty()) {
    json["buffers"][0].erase("uri");
    json["buffers"][0]["byteLength"] = bin.size();
  }
  std::string text = json.dump();
  while (text.size() % 4) text.push_back(' ');
  while (bin.size() % 4) bin.push_back(0);
  bool with_bin = !asset.buffers.empty() && !asset.buffers[0].empty();
  uint32_t total = uint32_t(12 + 8 + text.size() + (with_bin ? 8 + bin.size() : 0));
  std::vector<uint8_t> out;
  out.reserve(total);
  auto put = [&](uint32_t v) {
    uint8_t b[4];
    std::memcpy(b, &v, 4);
    out.insert(out.end(), b, b + 4);
  };
  put(kGlbMagic);
  put(2);
  put(total);
  put(uint32_t(text.size()));
  put(kChunkJson);
  out.insert(out.end(), text.begin(), text.end());
  if (with_bin) {
    put(uint32_t(bin.size()));
    put(kChunkBin);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

Status writeGlb(const GltfAsset& asset, const std::string& path) {
  std::vector<uint8_t> bytes = encodeGlb(asset);
  return writeFile(path, bytes.data(), bytes.size());
}

void AccessorReader::overrideView(size_t view, std::vector<uint8_t> bytes) {
  overrides_.emplace_back(view, std::move(bytes));
}

Result<BufferViewBytes> AccessorReader::view(size_t view) const {
  const nlohmann::json& views = arrayMember(asset_.json, "bufferViews");
  if (view >= views.size()) return Status::error("bufferView " + std::to_string(view) + " out of range");
  const nlohmann::json& v = views[view];
  BufferViewBytes out;
  out.stride = v.value("byteStride", size_t(0));
  for (const auto& [index, bytes] : overrides_) {
    if (index == view) {
      out.data = bytes.data();
      out.size = bytes.size();
      return out;
    }
  }
  size_t buffer = v.value("buffer", size_t(0));
  size_t offset = v.value("byteOffset", size_t(0));
  size_t length = v.value("byteLength", size_t(0));
  if (buffer >= asset_.buffers.size()) return Status::error("bufferView " + std::to_string(view) + ": bad buffer");
  const std::vector<uint8_t>& data = asset_.buffers[buffer];
  if (data.empty() && length > 0)
    return Status::error("bufferView " + std::to_string(view) + " has no data (compressed stream not decoded)");
  if (offset > data.size() || length > data.size() - offset)
    return Status::error("bufferView " + std::to_string(view) + " past end of buffer");
  out.data = data.data() + offset;
  out.size = length;
  return out;
}

Status AccessorReader::readFloats(size_t accessor, std::vector<float>& out, int& components) const {
  const nlohmann::json& accessors = arrayMember(asset_.json, "accessors");
  if (accessor >= accessors.size()) return Status::error("accessor " + std::to_string(accessor) + " out of range");
  const nlohmann::json& a = accessors[accessor];
  components = accessorComponents(a.value("type", ""));
  int type = a.value("componentType", 0);
  int elem = componentBytes(type);
  size_t count = a.value("count", size_t(0));
  bool normalized = a.value("normalized", false);
  if (components == 0 || elem == 0) return Status::error("accessor " + std::to_string(accessor) + ": bad type");
  if (count > (size_t(1) << 31)) return Status::error("accessor " + std::to_string(accessor) + ": count too large");
  out.assign(count * size_t(components), 0.f);
  if (a.contains("bufferView")) {
    auto v = view(a["bufferView"].get<size_t>());
    if (!v.ok()) return v.status();
    size_t offset = a.value("byteOffset", size_t(0));
    size_t packed = size_t(elem) * size_t(components);
    size_t stride = v.value().stride ? v.value().stride : packed;
    if (count > 0 && (offset > v.value().size || (count - 1) * stride + packed > v.value().size - offset))
      return Status::error("accessor " + std::to_string(accessor) + " past end of its bufferView");
    const uint8_t* base = v.value().data + offset;
    for (size_t i = 0; i < count; ++i)
      for (int c = 0; c < components; ++c)
        out[i * components + c] = componentToFloat(base + i * stride + size_t(c) * elem, type, normalized);
  }
  if (a.contains("sparse")) {
    const nlohmann::json& sp = a["sparse"];
    size_t n = sp.value("count", size_t(0));
    const nlohmann::json& si = sp["indices"];
    const nlohmann::json& sv = sp["values"];
    int itype = si.value("componentType", 0);
    auto iv = view(si.value("bufferView", size_t(0)));
    auto vv = view(sv.value("bufferView", size_t(0)));
    if (!iv.ok()) return iv.status();
    if (!vv.ok()) return vv.status();
    size_t ioff = si.value("byteOffset", size_t(0));
    size_t voff = sv.value("byteOffset", size_t(0));
    size_t ibytes = size_t(componentBytes(itype));
    size_t vbytes = size_t(elem) * size_t(components);
    if (ibytes == 0 || ioff + n * ibytes > iv.value().size || voff + n * vbytes > vv.value().size)
      return Status::error("accessor " + std::to_string(accessor) + ": sparse data past end");
    for (size_t k = 0; k < n; ++k) {
      uint32_t target = componentToIndex(iv.value().data + ioff + k * ibytes, itype);
      if (target >= count) return Status::error("accessor " + std::to_string(accessor) + ": sparse index out of range");
      for (int c = 0; c < components; ++c)
        out[target * components + c] = componentToFloat(vv.value().data + voff + k * vbytes + size_t(c) * elem, type, normalized);
    }
  }
  return {};
}

Status AccessorReader::readIndices(size_t accessor, std::vector<uint32_t>& out) const {
  const nlohmann::json& accessors = arrayMember(asset_.json, "accessors");
  if (accessor >= accessors.size()) return Status::error("accessor " + std::to_string(accessor) + " out of range");
  const nlohmann::json& a = accessors[accessor];
  int type = a.value("componentType", 0);
  if (type != 5121 && type != 5123 && type != 5125 && !a.contains("sparse")) {
    std::vector<float> f;
    int comps = 0;
    MEPACK_RETURN_IF_ERROR(readFloats(accessor, f, comps));
    out.assign(f.begin(), f.end());
    return {};
  }
  size_t count = a.value("count", size_t(0));
  if (count > (size_t(1) << 31)) return Status::error("accessor " + std::to_string(accessor) + ": count too large");
  out.assign(count, 0);
  if (!a.contains("bufferView")) return {};
  auto v = view(a["bufferView"].get<size_t>());
  if (!v.ok()) return v.status();
  size_t elem = size_t(componentBytes(type));
  size_t offset = a.value("byteOffset", size_t(0));
  size_t stride = v.value().stride ? v.value().stride : elem;
  if (count > 0 && (offset > v.value().size || (count - 1) * stride + elem > v.value().size - offset))
    return Status::error("accessor " + std::to_string(accessor) + " past end of its bufferView");
  for (size_t i = 0; i < count; ++i) out[i] = componentToIndex(v.value().data + offset + i * stride, type);
  return {};
}

std::array<double, 16> nodeLocalMatrix(const nlohmann::json& node) {
  std::array<double, 16> m = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  if (node.contains("matrix") && node["matrix"].is_array() && node["matrix"].size() == 16) {
    for (int i = 0; i < 16; ++i) m[i] = node["matrix"][i].get<double>();
    return m;
  }
  double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
  if (node.contains("translation")) for (int i = 0; i < 3; ++i) t[i] = node["translation"][i].get<double>();
  if (node.contains("rotation")) for (int i = 0; i < 4; ++i) q[i] = node["rotation"][i].get<double>();
  if (node.contains("scale")) for (int i = 0; i < 3; ++i) s[i] = node["scale"][i].get<double>();
  double x = q[0], y = q[1], z = q[2], w = q[3];
  double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
                 2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                 2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y)};
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) m[c * 4 + row] = r[c * 3 + row] * s[c];
  m[12] = t[0];
  m[13] = t[1];
  m[14] = t[2];
  return m;
}

}  // namespace mepack::compare
