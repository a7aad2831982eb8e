// Writes the seed corpus of the fuzz targets: tests/fuzz/make_seeds <corpus folder>
// (mesh_stream/, property_stream/, gltf_decode/, lzma_decoder/ inside it), from small generated inputs.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "formats/gltf_document.h"
#include "formats/lzma_stream.h"
#include "formats/mepack_extension.h"
#include "formats/output_encoding_meshopt.h"
#include "formats/mesh_stream_codec.h"
#include "formats/property_dictionary.h"
#include "formats/zlib_stream.h"
#include "pipeline/regenerate_normals.h"
#include "tests/primitive_fixtures.h"

using namespace mepack;

static void save(const std::filesystem::path& p, const std::vector<uint8_t>& bytes) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  std::filesystem::path dir = argv[1];
  Primitive p;
  for (int ring = 0; ring < 2; ++ring)
    for (int s = 0; s < 8; ++s) {
      float a = float(2 * M_PI * s / 8);
      p.positions.insert(p.positions.end(), {ring * 1.f, 0.05f * std::cos(a), 0.05f * std::sin(a)});
      p.normals.insert(p.normals.end(), {0.f, std::cos(a), std::sin(a)});
    }
  for (uint32_t s = 0; s < 8; ++s) p.indices.insert(p.indices.end(), {s, (s + 1) % 8, (s + 1) % 8 + 8, s, (s + 1) % 8 + 8, s + 8});
  int k = 0;
  for (NormalCodec c : {NormalCodec::Spherical8, NormalCodec::Oct8, NormalCodec::Oct12}) {
    MeshStreamOptions o;
    o.normal_codec = c;
    save(dir / "mesh_stream" / ("pipe" + std::to_string(k++) + ".bin"), encodeMeshStream(p, o));
  }
  {
    // Version 3 with position copies (flag 6): a tube with caps whose rims repeat its rings.
    Primitive c = p;
    for (int end = 0; end < 2; ++end) {
      const uint32_t center = uint32_t(c.vertexCount());
      c.positions.insert(c.positions.end(), {float(end), 0.f, 0.f});
      c.normals.insert(c.normals.end(), {end ? 1.f : -1.f, 0.f, 0.f});
      for (uint32_t s = 0; s < 8; ++s) {
        c.positions.insert(c.positions.end(), p.positions.begin() + (end * 8 + s) * 3, p.positions.begin() + (end * 8 + s) * 3 + 3);
        c.normals.insert(c.normals.end(), {end ? 1.f : -1.f, 0.f, 0.f});
      }
      for (uint32_t s = 0; s < 8; ++s) {
        const uint32_t a = center + 1 + s, b = center + 1 + (s + 1) % 8;
        if (end) c.indices.insert(c.indices.end(), {center, a, b});
        else c.indices.insert(c.indices.end(), {center, b, a});
      }
    }
    for (size_t v = 0; v < c.vertexCount(); ++v) {  // tilted: no axis predicts exactly
      float* x = &c.positions[v * 3];
      const float x0 = x[0], x1 = x[1];
      x[0] = 0.8f * x0 - 0.6f * x1;
      x[1] = 0.6f * x0 + 0.8f * x1;
    }
    MeshStreamOptions o;
    o.regenerate_normals = false;
    save(dir / "mesh_stream" / "copies.bin", encodeMeshStream(c, o));
  }
  // Version 3 with position predictor modes (flag 7): axis-aligned boxes.
  save(dir / "mesh_stream" / "modes.bin", encodeMeshStream(test::boxes(6), {}));
  Primitive q = p;
  q.normals.clear();
  for (size_t v = 0; v < q.vertexCount(); ++v) q.uvs.insert(q.uvs.end(), {float(v), 0.5f});
  save(dir / "mesh_stream" / "uvs.bin", encodeMeshStream(q, {}));
  // Normals the pipeline made (flag bit 5, clustered normals): a capped tube through the normal
  // stage, for every stream version and three methods.
  {
    Primitive tube = p;
    tube.normals.clear();
    tube.positions.insert(tube.positions.end(), {0.f, 0.f, 0.f, 1.f, 0.f, 0.f});
    for (uint32_t s = 0; s < 8; ++s) tube.indices.insert(tube.indices.end(), {16, (s + 1) % 8, s, 17, s + 8, (s + 1) % 8 + 8});
    for (NormalMethod m : {NormalMethod::KMeans, NormalMethod::OnePass, NormalMethod::Crease}) {
      Model model;
      model.meshes.push_back(Mesh{"tube", {tube}});
      Component c;
      c.mesh = 0;
      model.components.push_back(c);
      NormalOptions normals;
      normals.method = m;
      regenerateNormals(model, normals);
      for (int version : {2, 3, 4}) {
        MeshStreamOptions o;
        o.made_normals = normals;
        o.stream_version = version;
        o.reorder = version >= 3;
        save(dir / "mesh_stream" / ("v" + std::to_string(version) + "_tube_clustered_" + normalMethodName(m) + ".bin"),
             encodeMeshStream(model.meshes[0].primitives[0], o));
      }
    }
  }

  nlohmann::json extras = {{"mepack", {{"id", "x"}, {"class", "IfcPipeSegment"}, {"properties", nlohmann::json::array({
      {{"set", "Pset_PipeSegmentTypeCommon"}, {"name", "NominalDiameter"}, {"value", "0.05"}, {"unit", "m"}, {"type", "real"}},
      {{"set", "Dimensions"}, {"name", "Length"}, {"value", "2.5"}}})}}}, {"n", -3}, {"f", 0.25}, {"b", true}};
  std::vector<uint8_t> tokens = encodePropertyRecords({{0, {{"a", 1}}}, {1, extras}, {3, extras}}, builtinPropertyDictionary());
  save(dir / "property_stream" / "records.bin", tokens);
  // Version 4: the same set in another order is a permuted layout.
  nlohmann::json reordered = extras;
  std::swap(reordered["mepack"]["properties"][0], reordered["mepack"]["properties"][1]);
  reordered["mepack"]["properties"][0]["value"] = "3.5";
  save(dir / "property_stream" / "records_v4_permuted.bin",
       encodePropertyRecords({{1, extras}, {2, reordered}}, builtinPropertyDictionary(), 4, PropertyGrouping::kWholeList));
  // Version 5: values that recur by recency (back-reference ranks and seen indices), decimals
  // with their scale in the column.
  std::vector<PropertyRecord> recent;
  for (uint32_t c = 0; c < 12; ++c) {
    nlohmann::json r = extras;
    r["mepack"]["properties"][1]["value"] = std::to_string(c % 3 == 0 ? c : c % 3) + ".25";
    recent.push_back({c + 1, r});
  }
  save(dir / "property_stream" / "records_v5_recent.bin",
       encodePropertyRecords(recent, builtinPropertyDictionary(), 5, PropertyGrouping::kWholeList));
  // Version 6: dictionary entries as distances within their column.
  save(dir / "property_stream" / "records_v6_dictionary.bin",
       encodePropertyRecords(recent, builtinPropertyDictionary(), 6, PropertyGrouping::kSetRuns));
  // Version 7: two types interleaved (typeName first; fields, values and whole group lists
  // predicted by the type's previous record).
  std::vector<PropertyRecord> typed;
  for (uint32_t c = 0; c < 12; ++c) {
    nlohmann::json r = extras;
    r["mepack"]["typeName"] = c % 3 == 1 ? "Bend" : "Pipe";
    if (c % 3 == 1) r["mepack"]["class"] = "IfcPipeFitting";
    if (c % 4 != 3) r["mepack"]["properties"][1]["value"] = std::to_string(c) + ".5";
    typed.push_back({c + 1, r});
  }
  save(dir / "property_stream" / "records_v7_typed.bin",
       encodePropertyRecords(typed, builtinPropertyDictionary(), 7, PropertyGrouping::kWholeList));
  save(dir / "property_stream" / "records_v1.bin",
       encodePropertyRecords({{0, {{"a", 1}}}, {1, extras}, {3, extras}}, builtinPropertyDictionary(), 1));
  std::vector<uint8_t> z = deflateBytes(tokens.data(), tokens.size());
  std::vector<uint8_t> framed = {uint8_t(tokens.size()), uint8_t(tokens.size() >> 8), uint8_t(tokens.size() >> 16), 0};
  framed.insert(framed.end(), z.begin(), z.end());
  save(dir / "property_stream" / "deflated.bin", framed);
  // "compression": "lzma" with the preset window (byte 3: bit 0 preset, bit 1 lzma).
  std::vector<uint8_t> x = lzmaBytesWithPreset(tokens.data(), tokens.size(), presetDictionaryText(builtinPropertyDictionary()), 1);
  std::vector<uint8_t> lzma_framed = {uint8_t(tokens.size()), uint8_t(tokens.size() >> 8), uint8_t(tokens.size() >> 16), 3};
  lzma_framed.insert(lzma_framed.end(), x.begin(), x.end());
  save(dir / "property_stream" / "lzma_preset.bin", lzma_framed);

  // MEPACK required (node stream with the mesh table), MEPACK fallback, KHR_mesh_quantization +
  // EXT_meshopt_compression, MEPACK required with the JSON node table, and with the node stream but
  // the meshes in the JSON.
  for (int variant : {0, 1, 2, 3, 4}) {
    const bool fallback = variant == 1;
    GltfDocument doc;
    doc.json = {{"asset", {{"version", "2.0"}}}};
    nlohmann::json attributes;
    attributes["POSITION"] = appendAccessor(doc, {{"bufferView", appendBufferView(doc, p.positions.data(), p.positions.size() * 4, 34962)},
        {"componentType", 5126}, {"count", p.vertexCount()}, {"type", "VEC3"}, {"min", {0, -0.05, -0.05}}, {"max", {1, 0.05, 0.05}}});
    attributes["NORMAL"] = appendAccessor(doc, {{"bufferView", appendBufferView(doc, p.normals.data(), p.normals.size() * 4, 34962)},
        {"componentType", 5126}, {"count", p.vertexCount()}, {"type", "VEC3"}});
    int idx = appendAccessor(doc, {{"bufferView", appendBufferView(doc, p.indices.data(), p.indices.size() * 4, 34963)},
        {"componentType", 5125}, {"count", p.indices.size()}, {"type", "SCALAR"}});
    doc.json["meshes"] = {{{"primitives", {{{"attributes", attributes}, {"indices", idx}}}}}};
    doc.json["nodes"] = {{{"mesh", 0}, {"extras", extras}}, {{"mesh", 0}, {"extras", extras}}};
    doc.json["scenes"] = {{{"nodes", {0, 1}}}};
    if (variant == 2) {
      quantizeMeshes(doc, {});
      compressMeshopt(doc);
      save(dir / "gltf_decode" / "meshopt.glb", serializeGlb(doc));
      continue;
    }
    MepackEncodeOptions o;
    o.fallback = fallback;
    o.node_stream = variant != 3;
    o.mesh_table = variant != 4;
    encodeMepack(doc, o);
    const char* name = fallback ? "fallback.glb" : variant == 3 ? "required_json_nodes.glb" : variant == 4 ? "required_json_meshes.glb" : "required.glb";
    save(dir / "gltf_decode" / name, serializeGlb(doc));
  }
  {
    // lzma_decoder (tests/fuzz/fuzz_lzma_decoder.cpp): 3 bytes of size, 1 byte plain/preset, the block.
    // A mesh stream (binary with repeats) and a text with the preset's words.
    const std::vector<uint8_t> mesh = encodeMeshStream(p, MeshStreamOptions{});
    const std::string text = "IfcPipeSegment Pset_PipeSegmentTypeCommon NominalDiameter 0.025 Length 1.5 IfcPipeFitting";
    const std::string preset = "IfcPipeSegment Pset_PipeSegmentTypeCommon NominalDiameter Length";
    auto framed = [](size_t n, int kind, const std::vector<uint8_t>& block) {
      std::vector<uint8_t> out = {uint8_t(n), uint8_t(n >> 8), uint8_t(n >> 16), uint8_t(kind)};
      out.insert(out.end(), block.begin(), block.end());
      return out;
    };
    save(dir / "lzma_decoder" / "mesh.bin", framed(mesh.size(), 0, lzmaBytes(mesh.data(), mesh.size())));
    save(dir / "lzma_decoder" / "mesh_lc0_pb0.bin", framed(mesh.size(), 0, lzmaBytesWith(mesh.data(), mesh.size(), 0, 0, 0)));
    const auto* t = reinterpret_cast<const uint8_t*>(text.data());
    save(dir / "lzma_decoder" / "text.bin", framed(text.size(), 0, lzmaBytes(t, text.size())));
    save(dir / "lzma_decoder" / "text_preset.bin", framed(text.size(), 1, lzmaBytesWithPreset(t, text.size(), preset, 3)));
  }
  std::printf("seeds written under %s\n", dir.string().c_str());
  return 0;
}
