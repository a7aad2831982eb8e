// Draco through libdraco 1.5.5 directly, as KHR_draco_mesh_compression on the raw baseline.
//
// Every primitive of the raw GLB is encoded by draco::Encoder with edgebreaker; its accessors
// become accessor stubs without bufferViews, as the extension requires; nodes, names, extras
// and materials stay byte-identical to the baseline so that the difference is the codec alone.
// Settings: quantization 14/10/12 bits (position/normal/texcoord; glTF-Transform's defaults)
// and 11/8/10 (draco_encoder's), each at compression levels 7 and 10 (speed = 10 - level, as
// draco_encoder -cl maps it). Colours, when present, get 8 bits.
#include <filesystem>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include "compare/contender.h"
#include "compare/gltf_asset.h"
#include "compare/gltf_rewrite.h"
#include "compare/io_util.h"
#include "compare/standard_codecs.h"

namespace mepack::compare {
namespace {

using nlohmann::json;

struct EncodedPrimitive {
  size_t mesh, primitive;
  draco::EncoderBuffer buffer;
  std::vector<std::pair<std::string, int>> attribute_ids;  // glTF name -> Draco unique id
  std::vector<std::pair<std::string, int>> attribute_components;
};

int addAttribute(draco::Mesh& mesh, draco::GeometryAttribute::Type type, const std::vector<float>& values, int comps,
                 size_t n) {
  draco::GeometryAttribute ga;
  ga.Init(type, nullptr, int8_t(comps), draco::DT_FLOAT32, false, int64_t(sizeof(float)) * comps, 0);
  int id = mesh.AddAttribute(ga, true, uint32_t(n));
  draco::PointAttribute* attr = mesh.attribute(id);
  for (size_t i = 0; i < n; ++i) attr->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), &values[i * comps]);
  return int(attr->unique_id());
}

}  // namespace

// Encodes every triangle primitive of `raw`; returns the rewritten asset.
Result<GltfAsset> encodeDracoAsset(const GltfAsset& raw, const DracoSettings& s, std::vector<std::string>& notes,
                                   double& verify_seconds) {
  GltfAsset out = raw;
  AccessorReader reader(raw);
  json& meshes = out.json["meshes"];
  for (size_t m = 0; m < meshes.size(); ++m) {
    json& prims = meshes[m]["primitives"];
    for (size_t p = 0; p < prims.size(); ++p) {
      json& prim = prims[p];
      if (prim.value("mode", 4) != 4 || !prim.contains("indices") || !prim["attributes"].contains("POSITION")) continue;
      std::vector<float> pos;
      int comps = 0;
      MEPACK_RETURN_IF_ERROR(reader.readFloats(prim["attributes"]["POSITION"].get<size_t>(), pos, comps));
      std::vector<uint32_t> idx;
      MEPACK_RETURN_IF_ERROR(reader.readIndices(prim["indices"].get<size_t>(), idx));
      size_t n = pos.size() / 3;
      if (idx.size() < 3 || n == 0) continue;
      draco::Mesh mesh;
      mesh.set_num_points(uint32_t(n));
      json ext_attrs = json::object();
      json new_attrs = json::object();
      ext_attrs["POSITION"] = addAttribute(mesh, draco::GeometryAttribute::POSITION, pos, 3, n);
      const json& old_attrs = prim["attributes"];
      struct Extra { const char* name; draco::GeometryAttribute::Type type; };
      for (Extra e : {Extra{"NORMAL", draco::GeometryAttribute::NORMAL}, Extra{"TEXCOORD_0", draco::GeometryAttribute::TEX_COORD},
                      Extra{"COLOR_0", draco::GeometryAttribute::COLOR}}) {
        if (!old_attrs.contains(e.name)) continue;
        std::vector<float> v;
        int c = 0;
        MEPACK_RETURN_IF_ERROR(reader.readFloats(old_attrs[e.name].get<size_t>(), v, c));
        if (v.size() != n * size_t(c)) return Status::error(std::string(e.name) + " count differs from POSITION");
        ext_attrs[e.name] = addAttribute(mesh, e.type, v, c, n);
      }
      for (auto& [k, v] : old_attrs.items())
        if (!ext_attrs.contains(k)) notes.push_back("dropped attribute " + k + " (not Draco-encoded)");
      for (size_t t = 0; t + 2 < idx.size(); t += 3) {
        if (idx[t] >= n || idx[t + 1] >= n || idx[t + 2] >= n) return Status::error("index out of range in raw GLB");
        mesh.AddFace({draco::PointIndex(idx[t]), draco::PointIndex(idx[t + 1]), draco::PointIndex(idx[t + 2])});
      }
      draco::Encoder encoder;
      encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, s.position_bits);
      encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, s.normal_bits);
      encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, s.texcoord_bits);
      encoder.SetAttributeQuantization(draco::GeometryAttribute::COLOR, 8);
      encoder.SetSpeedOptions(10 - s.level, 10 - s.level);
      encoder.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
      draco::EncoderBuffer buffer;
      draco::Status st = encoder.EncodeMeshToBuffer(mesh, &buffer);
      if (!st.ok()) return Status::error("mesh " + std::to_string(m) + ": Draco encode failed: " + st.error_msg_string());
      // The decoded point count is what the accessors must declare (edgebreaker may split points).
      double verify_start = nowSeconds();
      draco::DecoderBuffer db;
      db.Init(buffer.data(), buffer.size());
      draco::Decoder decoder;
      auto decoded = decoder.DecodeMeshFromBuffer(&db);
      if (!decoded.ok()) return Status::error("Draco round trip failed: " + decoded.status().error_msg_string());
      size_t points = decoded.value()->num_points(), faces = decoded.value()->num_faces();
      verify_seconds += nowSeconds() - verify_start;
      std::vector<uint8_t> bytes(buffer.data(), buffer.data() + buffer.size());
      size_t view = appendBufferView(out, bytes);
      for (auto& [k, v] : ext_attrs.items()) {
        json old = out.json["accessors"][old_attrs[k].get<size_t>()];
        json a = {{"componentType", 5126}, {"count", points}, {"type", old.value("type", "VEC3")}};
        if (k == "POSITION" && old.contains("min")) { a["min"] = old["min"]; a["max"] = old["max"]; }
        new_attrs[k] = appendAccessor(out, a);
      }
      json ia = {{"componentType", points < 65536 ? 5123 : 5125}, {"count", faces * 3}, {"type", "SCALAR"}};
      prim["indices"] = appendAccessor(out, ia);
      prim["attributes"] = new_attrs;
      prim["extensions"]["KHR_draco_mesh_compression"] = {{"bufferView", view}, {"attributes", ext_attrs}};
    }
  }
  pruneAndCompact(out);
  addExtensionUsed(out, "KHR_draco_mesh_compression", true);
  return out;
}

