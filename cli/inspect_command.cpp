// mepack inspect: what a model holds (components, unique meshes, triangles, bytes by kind, classes).
#include <cstdio>
#include <map>

#include <nlohmann/json.hpp>

#include "cli/cli_args.h"
#include "cli/commands.h"
#include "pipeline/pipeline.h"

namespace mepack::cli {

int runInspect(int argc, char** argv) {
  ArgParser args("inspect", "Prints what a model holds: components, unique meshes, stored and drawn triangles,\n"
                            "vertices, bytes by kind (as raw float/uint32 arrays), components by IFC class, property\n"
                            "sets and systems.",
                 "-i input [--json]");
  CommonArgs common;
  addCommonArgs(args, common, false, false);
  bool as_json = false;
  args.group("Output");
  args.flag("--json", &as_json, "print JSON instead of text");
  if (int code = args.parseOrExit(argc, argv); code >= 0) return code;
  if (int code = requireArg("inspect", common.input, "-i input"); code >= 0) return code;

  Model model;
  if (int code = loadModel(common.input, common.verbose, model); code != kExitOk) return code;
  nlohmann::json summary = modelSummary(model);
  std::map<std::string, size_t> classes;
  for (const Component& c : model.components) ++classes[c.ifc_class.empty() ? "(none)" : c.ifc_class];
  summary["file"] = common.input;
  summary["file_bytes"] = fileBytes(common.input);
  summary["classes"] = classes;
  summary["warnings"] = model.warnings.size();
  // IFC view (issue 3): property sets and systems by the number of components that carry them, and
  // per class the components with geometry and their drawn triangles (for the web-ifc cross-check).
  std::map<std::string, size_t> property_sets, systems;
  nlohmann::json by_class = nlohmann::json::object();
  size_t with_geometry = 0;
  for (const Component& c : model.components) {
    std::map<std::string, bool> sets;
    for (const Property& p : c.properties) sets[p.set] = true;
    for (const auto& entry : sets) ++property_sets[entry.first];
    for (const std::string& system : c.systems) ++systems[system];
    auto& k = by_class[c.ifc_class.empty() ? "(none)" : c.ifc_class];
    if (k.is_null()) k = {{"components", 0}, {"with_geometry", 0}, {"triangles", 0}};
    k["components"] = k["components"].get<size_t>() + 1;
    if (c.mesh >= 0 && c.mesh < static_cast<int32_t>(model.meshes.size())) {
      ++with_geometry;
      k["with_geometry"] = k["with_geometry"].get<size_t>() + 1;
      k["triangles"] = k["triangles"].get<size_t>() + model.meshes[c.mesh].triangleCount();
    }
  }
  summary["components_with_geometry"] = with_geometry;
  summary["property_sets"] = property_sets;
  summary["systems"] = systems;
  summary["class_geometry"] = by_class;

  if (as_json) {
    std::printf("%s\n", summary.dump(2).c_str());
    return kExitOk;
  }
  const auto& b = summary["bytes"];
  std::printf("%s: %zu bytes on disk\n", common.input.c_str(), summary["file_bytes"].get<size_t>());
  std::printf("  components       %zu\n", model.components.size());
  std::printf("  unique meshes    %zu\n", model.meshes.size());
  std::printf("  materials        %zu\n", model.materials.size());
  std::printf("  triangles        %zu stored, %zu drawn\n", model.triangleCount(), model.instancedTriangleCount());
  std::printf("  vertices         %zu\n", model.vertexCount());
  std::printf("  properties       %zu\n", summary["properties"].get<size_t>());
  std::printf("  bytes (raw)      positions %zu, normals %zu, uvs %zu, colors %zu, indices %zu, properties %zu, total %zu\n",
              b["positions"].get<size_t>(), b["normals"].get<size_t>(), b["uvs"].get<size_t>(), b["colors"].get<size_t>(),
              b["indices"].get<size_t>(), b["properties"].get<size_t>(), b["total"].get<size_t>());
  std::printf("  classes\n");
  for (const auto& [name, count] : classes) std::printf("    %-28s %zu\n", name.c_str(), count);
  if (!property_sets.empty()) {
    std::printf("  property sets    %zu (components carrying each)\n", property_sets.size());
    for (const auto& [name, count] : property_sets)
      std::printf("    %-28s %zu\n", name.empty() ? "(loose)" : name.c_str(), count);
  }
  if (!systems.empty()) {
    std::printf("  systems          %zu (components in each)\n", systems.size());
    for (const auto& [name, count] : systems) std::printf("    %-28s %zu\n", name.c_str(), count);
  }
  if (!model.warnings.empty()) std::printf("  warnings         %zu (see -v)\n", model.warnings.size());
  return kExitOk;
}

}  // namespace mepack::cli
