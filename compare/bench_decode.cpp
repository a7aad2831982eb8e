// Decode-speed benchmark (issue 6, "our decoder must decode faster than Draco's"), C++ side:
// per model, the CPU time to decode the geometry of the DEFAULT `mepack optimize` output against
// Draco decoding the same geometry and against the peer file's Draco meshes.
//
//   build/bench_decode [--runs N] <name>.mepack.glb <name>.peer.glb [more pairs...]
//   build/bench_decode [--runs N] --dir DIR     (every DIR/<name>.mepack.glb with its <name>.peer.glb,
//                                                as compare/peer_check.sh leaves them)
//   --write-draco: also write <name>.draco7.glb and <name>.draco10.glb beside each of our files
//   (the same decoded document, Draco-compressed) for the browser benchmark
//   (compare/bench_decode_browser.mjs).
//   --ours-only: only our geometry columns (for `perf record`).
//
// Columns (milliseconds of CPU time, CLOCK_PROCESS_CPUTIME_ID, best of N runs, default 15; one
// thread; the files are read and parsed outside the timing):
// - ours, geometry: block decompression (LZMA or zlib) and every mesh stream (connectivity,
//   positions and the clustered-normal regeneration of flag bit 5) to float positions, float
//   normals and uint32 indices; what a viewer's decoder does before it uploads.
// - of which normals: regenerateClusteredNormals alone on the same streams' inputs (the decoded
//   positions welded back by exact value, which the encoder's welding makes the decoder's input,
//   and the parameters from the stream header, version 6's presets included; "-" when no stream
//   has clustered normals).
// - Draco 7 / Draco 10, same geometry: our decoded geometry (positions + normals + indices) of
//   every primitive encoded with Draco at level 7 and 10 (14-bit positions, 10-bit normals, as
//   glTF-Transform), decoded by draco::Decoder to float attributes and uint32 indices.
// - peer Draco: the peer file's (gltf-transform optimize --compress draco) Draco meshes decoded
//   the same way; the peer merges components, so its triangle count is given too.
// - ours, document / Draco 7, document: the whole decodeMepack (nodes and properties included)
//   and decodeDraco into plain glTF, for reference.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>

#include "compare/io_util.h"
#include "formats/byte_io.h"
#include "formats/draco_compression.h"
#include "formats/gltf_decode.h"
#include "formats/gltf_document.h"
#include "formats/lzma_stream.h"
#include "formats/mesh_block_layout.h"
#include "formats/mesh_stream_codec.h"
#include "formats/mesh_stream_codec_clustered_normals.h"
#include "formats/zlib_stream.h"

using namespace mepack;
using nlohmann::json;

namespace {

double cpuMilliseconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

// Smallest CPU time of `runs` calls of f.
double bestCpu(int runs, const std::function<void()>& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < runs; ++i) {
    const double t = cpuMilliseconds();
    f();
    best = std::min(best, cpuMilliseconds() - t);
  }
  return best;
}

// Smallest CPU time of f on `runs` copies of doc, each made right before its run and destroyed
// right after, both outside the timing. (Until session 8 all copies were made first and kept to
// the end: every decoded document then lived on, and the runs paid for fresh pages and a growing
// heap, 1.2_Boiler 17.9 ms against 4.5 ms this way.)
double bestCpuOnCopies(int runs, const GltfDocument& doc, const std::function<void(GltfDocument&)>& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < runs; ++i) {
    auto copy = std::make_unique<GltfDocument>(doc);
    const double t = cpuMilliseconds();
    f(*copy);
    best = std::min(best, cpuMilliseconds() - t);
  }
  return best;
}

struct Stream {
  size_t block = 0, offset = 0, length = 0;
};

struct OurGeometry {
  bool lzma = false;
  std::vector<std::pair<std::vector<uint8_t>, size_t>> blocks;  // compressed bytes, decompressed length
  std::vector<size_t> part_major;  // per block: its stream count when part-major (session 8), else 0
  std::vector<Stream> streams;
};

