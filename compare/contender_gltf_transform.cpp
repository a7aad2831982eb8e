// glTF-Transform 4.5 CLI (node_modules/.bin/gltf-transform, meshoptimizer 1.x and draco3d
// inside) on the raw baseline: `optimize --compress draco`, `optimize --compress meshopt`
// (each with its defaults: flatten, join, instance, weld, simplify at error 1e-4, ...; only
// texture compression is off, there are no textures), `dedup` then `instance`, and `simplify`
// (defaults: ratio 0, error 1e-4). Encode time is the tool's wall time, including node start.
#include <filesystem>

#include "compare/contender.h"
#include "compare/io_util.h"

namespace mepack::compare {
namespace {

class GltfTransformContender : public Contender {
 public:
  // Each step is one CLI call "<command> <in> <out> [flags]"; steps chain through temp files.
  struct Step {
    std::string command;
    std::vector<std::string> flags;
  };
  GltfTransformContender(std::string name, std::vector<Step> steps) : name_(std::move(name)), steps_(std::move(steps)) {}
  std::string name() const override { return name_; }
  std::string family() const override { return "gltf-transform"; }
  std::string description() const override {
    std::string d = "glTF-Transform 4.5 CLI:";
    for (size_t i = 0; i < steps_.size(); ++i) {
      d += (i ? " then " : " ") + steps_[i].command;
      for (const std::string& f : steps_[i].flags) d += " " + f;
    }
    return d;
  }
  ContenderRun run(const ContenderInput& in) const override {
    ContenderRun r;
    std::filesystem::path dir(in.work_dir);
    r.output_path = (dir / (name_ + ".glb")).string();
    std::string tool = (std::filesystem::path(in.source_dir) / "node_modules/.bin/gltf-transform").string();
    if (!std::filesystem::exists(tool)) {
      r.status = Status::error(tool + " not found (run setup.sh / npm ci)");
      return r;
    }
    for (int run = 0; anotherRun(in, r.encode_seconds); ++run) {
      double total = 0;
      std::string input = in.raw_glb;
      for (size_t s = 0; s < steps_.size(); ++s) {
        std::string output = s + 1 == steps_.size() ? r.output_path : (dir / (name_ + ".step" + std::to_string(s) + ".glb")).string();
        std::vector<std::string> argv = {tool, steps_[s].command, input, output};
        argv.insert(argv.end(), steps_[s].flags.begin(), steps_[s].flags.end());
        if (run == 0) {
          std::string line = "gltf-transform " + steps_[s].command + " " + std::filesystem::path(input).filename().string() + " " +
                             std::filesystem::path(output).filename().string();
          for (const std::string& f : steps_[s].flags) line += " " + f;
          r.command += (r.command.empty() ? "" : " && ") + line;
        }
        CommandResult c = runCommand(argv, in.timeout_seconds);
        if (c.exit_code != 0) {
          std::string tail = c.output.substr(c.output.size() > 300 ? c.output.size() - 300 : 0);
          for (char& ch : tail) if (ch == '\n') ch = ' ';
          r.status = Status::error("gltf-transform " + steps_[s].command + " exited with " + std::to_string(c.exit_code) + ": " + tail);
          return r;
        }
        total += c.seconds;
        input = output;
      }
      r.encode_seconds.push_back(total);
    }
    return r;
  }

 private:
  std::string name_;
  std::vector<Step> steps_;
};

}  // namespace

ContenderList makeGltfTransformContenders() {
  using Step = GltfTransformContender::Step;
  ContenderList list;
  list.push_back(std::make_unique<GltfTransformContender>(
      "gltf-transform-draco", std::vector<Step>{{"optimize", {"--compress", "draco", "--texture-compress", "false"}}}));
  list.push_back(std::make_unique<GltfTransformContender>(
      "gltf-transform-meshopt", std::vector<Step>{{"optimize", {"--compress", "meshopt", "--texture-compress", "false"}}}));
  list.push_back(std::make_unique<GltfTransformContender>("gltf-transform-dedup-instance",
                                                          std::vector<Step>{{"dedup", {}}, {"instance", {}}}));
  list.push_back(std::make_unique<GltfTransformContender>("gltf-transform-simplify", std::vector<Step>{{"simplify", {}}}));
  return list;
}

}  // namespace mepack::compare
