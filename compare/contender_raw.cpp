// Raw baseline contenders: the raw glTF as mepack's glTF writer emits it (float positions and
// normals, uint32/uint16 indices, no compression), and the same file after gzip -9 (zlib,
// in-process): the cost of sending it from a web server with Content-Encoding: gzip.
#include <filesystem>

#include "compare/contender.h"
#include "compare/io_util.h"
#include "formats/model_io.h"

namespace mepack::compare {
namespace {

class RawContender : public Contender {
 public:
  std::string name() const override { return "raw"; }
  std::string family() const override { return "raw"; }
  std::string description() const override { return "raw GLB from mepack's writer: float32 positions/normals, no compression"; }
  ContenderRun run(const ContenderInput& in) const override {
    ContenderRun r;
    r.output_path = (std::filesystem::path(in.work_dir) / "raw.glb").string();
    r.command = "writeModel(model, raw.glb) (mepack convert)";
    for (int i = 0; anotherRun(in, r.encode_seconds); ++i) {
      double t = nowSeconds();
      Status s = writeModel(*in.model, r.output_path);
      r.encode_seconds.push_back(nowSeconds() - t);
      if (!s.ok()) { r.status = s; return r; }
    }
    return r;
  }
};

class RawGzipContender : public Contender {
 public:
  std::string name() const override { return "raw+gzip"; }
  std::string family() const override { return "raw"; }
  std::string description() const override { return "raw GLB compressed with gzip level 9 (zlib, in-process)"; }
  ContenderRun run(const ContenderInput& in) const override {
    ContenderRun r;
    r.output_path = (std::filesystem::path(in.work_dir) / "raw.glb.gz").string();
    r.command = "gzip -9 raw.glb (zlib deflate level 9, in-process)";
    auto bytes = readFile(in.raw_glb);
    if (!bytes.ok()) { r.status = bytes.status(); return r; }
    std::vector<uint8_t> gz;
    for (int i = 0; anotherRun(in, r.encode_seconds); ++i) {
      double t = nowSeconds();
      gz = gzipBytes(bytes.value(), 9);
      r.encode_seconds.push_back(nowSeconds() - t);
    }
    r.status = writeFile(r.output_path, gz.data(), gz.size());
    return r;
  }
};

}  // namespace

ContenderList makeRawContenders() {
  ContenderList list;
  list.push_back(std::make_unique<RawContender>());
  list.push_back(std::make_unique<RawGzipContender>());
  return list;
}

}  // namespace mepack::compare
