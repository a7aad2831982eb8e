// Benchmark of the transmission codecs (issue 6): per model, bytes on disk and after gzip, encode
// and decode time for raw glTF, ours (MEPACK_*), Draco levels 7 and 10 and the meshopt codec;
// the normal-error table; the property-compression table on held-out models.
//
//   build/bench_codecs [model files... | preset:tiny | preset:checkin]
//   (default: every shared real model, then the generator presets tiny and checkin, seed 1)
//
// Every model is converted to plain glTF by the writer first (one node per component, properties
// in extras, no instancing), and each codec then rewrites that same document. Times are the
// best of 3 runs (encode) or 9 runs (decode), single thread.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "formats/draco_compression.h"
#include "formats/gltf_decode.h"
#include "formats/gltf_writer.h"
#include "assets/generator/mep_generator.h"
#include "formats/mepack_extension.h"
#include "formats/output_encoding_meshopt.h"
#include "formats/byte_io.h"
#include "formats/mesh_stream_codec.h"
#include "formats/model_io.h"
#include "formats/lzma_stream.h"
#include "formats/normal_codec.h"
#include "formats/zlib_stream.h"
#include "compare/io_util.h"
#include "pipeline/mesh_geometry.h"
#include "pipeline/regenerate_normals.h"

using namespace mepack;
using nlohmann::json;