// The decompressed block b of g, its streams back to back (a part-major block put back together).
Result<std::vector<uint8_t>> blockStreams(const OurGeometry& g, size_t b) {
  const auto& [bytes, length] = g.blocks[b];
  Result<std::vector<uint8_t>> raw = g.lzma ? unlzmaBytes(bytes.data(), bytes.size(), length)
                                            : inflateBytes(bytes.data(), bytes.size(), length);
  if (!raw.ok() || !g.part_major[b]) return raw;
  std::vector<uint8_t> streams;
  std::vector<std::pair<size_t, size_t>> locations;
  MEPACK_RETURN_IF_ERROR(streamsOfPartMajorBlock(raw.value().data(), raw.value().size(), g.part_major[b], streams, locations));
  return streams;
}

// The document's mesh blocks and streams (after the stream table is expanded).
Result<OurGeometry> ourGeometry(GltfDocument doc) {
  MEPACK_RETURN_IF_ERROR(expandMepackTables(doc));
  OurGeometry g;
  const json& root = doc.json["extensions"]["MEPACK_mesh_compression"];
  g.lzma = root.is_object() && root.value("compression", "zlib") == "lzma";
  std::map<size_t, size_t> block_of_view;
  std::map<size_t, std::vector<std::pair<size_t, size_t>>> walked;  // blocks without stream lengths
  for (const json& mesh : doc.json["meshes"]) {
    for (const json& prim : mesh["primitives"]) {
      if (!prim.contains("extensions") || !prim["extensions"].contains("MEPACK_mesh_compression")) continue;
      const json& ext = prim["extensions"]["MEPACK_mesh_compression"];
      const size_t view = ext["bufferView"].get<size_t>();
      auto it = block_of_view.find(view);
      if (it == block_of_view.end()) {
        const json& v = doc.json["bufferViews"][view];
        const size_t off = v.value("byteOffset", size_t(0)), len = v["byteLength"].get<size_t>();
        if (off > doc.bin.size() || len > doc.bin.size() - off) return Status::error("bufferView past the end");
        g.blocks.push_back({std::vector<uint8_t>(doc.bin.begin() + long(off), doc.bin.begin() + long(off + len)),
                            ext["blockLength"].get<size_t>()});
        g.part_major.push_back(ext.contains("blockStreams") ? ext["blockStreams"].get<size_t>() : 0);
        it = block_of_view.emplace(view, g.blocks.size() - 1).first;
      }
      if (ext.contains("blockStream")) {
        // A part-major block: the streams' locations once its parts are put back together (the
        // timed decode below does that again, blockStreams).
        auto w = walked.find(view);
        if (w == walked.end()) {
          const auto& [bytes, length] = g.blocks[it->second];
          Result<std::vector<uint8_t>> b = g.lzma ? unlzmaBytes(bytes.data(), bytes.size(), length)
                                                  : inflateBytes(bytes.data(), bytes.size(), length);
          if (!b.ok()) return Status::error(b.error());
          std::vector<uint8_t> streams;
          std::vector<std::pair<size_t, size_t>> locations;
          MEPACK_RETURN_IF_ERROR(streamsOfPartMajorBlock(b.value().data(), b.value().size(), ext["blockStreams"].get<size_t>(),
                                                         streams, locations));
          w = walked.emplace(view, std::move(locations)).first;
        }
        const auto& [offset, length] = w->second.at(ext["blockStream"].get<size_t>());
        g.streams.push_back({it->second, offset, length});
        continue;
      }
      g.streams.push_back({it->second, ext["byteOffset"].get<size_t>(), ext["byteLength"].get<size_t>()});
    }
  }
  return g;
}

struct Decoded {
  std::vector<Primitive> primitives;
  size_t triangles = 0, vertices = 0;
};

Result<Decoded> decodeOurs(const OurGeometry& g) {
  std::vector<std::vector<uint8_t>> blocks;
  for (size_t b = 0; b < g.blocks.size(); ++b) {
    Result<std::vector<uint8_t>> streams = blockStreams(g, b);
    if (!streams.ok()) return Status::error(streams.error());
    blocks.push_back(streams.take());
  }
  Decoded d;
  for (const Stream& s : g.streams) {
    const std::vector<uint8_t>& block = blocks[s.block];
    if (s.offset > block.size() || s.length > block.size() - s.offset) return Status::error("stream past its block");
    Result<Primitive> p = decodeMeshStream(block.data() + s.offset, s.length);
    if (!p.ok()) return Status::error(p.error());
    d.triangles += p.value().indices.size() / 3;
    d.vertices += p.value().vertexCount();
    d.primitives.push_back(p.take());
  }
  return d;
}

