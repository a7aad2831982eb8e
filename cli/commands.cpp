#include "cli/commands.h"

#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "cli/cli_args.h"

namespace mepack::cli {

int loadModel(const std::string& path, bool verbose, Model& model, const ReadOptions& options) {
  Result<Model> result = readModel(path, options);
  if (!result.ok()) {
    printError(result.error());
    return kExitBadInput;
  }
  model = result.take();
  if (verbose)
    for (const std::string& w : model.warnings) std::fprintf(stderr, "mepack: %s: warning: %s\n", path.c_str(), w.c_str());
  return kExitOk;
}

int saveModel(const Model& model, const std::string& path, const WriteOptions& options) {
  Status status = writeModel(model, path, options);
  if (!status.ok()) {
    printError(status.message());
    return kExitBadInput;
  }
  return kExitOk;
}

size_t fileBytes(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  size_t total = size_t(fs::file_size(path, ec));
  if (ec) return 0;
  if (fileExtension(path) == ".gltf") {
    // External buffers count too: a .gltf is only as small as its .bin files.
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return total;
    nlohmann::json doc = nlohmann::json::parse(f, nullptr, false);
    std::fclose(f);
    if (doc.is_object() && doc.contains("buffers") && doc["buffers"].is_array())
      for (const auto& b : doc["buffers"])
        if (b.is_object() && b.contains("uri") && b["uri"].is_string()) {
          std::string uri = b["uri"].get<std::string>();
          if (uri.rfind("data:", 0) == 0) continue;
          size_t size = size_t(fs::file_size(fs::path(path).parent_path() / uri, ec));
          if (!ec) total += size;
        }
  }
  return total;
}

int requireArg(const std::string& command, const std::string& value, const char* flag) {
  if (!value.empty()) return -1;
  std::fprintf(stderr, "mepack %s: missing %s (see mepack %s --help)\n", command.c_str(), flag, command.c_str());
  return kExitUsage;
}

}  // namespace mepack::cli