namespace {

class DracoContender : public Contender {
 public:
  explicit DracoContender(DracoSettings s) : s_(s) {}
  std::string name() const override {
    return "draco-q" + std::to_string(s_.position_bits) + "-" + std::to_string(s_.normal_bits) + "-" +
           std::to_string(s_.texcoord_bits) + "-cl" + std::to_string(s_.level);
  }
  std::string family() const override { return "draco"; }
  std::string description() const override {
    return "libdraco 1.5.5 edgebreaker, quantization " + std::to_string(s_.position_bits) + "/" +
           std::to_string(s_.normal_bits) + "/" + std::to_string(s_.texcoord_bits) + " bits, level " +
           std::to_string(s_.level) + ", KHR_draco_mesh_compression on the raw GLB";
  }
  ContenderRun run(const ContenderInput& in) const override {
    ContenderRun r;
    r.output_path = (std::filesystem::path(in.work_dir) / (name() + ".glb")).string();
    r.command = "draco::Encoder (qp " + std::to_string(s_.position_bits) + ", qn " + std::to_string(s_.normal_bits) +
                ", qt " + std::to_string(s_.texcoord_bits) + ", speed " + std::to_string(10 - s_.level) + ") per primitive";
    auto raw = readGltfAsset(in.raw_glb);
    if (!raw.ok()) { r.status = raw.status(); return r; }
    Result<GltfAsset> out = Status::error("not run");
    for (int i = 0; anotherRun(in, r.encode_seconds); ++i) {
      std::vector<std::string> notes;
      double verify = 0;
      double t = nowSeconds();
      out = encodeDracoAsset(raw.value(), s_, notes, verify);
      r.encode_seconds.push_back(nowSeconds() - t - verify);
      if (!out.ok()) { r.status = out.status(); return r; }
      if (i == 0) r.notes = notes;
    }
    r.status = writeGlb(out.value(), r.output_path);
    return r;
  }

 private:
  DracoSettings s_;
};

}  // namespace

ContenderList makeDracoContenders() {
  ContenderList list;
  for (DracoSettings s : {DracoSettings{14, 10, 12, 7}, DracoSettings{14, 10, 12, 10}, DracoSettings{11, 8, 10, 7},
                          DracoSettings{11, 8, 10, 10}})
    list.push_back(std::make_unique<DracoContender>(s));
  return list;
}

}  // namespace mepack::compare