struct NormalsInput {
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  ClusteredNormalsParams params;
};

// The regeneration's inputs of the clustered-normals streams (versions 3, 5 and 6; header layouts in
// docs/extensions/MEPACK_mesh_compression.md): decoded positions welded by exact value.
std::vector<NormalsInput> normalsInputs(const OurGeometry& g, const Decoded& d) {
  std::vector<NormalsInput> out;
  std::vector<std::vector<uint8_t>> blocks;
  for (size_t b = 0; b < g.blocks.size(); ++b) {
    Result<std::vector<uint8_t>> streams = blockStreams(g, b);
    blocks.push_back(streams.ok() ? streams.take() : std::vector<uint8_t>());
  }
  for (size_t k = 0; k < g.streams.size(); ++k) {
    const Stream& s = g.streams[k];
    if (blocks[s.block].size() < s.offset + 20) continue;
    const uint8_t* h = blocks[s.block].data() + s.offset;
    if ((h[4] != 3 && h[4] != 5 && h[4] != 6) || !(h[5] & 0x20)) continue;
    if (h[4] == 3 && blocks[s.block].size() < s.offset + 54) continue;
    size_t at = 44;  // version 3: the clustered-normal parameters follow the fixed header
    NormalsInput in;
    bool preset = false;
    if (h[4] >= 5) {  // versions 5 and 6: varint counts and grid before them
      ByteReader r(h, blocks[s.block].size() - s.offset);
      r.take(7);
      r.varint();
      if (h[4] == 5) r.varint();  // version 6 has no index count
      const uint8_t* bits = r.take(3);
      for (int a = 0; bits && a < 3; ++a) {
        const int b = bits[a] & 0x1f;
        const bool centred = h[4] == 6 && (bits[a] & 0x80);  // no lower bound
        for (int k = centred ? 1 : 0; k < (b ? 3 : 1); ++k) r.varint();
      }
      if (h[4] == 6 && !r.failed() && r.remaining() > 0 && (h[r.position()] == 3 || h[r.position()] == 4)) {
        // Version 6's presets (docs/extensions/MEPACK_mesh_compression.md, version 6).
        const bool kmeans = h[r.position()] == 3;
        in.params.method = kmeans ? StreamNormalMethod::KMeans : StreamNormalMethod::OnePass;
        in.params.max_iterations = 32;
        const uint64_t cos_bits = kmeans ? 0x3FE0000000000001ull : 0x3FEFFFFCCE4C8E64ull;
        std::memcpy(&in.params.cos_beta, &cos_bits, 8);
        preset = true;
      }
      if (r.failed() || (!preset && r.remaining() < 10)) continue;
      at = r.position();
    }
    if (!preset) {
      in.params.method = StreamNormalMethod(h[at]);
      in.params.max_iterations = h[at + 1];
      std::memcpy(&in.params.cos_beta, h + at + 2, 8);
    }
    const Primitive& p = d.primitives[k];
    std::map<std::array<uint32_t, 3>, uint32_t> ids;
    for (uint32_t v : p.indices) {
      std::array<uint32_t, 3> key;
      std::memcpy(key.data(), &p.positions[size_t(v) * 3], 12);
      auto [it, fresh] = ids.emplace(key, uint32_t(ids.size()));
      if (fresh) in.positions.insert(in.positions.end(), &p.positions[size_t(v) * 3], &p.positions[size_t(v) * 3] + 3);
      in.indices.push_back(it->second);
    }
    out.push_back(std::move(in));
  }
  return out;
}

