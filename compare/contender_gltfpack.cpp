// gltfpack 0.18 (Debian's /usr/bin/gltfpack) on the raw baseline: -c (meshopt codec), -cc
// (higher compression) and -si 0.5 (simplify to half the triangles). gltfpack also quantizes,
// merges meshes and nodes and drops extras, as users get it by default. Encode time is the
// tool's wall time, including process start.
#include <filesystem>

#include "compare/contender.h"
#include "compare/io_util.h"

namespace mepack::compare {
namespace {

class GltfpackContender : public Contender {
 public:
  GltfpackContender(std::string name, std::vector<std::string> flags) : name_(std::move(name)), flags_(std::move(flags)) {}
  std::string name() const override { return name_; }
  std::string family() const override { return "gltfpack"; }
  std::string description() const override {
    std::string d = "gltfpack 0.18";
    for (const std::string& f : flags_) d += " " + f;
    return d;
  }
  ContenderRun run(const ContenderInput& in) const override {
    ContenderRun r;
    r.output_path = (std::filesystem::path(in.work_dir) / (name_ + ".glb")).string();
    std::vector<std::string> argv = {"gltfpack", "-i", in.raw_glb, "-o", r.output_path};
    argv.insert(argv.end(), flags_.begin(), flags_.end());
    for (const std::string& a : argv) r.command += (r.command.empty() ? "" : " ") + a;
    for (int i = 0; anotherRun(in, r.encode_seconds); ++i) {
      CommandResult c = runCommand(argv, in.timeout_seconds);
      if (c.exit_code != 0) {
        std::string tail = c.output.substr(c.output.size() > 300 ? c.output.size() - 300 : 0);
        for (char& ch : tail) if (ch == '\n') ch = ' ';
        r.status = Status::error("gltfpack exited with " + std::to_string(c.exit_code) + ": " + tail);
        return r;
      }
      r.encode_seconds.push_back(c.seconds);
    }
    return r;
  }

 private:
  std::string name_;
  std::vector<std::string> flags_;
};

}  // namespace

ContenderList makeGltfpackContenders() {
  ContenderList list;
  list.push_back(std::make_unique<GltfpackContender>("gltfpack-c", std::vector<std::string>{"-c"}));
  list.push_back(std::make_unique<GltfpackContender>("gltfpack-cc", std::vector<std::string>{"-cc"}));
  list.push_back(std::make_unique<GltfpackContender>("gltfpack-si0.5", std::vector<std::string>{"-si", "0.5"}));
  return list;
}

}  // namespace mepack::compare
