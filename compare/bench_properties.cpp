// Benchmark of the MEPACK_properties stream (issue 6): per model, the bytes of the node and asset
// extras as JSON + gzip (what a plain glTF or a Draco file sends), JSON + deflate with the
// dictionary as preset, stream version 1 and version 2 (both groupings, with and without the
// preset dictionary) and what the encoder picks; and the time to restore the properties:
// JSON text parsed by nlohmann (what a decoder of a plain or Draco file pays) against inflate +
// decode of version 1 and version 2.
//
//   build/bench_properties [model files...]   (default: every shared real model)
//
// Every model is converted to plain glTF by the writer first (one node per component,
// properties in extras), as in compare/bench_codecs.cpp. Times are the best of 5 runs, single
// thread. "held out": not in the training set of the dictionary (assets/dictionary/).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "formats/gltf_writer.h"
#include "formats/model_io.h"
#include "formats/property_dictionary.h"
#include "formats/zlib_stream.h"
#include "compare/io_util.h"

using namespace mepack;
using nlohmann::json;

namespace {

bool inTraining(const std::string& path) {
  for (const char* t : {"hvac_heating.ifc", "Elektro_080729.ifc", "1.2_BoilerGasRadiatorDomesticHotWater.ifc",
                        "2.2_HeatPumpFloorHeating.ifc", "AC11-Institute-Var-2-IFC.ifc"}) {
    if (std::filesystem::path(path).filename() == t) return true;
  }
  return false;
}

size_t deflated(const std::vector<uint8_t>& bytes, const std::string& preset = std::string()) {
  return deflateBytes(bytes.data(), bytes.size(), 9, preset).size();
}

uint64_t readVarint(const std::vector<uint8_t>& b, size_t& at) {
  uint64_t v = 0;
  for (int shift = 0; at < b.size() && shift < 64; shift += 7) {
    uint8_t c = b[at++];
    v |= uint64_t(c & 0x7f) << shift;
    if (!(c & 0x80)) break;
  }
  return v;
}

// Where the bytes of a version-2/3 column stream go: the sections grouped by kind (layout in
// docs/extensions/MEPACK_properties.md), each group's concatenation deflated on its own (so the
// parts add up to a little more than the whole stream deflated).
std::string breakdown(const std::vector<uint8_t>& stream) {
  size_t at = 5;  // magic, version
  const uint8_t version = stream[4];
  readVarint(stream, at);  // dictionary entries
  readVarint(stream, at);  // records
  size_t count = size_t(readVarint(stream, at));
  std::vector<size_t> lengths(count);
  for (size_t& l : lengths) l = size_t(readVarint(stream, at));
  const size_t fixed = version >= 8 ? 19 : version >= 3 ? 18 : 15;
  // structure, generic, definitions, layouts, fields, systems, text, numbers, ids, values
  std::vector<std::vector<uint8_t>> parts(10);
  for (size_t i = 0; i < count; ++i) {
    // Version 8's section 18 (the GlobalIds' high bits) counts with the ids.
    size_t g = i == 0 ? 0 : i == 1 ? 1 : i <= 6 ? 2 : i == 7 ? 3 : i <= 13 ? 4 : i == 14 ? 5 : i < fixed ? std::min<size_t>(i - 9, 8) : 9;
    parts[g].insert(parts[g].end(), stream.begin() + long(at), stream.begin() + long(at + lengths[i]));
    at += lengths[i];
  }
  std::string out;
  for (size_t g = 0; g < parts.size(); ++g) {
    out += " | " + std::to_string(parts[g].size()) + " -> " + std::to_string(parts[g].empty() ? 0 : deflated(parts[g]));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string models_dir = std::getenv("MEPACK_MODELS") ? std::getenv("MEPACK_MODELS") : MEPACK_DEFAULT_MODELS_DIR;
  std::vector<std::string> files;
  bool want_breakdown = false;
  std::string dump_dir;  // --dump DIR: writes <model>.mpkp, the sent stream before deflate
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--breakdown") want_breakdown = true;
    else if (std::string(argv[i]) == "--dump" && i + 1 < argc) dump_dir = argv[++i];
    else files.push_back(argv[i]);
  }
  const bool given = !files.empty();
  if (files.empty()) {
    for (const auto& sub : std::filesystem::directory_iterator(models_dir)) {
      if (!sub.is_directory()) continue;
      for (const auto& f : std::filesystem::directory_iterator(sub.path())) {
        std::string ext = f.path().extension().string();
        if (ext == ".ifc" || ext == ".gltf" || ext == ".glb") files.push_back(f.path().string());
      }
    }
    std::sort(files.begin(), files.end());
  }
  const PropertyDictionary& dict = builtinPropertyDictionary();
  const std::string preset = presetDictionaryText(dict);
  std::string command = "build/bench_properties";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  std::printf("# bench_properties: %s\n", given ? "given models" : ("every model under " + models_dir).c_str());
  std::printf("# command: %s\n", command.c_str());
  std::printf("# dictionary %s, %s, %zu entries\n\n", dict.id.c_str(), dict.hash.c_str(), dict.entries.size());
  std::vector<std::string> size_rows, time_rows, breakdown_rows;
  for (const std::string& path : files) {
    std::string name = std::filesystem::path(path).stem().string();
    Result<Model> model = readModel(path);
    if (!model.ok()) {
      std::fprintf(stderr, "bench_properties: %s\n", model.error().c_str());
      continue;
    }
    Result<GltfDocument> doc = buildGltfDocument(model.value(), WriteOptions{}, GltfWriteHooks{}, "", false);
    if (!doc.ok()) {
      std::fprintf(stderr, "bench_properties: %s: %s\n", name.c_str(), doc.error().c_str());
      continue;
    }
    const json& j = doc.value().json;
    std::vector<PropertyRecord> records;
    if (j["asset"].contains("extras")) records.push_back({0, j["asset"]["extras"]});
    for (size_t n = 0; n < j["nodes"].size(); ++n) {
      if (j["nodes"][n].contains("extras")) records.push_back({uint32_t(n + 1), j["nodes"][n]["extras"]});
    }
    json all = json::array();
    for (const PropertyRecord& r : records) all.push_back(r.value);
    std::string text_string = all.dump();
    std::vector<uint8_t> text(text_string.begin(), text_string.end());
    std::vector<uint8_t> v1 = encodePropertyRecords(records, dict, 1);
    // Version 2 as session 3 sent it: the smallest of both groupings, with and without preset.
    size_t v2_best = SIZE_MAX;
    for (PropertyGrouping g : {PropertyGrouping::kSetRuns, PropertyGrouping::kWholeList}) {
      std::vector<uint8_t> v2 = encodePropertyRecords(records, dict, 2, g);
      v2_best = std::min({v2_best, deflated(v2), deflated(v2, preset)});
    }
    std::vector<uint8_t> runs = encodePropertyRecords(records, dict, kPropertyStreamVersion, PropertyGrouping::kSetRuns);
    std::vector<uint8_t> whole = encodePropertyRecords(records, dict, kPropertyStreamVersion, PropertyGrouping::kWholeList);
    CompressedProperties chosen = compressPropertyRecords(records, dict);
    size_t json_gz = deflated(text) + 12;  // + gzip header and trailer
    char row[768];
    std::snprintf(row, sizeof row, "| %s | %s | %zu | %zu | %zu | %zu | %zu | %zu | %zu | %zu | %zu | %zu | %zu (%s%s%s) | %.3f |",
                  name.c_str(), inTraining(path) ? "train" : "held out", records.size(), text.size(), json_gz,
                  deflated(text, preset), deflated(v1), deflated(v1, preset), v2_best, deflated(runs), deflated(runs, preset),
                  deflated(whole, preset), chosen.deflated.size(),
                  chosen.grouping == PropertyGrouping::kSetRuns ? "set runs" : "whole lists", chosen.preset ? ", preset" : "", chosen.zopfli ? ", zopfli" : "",
                  double(chosen.deflated.size()) / double(json_gz));
    size_rows.push_back(row);
    if (!dump_dir.empty()) {
      std::vector<uint8_t> sent = encodePropertyRecords(records, dict, kPropertyStreamVersion, chosen.grouping);
      std::string out_path = (std::filesystem::path(dump_dir) / (name + ".mpkp")).string();
      if (FILE* f = std::fopen(out_path.c_str(), "wb")) {
        std::fwrite(sent.data(), 1, sent.size(), f);
        std::fclose(f);
      }
    }
    if (want_breakdown) {
      std::vector<uint8_t> sent = encodePropertyRecords(records, dict, kPropertyStreamVersion, chosen.grouping);
      breakdown_rows.push_back("| " + name + " | " + std::to_string(sent.size()) + " -> " + std::to_string(deflated(sent)) +
                               breakdown(sent) + " |");
    }

    // Restore times: parse the JSON text / inflate + decode each stream.
    std::vector<uint8_t> z1 = deflateBytes(v1.data(), v1.size(), 9);
    double parse_ms = compare::bestMilliseconds(5, [&] { json parsed = json::parse(text_string); });
    // The sent stream may be LZMA (chosen.lzma): unpack it as a decoder does.
    auto decodeMs = [&](const std::vector<uint8_t>& z, size_t raw, const std::string& compression, bool with_preset) {
      return compare::bestMilliseconds(5, [&] {
        Result<std::vector<uint8_t>> bytes = unpackPropertyBytes(z.data(), z.size(), raw, compression, with_preset, dict);
        if (!bytes.ok()) {
          std::fprintf(stderr, "bench_properties: %s: %s\n", name.c_str(), bytes.error().c_str());
          return;
        }
        Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bytes.value().data(), bytes.value().size(), dict);
        if (!back.ok()) std::fprintf(stderr, "bench_properties: %s: %s\n", name.c_str(), back.error().c_str());
      });
    };
    double v1_ms = decodeMs(z1, v1.size(), "deflate", false);
    double v2_ms = decodeMs(chosen.deflated, chosen.raw_size, chosen.lzma ? "lzma" : "deflate", chosen.preset);
    std::snprintf(row, sizeof row, "| %s | %zu | %.2f | %.2f | %.2f |", name.c_str(), text.size(), parse_ms, v1_ms, v2_ms);
    time_rows.push_back(row);
    std::fprintf(stderr, "bench_properties: %s done\n", name.c_str());
  }
  std::printf("## Property bytes (deflate -9)\n\n");
  std::printf("| model | dictionary | records | JSON bytes | JSON + gzip | JSON + preset | v1 | v1 + preset | v2 (smallest of 4) | v%d set runs | v%d set runs + preset | v%d whole lists + preset | v%d as sent | sent / JSON+gzip |\n",
              kPropertyStreamVersion, kPropertyStreamVersion, kPropertyStreamVersion, kPropertyStreamVersion);
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const std::string& r : size_rows) std::printf("%s\n", r.c_str());
  if (want_breakdown) {
    std::printf("\n## Where the sent stream's bytes go (bytes before -> after deflate, each part deflated alone)\n\n");
    std::printf("| model | whole stream | structure | generic records | definitions | layouts | component fields | systems | literal text | decimals | ids | value columns |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const std::string& r : breakdown_rows) std::printf("%s\n", r.c_str());
  }
  std::printf("\n## Property restore time (ms, best of 5)\n\n");
  std::printf("| model | JSON bytes | parse JSON text (nlohmann) | v1: inflate + decode | sent stream (v%d): inflate + decode |\n", kPropertyStreamVersion);
  std::printf("|---|---:|---:|---:|---:|\n");
  for (const std::string& r : time_rows) std::printf("%s\n", r.c_str());
  return 0;
}
