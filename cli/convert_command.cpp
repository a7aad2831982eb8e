// mepack convert: any supported input -> glTF/GLB, no optimization.
#include <chrono>
#include <cstdio>

#include "cli/cli_args.h"
#include "cli/commands.h"

namespace mepack::cli {

int runConvert(int argc, char** argv) {
  ArgParser args("convert", "Reads any supported model (.gltf, .glb, .obj) and writes it as glTF 2.0 without\n"
                            "optimizing it: one node per component, metadata in node extras.",
                 "-i input -o output.glb [options]");
  CommonArgs common;
  addCommonArgs(args, common, true, false);
  WriteOptions write;
  args.group("Output");
  args.flag("--pretty", &write.pretty_json, "indent the JSON of a .gltf");
  args.flag("--embed", &write.embed_buffers, ".gltf: embed the buffer as base64 instead of writing a .bin");
  if (int code = args.parseOrExit(argc, argv); code >= 0) return code;
  if (int code = requireArg("convert", common.input, "-i input"); code >= 0) return code;
  if (int code = requireArg("convert", common.output, "-o output"); code >= 0) return code;

  auto start = std::chrono::steady_clock::now();
  Model model;
  if (int code = loadModel(common.input, common.verbose, model); code != kExitOk) return code;
  if (int code = saveModel(model, common.output, write); code != kExitOk) return code;
  if (common.verbose)
    std::fprintf(stderr, "mepack: %s -> %s: %zu components, %zu meshes, %zu triangles, %zu bytes, %.2f s\n",
                 common.input.c_str(), common.output.c_str(), model.components.size(), model.meshes.size(),
                 model.triangleCount(), fileBytes(common.output),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return kExitOk;
}

}  // namespace mepack::cli