// Every KHR_draco_mesh_compression buffer of a document.
std::vector<std::vector<uint8_t>> dracoBuffers(const GltfDocument& doc) {
  std::vector<std::vector<uint8_t>> out;
  if (!doc.json.contains("meshes")) return out;
  for (const json& mesh : doc.json["meshes"]) {
    for (const json& prim : mesh["primitives"]) {
      if (!prim.contains("extensions") || !prim["extensions"].contains("KHR_draco_mesh_compression")) continue;
      const json& v = doc.json["bufferViews"][prim["extensions"]["KHR_draco_mesh_compression"]["bufferView"].get<size_t>()];
      const size_t off = v.value("byteOffset", size_t(0)), len = v["byteLength"].get<size_t>();
      if (off > doc.bin.size() || len > doc.bin.size() - off) continue;
      out.emplace_back(doc.bin.begin() + long(off), doc.bin.begin() + long(off + len));
    }
  }
  return out;
}

// Draco meshes to float attributes and uint32 indices, as a viewer's decoder hands them over;
// returns the triangle count (or 0 on a decode error).
size_t decodeDracoBuffers(const std::vector<std::vector<uint8_t>>& buffers) {
  size_t triangles = 0;
  for (const std::vector<uint8_t>& b : buffers) {
    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(b.data()), b.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    if (!decoded.ok()) return 0;
    const draco::Mesh& mesh = *decoded.value();
    const size_t n = mesh.num_points();
    for (int a = 0; a < mesh.num_attributes(); ++a) {
      const draco::PointAttribute* att = mesh.attribute(a);
      const int width = att->num_components();
      std::vector<float> data(n * size_t(width));
      for (draco::PointIndex p(0); p < uint32_t(n); ++p) {
        att->ConvertValue<float>(att->mapped_index(p), int8_t(width), &data[p.value() * size_t(width)]);
      }
    }
    std::vector<uint32_t> indices(size_t(mesh.num_faces()) * 3);
    for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f) {
      for (int c = 0; c < 3; ++c) indices[f.value() * 3 + size_t(c)] = mesh.face(f)[c].value();
    }
    triangles += mesh.num_faces();
  }
  return triangles;
}

Result<GltfDocument> readGlbFile(const std::string& path) {
  Result<std::vector<uint8_t>> bytes = compare::readFile(path);
  if (!bytes.ok()) return Status::error(bytes.error());
  return parseGlb(bytes.value().data(), bytes.value().size());
}