namespace {

// Decode times are the best of this many runs (the machine is shared: a few runs are often all
// slowed down by another job).
constexpr int kDecodeRuns = 9;

size_t gz(const std::vector<uint8_t>& bytes) { return deflateBytes(bytes.data(), bytes.size(), 9).size() + 12; }

std::vector<std::string> defaultModels(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& sub : std::filesystem::directory_iterator(dir)) {
    if (!sub.is_directory()) continue;
    for (const auto& f : std::filesystem::directory_iterator(sub.path())) {
      std::string ext = f.path().extension().string();
      if (ext == ".ifc" || ext == ".gltf" || ext == ".glb") out.push_back(f.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Training files of assets/dictionary/mepack-properties-v2.txt (everything else is held out).
bool inTraining(const std::string& path) {
  for (const char* t : {"hvac_heating.ifc", "Elektro_080729.ifc", "1.2_BoilerGasRadiatorDomesticHotWater.ifc",
                        "2.2_HeatPumpFloorHeating.ifc", "AC11-Institute-Var-2-IFC.ifc"}) {
    if (std::filesystem::path(path).filename() == t) return true;
  }
  return false;
}

// `bench_codecs --breakdown <models>`: where the geometry stream's bytes go, per model and stream
// version: the primitives' streams split into header, connectivity (version 2: varint indices;
// 3: symbols, operands, extra triangles; 4: not split, one range-coded payload), positions and other attributes; each part's
// concatenation over the model deflated on its own (level 9), and the whole concatenation.
int breakdown(const std::vector<std::string>& files) {
  std::printf("| model | version | primitives | regenerated | triangles | vertices | header | connectivity | positions | attributes | all deflated |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const std::string& path : files) {
    Result<Model> model = readModel(path);
    if (!model.ok()) {
      std::fprintf(stderr, "bench_codecs: %s\n", model.error().c_str());
      continue;
    }
    for (int version : {2, 3, 4}) {
      MeshStreamOptions options;
      options.stream_version = version;
      std::vector<uint8_t> parts[4], all;
      size_t prims = 0, regen = 0, tris = 0, verts = 0;
      for (const Mesh& m : model.value().meshes) {
        for (const Primitive& p : m.primitives) {
          MeshStreamStats st;
          std::vector<uint8_t> b = encodeMeshStream(p, options, &st);
          ++prims;
          regen += st.regenerated_normals;
          tris += st.triangles;
          verts += st.vertices;
          all.insert(all.end(), b.begin(), b.end());
          if (st.version == 4) continue;  // one range-coded payload: no parts to split
          ByteReader r(b.data(), b.size());
          r.take(5);
          const uint8_t flags = r.u8();
          r.take(2);
          const uint32_t vc = r.u32();
          r.u32();
          int bits[3];
          for (int& x : bits) x = r.u8();
          r.take(25 + ((flags & 8) ? 4 : 0));
          size_t conn = 0, copies = 0;
          if (st.version == 3) {
            uint32_t a = r.u32(), o = r.u32();
            r.u32();
            uint32_t e = r.u32();
            conn = size_t(a) + o + e;
            if (flags & 64) {  // position copies: counted with the connectivity
              copies = r.u32();
              conn += r.u32();
            }
            if (flags & 128) r.take(2);  // position predictor modes (u16): part of the header
          } else {
            conn = r.u32();
          }
          const size_t header = r.position();
          const size_t pos = size_t(vc - copies) * size_t((bits[0] + 7) / 8 + (bits[1] + 7) / 8 + (bits[2] + 7) / 8);
          parts[0].insert(parts[0].end(), b.begin(), b.begin() + std::ptrdiff_t(header));
          parts[1].insert(parts[1].end(), b.begin() + std::ptrdiff_t(header), b.begin() + std::ptrdiff_t(header + conn));
          parts[2].insert(parts[2].end(), b.begin() + std::ptrdiff_t(header + conn), b.begin() + std::ptrdiff_t(header + conn + pos));
          parts[3].insert(parts[3].end(), b.begin() + std::ptrdiff_t(header + conn + pos), b.end());
        }
      }
      auto z = [](const std::vector<uint8_t>& v) { return deflateBytes(v.data(), v.size(), 9).size(); };
      std::printf("| %s | %d | %zu | %zu | %zu | %zu | %zu -> %zu | %zu -> %zu | %zu -> %zu | %zu -> %zu | %zu -> %zu |\n",
                  std::filesystem::path(path).stem().string().c_str(), version, prims, regen, tris, verts, parts[0].size(),
                  z(parts[0]), parts[1].size(), z(parts[1]), parts[2].size(), z(parts[2]), parts[3].size(), z(parts[3]),
                  all.size(), z(all));
    }
  }
  return 0;
}

// `bench_codecs --blocks <models>`: the default streams of every primitive (byte-identical ones
// once, as the writer stores them) in one block, deflated (level 9) and LZMA-compressed with
// a few literal context / position settings.
int blocks(const std::vector<std::string>& files) {
  std::printf("| model | primitives | block bytes | deflate 9 | lzma lc2 lp0 pb0 | lzma best (lc lp pb) |\n");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  for (const std::string& path : files) {
    Result<Model> model = readModel(path);
    if (!model.ok()) {
      std::fprintf(stderr, "bench_codecs: %s\n", model.error().c_str());
      continue;
    }
    MeshStreamOptions options;
    // As `mepack optimize` writes them: normals the pipeline's method reproduces are left to the
    // decoder (on a decoded optimize output, that is every primitive without author normals).
    options.made_normals = NormalOptions{};
    std::vector<uint8_t> all;
    std::set<std::vector<uint8_t>> seen;
    size_t prims = 0;
    for (const Mesh& m : model.value().meshes) {
      for (const Primitive& p : m.primitives) {
        std::vector<uint8_t> b = encodeMeshStream(p, options);
        ++prims;
        if (!seen.insert(b).second) continue;
        all.insert(all.end(), b.begin(), b.end());
      }
    }
    const size_t z = deflateBytes(all.data(), all.size(), 9).size();
    const size_t l = lzmaBytes(all.data(), all.size()).size();
    size_t best = l;
    uint32_t best_lc = 2, best_lp = 0, best_pb = 0;
    for (uint32_t lc = 0; lc <= 4; ++lc) {
      for (uint32_t lp = 0; lc + lp <= 4 && lp <= 2; ++lp) {
        for (uint32_t pb = 0; pb <= 2; ++pb) {
          const size_t s = lzmaBytesWith(all.data(), all.size(), lc, lp, pb).size();
          if (s && s < best) {
            best = s;
            best_lc = lc;
            best_lp = lp;
            best_pb = pb;
          }
        }
      }
    }
    std::printf("| %s | %zu | %zu | %zu | %zu | %zu (%u %u %u) |\n", std::filesystem::path(path).stem().string().c_str(),
                prims, all.size(), z, l, best, best_lc, best_lp, best_pb);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string models_dir = std::getenv("MEPACK_MODELS") ? std::getenv("MEPACK_MODELS") : MEPACK_DEFAULT_MODELS_DIR;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) files.push_back(argv[i]);
  if (!files.empty() && files[0] == "--breakdown") {
    files.erase(files.begin());
    if (files.empty()) files = defaultModels(models_dir);
    std::printf("# command: build/bench_codecs --breakdown%s\n\n", argc > 2 ? " <models>" : "");
    return breakdown(files);
  }
  if (!files.empty() && files[0] == "--blocks") {
    files.erase(files.begin());
    if (files.empty()) files = defaultModels(models_dir);
    std::printf("# command: build/bench_codecs --blocks%s\n\n", argc > 2 ? " <models>" : "");
    return blocks(files);
  }
  if (files.empty()) {
    files = defaultModels(models_dir);
    files.push_back("preset:tiny");
    files.push_back("preset:checkin");
  }
  std::printf("# bench_codecs: %s\n", argc > 1 ? "given models" : ("every model under " + models_dir).c_str());
  std::printf("# command: build/bench_codecs%s\n\n", argc > 1 ? " <models>" : "");

  struct NormalSet {
    std::string source;
    std::vector<float> normals;
  };
  std::vector<NormalSet> normal_sets;
  std::vector<std::string> byte_rows, prop_rows;
  const PropertyDictionary& dict = builtinPropertyDictionary();

  for (const std::string& path : files) {
    std::string name = std::filesystem::path(path).stem().string();
    Result<Model> model = Status::error("unread");
    GeneratorPreset preset;
    if (path.rfind("preset:", 0) == 0 && parseGeneratorPreset(path.substr(7), preset)) {
      GeneratorOptions g;
      g.preset = preset;
      model = generateMepModel(g);
      name = "generator " + path.substr(7);
    } else {
      model = readModel(path);
    }
    if (!model.ok()) {
      std::fprintf(stderr, "bench_codecs: %s\n", model.error().c_str());
      continue;
    }
    // Normals: stored ones, else the area-weighted vertex normals a client would compute.
    NormalSet ns;
    bool stored = false;
    for (const Mesh& m : model.value().meshes) {
      for (const Primitive& p : m.primitives) {
        if (!p.normals.empty()) {
          stored = true;
          ns.normals.insert(ns.normals.end(), p.normals.begin(), p.normals.end());
        } else {
          for (const Vec3& n : areaWeightedVertexNormals(p)) {
            if (length(n) > 0) ns.normals.insert(ns.normals.end(), {float(n[0]), float(n[1]), float(n[2])});
          }
        }
      }
    }
    ns.source = name + (stored ? " (stored)" : " (area-weighted)");
    normal_sets.push_back(std::move(ns));

    Result<GltfOutput> built = buildGltf(model.value(), WriteOptions{}, GltfWriteHooks{}, "", false);
    if (!built.ok()) {
      std::fprintf(stderr, "bench_codecs: %s: %s\n", name.c_str(), built.error().c_str());
      continue;
    }
    GltfDocument plain;
    plain.json = json::parse(built.value().json);
    plain.bin = built.value().bin;
    std::vector<uint8_t> plain_glb = serializeGlb(plain);
    char row[512];
    std::snprintf(row, sizeof row, "| %s | raw glTF | %zu | %zu | - | - | - |", name.c_str(), plain_glb.size(), gz(plain_glb));
    byte_rows.push_back(row);

    // Ours: the default (geometry stream version 3, LZMA blocks), session 3's zlib blocks and
    // stream version 4 (range-coded streams, zlib blocks) for comparison, and the default with the
    // properties left in the extras (the geometry alone, as Draco's rows).
    for (int variant : {1, 2, 4, 0}) {
      GltfDocument enc;
      MepackEncodeStats stats;
      MepackEncodeOptions options;
      options.mesh.stream_version = variant == 4 ? 4 : 3;
      options.lzma_blocks = variant < 2;
      options.compress_properties = variant != 0;
      double enc_ms = compare::bestMilliseconds(3, [&] {
        enc = plain;
        encodeMepack(enc, options, &stats);
      });
      std::vector<uint8_t> glb = serializeGlb(enc);
      double dec_ms = compare::bestMilliseconds(kDecodeRuns, [&] {
        GltfDocument d = parseGlb(glb.data(), glb.size()).take();
        decodeMepack(d);
      });
      std::snprintf(row, sizeof row, "| %s | ours (MEPACK, required%s) | %zu | %zu | %zu | %.1f | %.1f |", name.c_str(),
                    variant == 1 ? "" : variant == 2 ? ", zlib blocks" : variant == 4 ? ", stream v4, zlib blocks" : ", geometry only: properties in extras", glb.size(),
                    gz(glb), stats.mesh_bytes, enc_ms, dec_ms);
      byte_rows.push_back(row);
    }
    // Draco.
    for (int level : {7, 10}) {
      GltfDocument enc;
      DracoOptions options;
      options.level = level;
      DracoStats stats;
      double enc_ms = compare::bestMilliseconds(3, [&] {
        enc = plain;
        encodeDraco(enc, options, &stats);
      });
      std::vector<uint8_t> glb = serializeGlb(enc);
      double dec_ms = compare::bestMilliseconds(kDecodeRuns, [&] {
        GltfDocument d = parseGlb(glb.data(), glb.size()).take();
        decodeDraco(d);
      });
      std::snprintf(row, sizeof row, "| %s | Draco level %d (14/10 bits) | %zu | %zu | %zu | %.1f | %.1f |", name.c_str(), level,
                    glb.size(), gz(glb), stats.bytes, enc_ms, dec_ms);
      byte_rows.push_back(row);
    }
    // The standard outputs of `mepack optimize --codec quantize|meshopt` on the same document.
    for (bool meshopt : {false, true}) {
      GltfDocument enc;
      QuantizeStats qs;
      MeshoptStats ms;
      double enc_ms = compare::bestMilliseconds(3, [&] {
        enc = plain;
        quantizeMeshes(enc, {}, &qs);
        if (meshopt) compressMeshopt(enc, &ms);
      });
      std::vector<uint8_t> glb = serializeGlb(enc);
      double dec_ms = 0;
      if (meshopt) {
        dec_ms = compare::bestMilliseconds(kDecodeRuns, [&] {
          GltfDocument d = parseGlb(glb.data(), glb.size()).take();
          decodeMeshopt(d);
        });
      }
      std::snprintf(row, sizeof row, "| %s | %s | %zu | %zu | %zu | %.1f | %s |", name.c_str(),
                    meshopt ? "EXT_meshopt_compression + KHR_mesh_quantization" : "KHR_mesh_quantization", glb.size(), gz(glb),
                    meshopt ? ms.bytes_after : size_t(0), enc_ms, meshopt ? std::to_string(dec_ms).substr(0, 5).c_str() : "-");
      byte_rows.push_back(row);
    }
    // meshopt codec on the geometry: positions quantized to 16 bits in the mesh bounds (4 x
    // uint16), normals as 4 x int8, indices with the index codec; then deflate (as gltfpack -cc
    // output is served). Payload only: the JSON would be the plain document's.
    {
      std::vector<std::vector<uint8_t>> parts;
      auto encode = [&] {
        parts.clear();
        for (const Mesh& m : model.value().meshes) {
          for (const Primitive& p : m.primitives) {
            Bounds b = computeBounds(p);
            size_t n = p.vertexCount();
            std::vector<uint16_t> q(n * 4, 0);
            for (size_t v = 0; v < n; ++v)
              for (int a = 0; a < 3; ++a) {
                float ext = std::max(1e-9f, b.max[a] - b.min[a]);
                q[v * 4 + a] = uint16_t(meshopt_quantizeUnorm((p.positions[v * 3 + a] - b.min[a]) / ext, 16));
              }
            std::vector<uint8_t> vb(meshopt_encodeVertexBufferBound(n, 8));
            vb.resize(meshopt_encodeVertexBuffer(vb.data(), vb.size(), q.data(), n, 8));
            parts.push_back(std::move(vb));
            if (!p.normals.empty()) {
              std::vector<int8_t> nq(n * 4, 0);
              for (size_t v = 0; v < n * 3; ++v) nq[v / 3 * 4 + v % 3] = int8_t(meshopt_quantizeSnorm(p.normals[v], 8));
              std::vector<uint8_t> nb(meshopt_encodeVertexBufferBound(n, 4));
              nb.resize(meshopt_encodeVertexBuffer(nb.data(), nb.size(), nq.data(), n, 4));
              parts.push_back(std::move(nb));
            }
            std::vector<uint8_t> ib(meshopt_encodeIndexBufferBound(p.indices.size(), n));
            ib.resize(meshopt_encodeIndexBuffer(ib.data(), ib.size(), p.indices.data(), p.indices.size()));
            parts.push_back(std::move(ib));
          }
        }
      };
      double enc_ms = compare::bestMilliseconds(3, encode);
      std::vector<uint8_t> all;
      for (const auto& part : parts) all.insert(all.end(), part.begin(), part.end());
      double dec_ms = compare::bestMilliseconds(kDecodeRuns, [&] {
        size_t k = 0;
        for (const Mesh& m : model.value().meshes) {
          for (const Primitive& p : m.primitives) {
            size_t n = p.vertexCount();
            std::vector<uint16_t> q(n * 4);
            meshopt_decodeVertexBuffer(q.data(), n, 8, parts[k].data(), parts[k].size());
            ++k;
            if (!p.normals.empty()) {
              std::vector<int8_t> nq(n * 4);
              meshopt_decodeVertexBuffer(nq.data(), n, 4, parts[k].data(), parts[k].size());
              ++k;
            }
            std::vector<uint32_t> idx(p.indices.size());
            meshopt_decodeIndexBuffer(idx.data(), idx.size(), parts[k].data(), parts[k].size());
            ++k;
          }
        }
      });
      std::snprintf(row, sizeof row, "| %s | meshopt codec (16-bit positions, payload only) | %zu | %zu | %zu | %.1f | %.1f |",
                    name.c_str(), all.size(), gz(all), all.size(), enc_ms, dec_ms);
      byte_rows.push_back(row);
    }

    // Properties: every node's extras (and the asset's).
    {
      std::vector<PropertyRecord> records;
      if (plain.json["asset"].contains("extras")) records.push_back({0, plain.json["asset"]["extras"]});
      for (size_t n = 0; n < plain.json["nodes"].size(); ++n) {
        if (plain.json["nodes"][n].contains("extras")) records.push_back({uint32_t(n + 1), plain.json["nodes"][n]["extras"]});
      }
      json all = json::array();
      for (const PropertyRecord& r : records) all.push_back(r.value);
      std::string text = all.dump();
      const uint8_t* t = reinterpret_cast<const uint8_t*>(text.data());
      std::string preset = presetDictionaryText(dict);
      std::vector<uint8_t> tokens = encodePropertyRecords(records, dict);
      size_t json_gz = deflateBytes(t, text.size(), 9).size() + 12;
      size_t json_preset = deflateBytes(t, text.size(), 9, preset).size();
      size_t ours = deflateBytes(tokens.data(), tokens.size(), 9).size();
      size_t ours_preset = deflateBytes(tokens.data(), tokens.size(), 9, preset).size();
      std::snprintf(row, sizeof row, "| %s | %s | %zu | %zu | %zu | %zu | %zu | %zu | %.3f |", name.c_str(),
                    inTraining(path) ? "train" : path.rfind("preset:", 0) == 0 ? "generated" : "held out", records.size(), text.size(), json_gz, json_preset, ours,
                    ours_preset, double(ours) / double(json_gz));
      prop_rows.push_back(row);
    }
    std::fprintf(stderr, "bench_codecs: %s done\n", name.c_str());
  }

  std::printf("## Bytes and times per model\n\n");
  std::printf("| model | encoding | file bytes | gzip -9 bytes | geometry payload bytes | encode ms | decode ms |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|\n");
  for (const std::string& r : byte_rows) std::printf("%s\n", r.c_str());

  std::printf("\n## Normal error (degrees) of each mapping\n\n");
  std::printf("| normals of | count | spherical 8+8 mean | max | oct 8+8 mean | max | oct 12+12 mean | max |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<float> everything;
  for (const NormalSet& ns : normal_sets) everything.insert(everything.end(), ns.normals.begin(), ns.normals.end());
  normal_sets.push_back({"all models", everything});
  for (const NormalSet& ns : normal_sets) {
    std::printf("| %s | %zu", ns.source.c_str(), ns.normals.size() / 3);
    for (NormalCodec c : {NormalCodec::Spherical8, NormalCodec::Oct8, NormalCodec::Oct12}) {
      NormalErrorStats e = measureNormalError(c, ns.normals.data(), ns.normals.size() / 3);
      std::printf(" | %.4f | %.4f", e.mean_degrees, e.max_degrees);
    }
    std::printf(" |\n");
  }

  std::printf("\n## Property compression (dictionary %s, %s, %zu entries)\n\n", dict.id.c_str(), dict.hash.c_str(),
              dict.entries.size());
  std::printf("| model | dictionary | records | JSON bytes | JSON + gzip | JSON + deflate, preset dictionary | ours (tokens + deflate) | ours + preset dictionary | ours / JSON+gzip |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const std::string& r : prop_rows) std::printf("%s\n", r.c_str());
  return 0;
}
