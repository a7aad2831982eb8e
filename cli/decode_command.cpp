// mepack decode: compressed glTF (MEPACK_mesh_compression, MEPACK_properties,
// KHR_draco_mesh_compression, EXT_meshopt_compression) -> plain glTF 2.0 that any viewer reads
// (KHR_mesh_quantization attributes stay quantised: every viewer reads them).
#include <chrono>
#include <cstdio>
#include <vector>

#include "cli/cli_args.h"
#include "cli/commands.h"
#include "formats/gltf_decode.h"
#include "formats/output_encoding.h"

namespace mepack::cli {

int runDecode(int argc, char** argv) {
  ArgParser args("decode", "Decodes MEPACK_mesh_compression, MEPACK_properties, KHR_draco_mesh_compression and\n"
                           "EXT_meshopt_compression "
                           "into plain glTF 2.0 (float attributes, node extras).",
                 "in.glb -o plain.glb   (or -i in.glb -o plain.glb)");
  CommonArgs common;
  addCommonArgs(args, common, true, false);
  std::vector<std::string> free;
  args.positional(&free, "in.glb", 1);
  if (int code = args.parseOrExit(argc, argv); code >= 0) return code;
  if (common.input.empty() && !free.empty()) common.input = free[0];
  if (int code = requireArg("decode", common.input, "input"); code >= 0) return code;
  if (int code = requireArg("decode", common.output, "-o output"); code >= 0) return code;

  auto start = std::chrono::steady_clock::now();
  Result<GltfDocument> doc = readGltfDocument(common.input);
  if (!doc.ok()) {
    std::fprintf(stderr, "mepack: %s\n", doc.error().c_str());
    return kExitBadInput;
  }
  DecodeStats stats;
  Status s = decodeMepack(doc.value(), &stats);
  if (s.ok()) s = decodeMeshopt(doc.value());
  if (s.ok()) s = decodeDraco(doc.value());
  if (!s.ok()) {
    std::fprintf(stderr, "mepack: %s: %s\n", common.input.c_str(), s.message().c_str());
    return kExitBadInput;
  }
  s = writeGltfDocument(doc.value(), common.output);
  if (!s.ok()) {
    std::fprintf(stderr, "mepack: %s\n", s.message().c_str());
    return kExitBadInput;
  }
  if (common.verbose)
    std::fprintf(stderr, "mepack: %s -> %s: %zu primitives, %zu property records decoded in %.3f s\n",
                 common.input.c_str(), common.output.c_str(), stats.primitives, stats.property_records,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return kExitOk;
}

}  // namespace mepack::cli