int usage() {
  std::fprintf(stderr, "usage: bench_decode [--runs N] (--dir DIR | ours.mepack.glb peer.glb ...)\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 15;
  bool write_draco = false, ours_only = false;
  std::vector<std::pair<std::string, std::string>> pairs;
  std::string command = "build/bench_decode";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--write-draco") {
      write_draco = true;
    } else if (a == "--ours-only") {
      ours_only = true;
    } else if (a == "--runs" && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--dir" && i + 1 < argc) {
      const std::string dir = argv[++i];
      std::vector<std::string> names;
      for (const auto& f : std::filesystem::directory_iterator(dir)) {
        const std::string n = f.path().filename().string();
        const std::string suffix = ".mepack.glb";
        if (n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0) {
          names.push_back(n.substr(0, n.size() - suffix.size()));
        }
      }
      std::sort(names.begin(), names.end());
      for (const std::string& n : names) pairs.push_back({dir + "/" + n + ".mepack.glb", dir + "/" + n + ".peer.glb"});
    } else if (i + 1 < argc) {
      pairs.push_back({argv[i], argv[i + 1]});
      ++i;
    } else {
      return usage();
    }
  }
  if (pairs.empty()) return usage();

  double load[3] = {0, 0, 0};
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3) load[0] = load[1] = load[2] = -1;
    std::fclose(f);
  }
  std::printf("# command: %s\n", command.c_str());
  std::printf("# CPU ms (CLOCK_PROCESS_CPUTIME_ID), best of %d, one thread; load average %.2f %.2f %.2f\n", runs, load[0],
              load[1], load[2]);
  std::printf("| model | triangles | ours, geometry ms | of which normals ms | Draco 7 ms | Draco 10 ms | Draco 7 / ours | "
              "peer triangles | peer Draco ms | peer / ours | ours, document ms | Draco 7, document ms |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& [ours_path, peer_path] : pairs) {
    std::string name = std::filesystem::path(ours_path).filename().string();
    name = name.substr(0, name.find(".mepack.glb"));
    Result<GltfDocument> ours = readGlbFile(ours_path);
    if (!ours.ok()) {
      std::fprintf(stderr, "bench_decode: %s: %s\n", ours_path.c_str(), ours.error().c_str());
      continue;
    }
    Result<OurGeometry> geometry = ourGeometry(ours.value());
    if (!geometry.ok()) {
      std::fprintf(stderr, "bench_decode: %s: %s\n", ours_path.c_str(), geometry.error().c_str());
      continue;
    }
    Result<Decoded> decoded = decodeOurs(geometry.value());
    if (!decoded.ok()) {
      std::fprintf(stderr, "bench_decode: %s: %s\n", ours_path.c_str(), decoded.error().c_str());
      continue;
    }
    const double ours_ms = bestCpu(runs, [&] { decodeOurs(geometry.value()); });
    const std::vector<NormalsInput> inputs = normalsInputs(geometry.value(), decoded.value());
    const double normals_ms = bestCpu(runs, [&] {
      for (const NormalsInput& in : inputs) regenerateClusteredNormals(in.positions, in.indices, in.params);
    });
    // "-" when no stream has clustered normals.
    char normals[32] = "-";
    if (!inputs.empty()) std::snprintf(normals, sizeof normals, "%.2f", normals_ms);
    if (ours_only) {
      std::printf("| %s | %zu | %.2f | %s | - | - | - | - | - | - | - | - |\n", name.c_str(), decoded.value().triangles, ours_ms,
                  normals);
      continue;
    }
    const double ours_doc_ms = bestCpuOnCopies(runs, ours.value(), [](GltfDocument& d) { decodeMepack(d); });
    GltfDocument plain = ours.value();
    Status s = decodeMepack(plain);
    if (!s.ok()) {
      std::fprintf(stderr, "bench_decode: %s: %s\n", ours_path.c_str(), s.message().c_str());
      continue;
    }
    // Draco on the same (decoded) geometry.
    double draco_ms[2] = {0, 0}, draco_doc_ms = 0;
    for (int i = 0; i < 2; ++i) {
      GltfDocument enc = plain;
      DracoOptions options;
      options.level = i == 0 ? 7 : 10;
      Status e = encodeDraco(enc, options);
      if (!e.ok()) {
        std::fprintf(stderr, "bench_decode: %s: Draco: %s\n", name.c_str(), e.message().c_str());
        continue;
      }
      if (write_draco) {
        const std::string stem = ours_path.size() > 11 && ours_path.compare(ours_path.size() - 11, 11, ".mepack.glb") == 0
                                     ? ours_path.substr(0, ours_path.size() - 11)
                                     : ours_path;
        const std::string out = stem + (i == 0 ? ".draco7.glb" : ".draco10.glb");
        std::vector<uint8_t> glb = serializeGlb(enc);
        Status w = compare::writeFile(out, glb.data(), glb.size());
        if (!w.ok()) std::fprintf(stderr, "bench_decode: %s\n", w.message().c_str());
      }
      const std::vector<std::vector<uint8_t>> buffers = dracoBuffers(enc);
      draco_ms[i] = bestCpu(runs, [&] { decodeDracoBuffers(buffers); });
      if (i == 0) draco_doc_ms = bestCpuOnCopies(runs, enc, [](GltfDocument& d) { decodeDraco(d); });
    }
    // The peer file's own Draco meshes.
    double peer_ms = 0;
    size_t peer_triangles = 0;
    Result<GltfDocument> peer = readGlbFile(peer_path);
    if (peer.ok()) {
      const std::vector<std::vector<uint8_t>> buffers = dracoBuffers(peer.value());
      peer_triangles = decodeDracoBuffers(buffers);
      peer_ms = bestCpu(runs, [&] { decodeDracoBuffers(buffers); });
    } else {
      std::fprintf(stderr, "bench_decode: %s: %s\n", peer_path.c_str(), peer.error().c_str());
    }
    std::printf("| %s | %zu | %.2f | %s | %.2f | %.2f | %.2f | %zu | %.2f | %.2f | %.2f | %.2f |\n", name.c_str(),
                decoded.value().triangles, ours_ms, normals, draco_ms[0], draco_ms[1], draco_ms[0] / ours_ms,
                peer_triangles, peer_ms, peer_ms / ours_ms, ours_doc_ms, draco_doc_ms);
    std::fflush(stdout);
  }
  return 0;
}
