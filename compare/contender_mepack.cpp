// mepack's own presets, run in-process through pipeline/pipeline.h's runPipeline and
// formats/model_io.h's writeModel on a copy of the input model:
//   mepack-paper            the paper's pipeline as published (section 4: similarity mapping,
//                           improved QEM, spherical normals, fixed dictionary + gzip);
//   mepack-best             our best-compression pipeline;
//   mepack-instance-draco   our instancing and simplification feeding Draco;
//   mepack-instance-meshopt the same feeding the meshopt codec.
// Each preset runs whatever stages exist in this build; the stages that ran (from the
// pipeline's own report) are listed in the row's notes, so a preset whose stages are not yet
// merged is visibly the plain writer, not a silent stand-in.
#include <filesystem>
#include <fstream>

#include "compare/contender.h"
#include "compare/io_util.h"
#include "formats/model_io.h"

#if __has_include("pipeline/pipeline.h")
#include "pipeline/pipeline.h"
#define MEPACK_HAVE_PIPELINE 1
#endif

namespace mepack::compare {
namespace {

enum class Preset { Paper, Best, InstanceDraco, InstanceMeshopt };

class MepackContender : public Contender {
 public:
  MepackContender(std::string name, Preset preset, std::string description)
      : name_(std::move(name)), preset_(preset), description_(std::move(description)) {}
  std::string name() const override { return name_; }
  std::string family() const override { return "mepack"; }
  std::string description() const override { return description_; }
  bool isMepack() const override { return true; }

  ContenderRun run(const ContenderInput& in) const override {
    ContenderRun r;
    r.output_path = (std::filesystem::path(in.work_dir) / (name_ + ".glb")).string();
#ifndef MEPACK_HAVE_PIPELINE
    r.status = Status::error("pipeline/pipeline.h is not in this build");
    return r;
#else
    PipelineOptions options;
    WriteOptions write;
    configure(options, write);
    r.command = "runPipeline + writeModel (" + name_ + ")";
    nlohmann::json stages_json;
    for (int i = 0; i < in.runs; ++i) {
      Model model = *in.model;
      double t = nowSeconds();
      PipelineReport report = runPipeline(model, options);
      Status s = writeModel(model, r.output_path, write);
      r.encode_seconds.push_back(nowSeconds() - t);
      if (!s.ok()) { r.status = s; return r; }
      if (i == 0) {
        stages_json = report.json.value("stages", nlohmann::json::array());
        r.stats = report.json;
      }
    }
    std::string ran;
    for (const auto& st : stages_json) ran += (ran.empty() ? "" : ", ") + st.value("name", std::string("?"));
    r.notes.push_back("stages ran: " + (ran.empty() ? std::string("none (plain writer)") : ran));
    return r;
#endif
  }

 private:
#ifdef MEPACK_HAVE_PIPELINE
  // Stage options per preset; each stage's block joins here when its options are in PipelineOptions.
  void configure(PipelineOptions& options, WriteOptions& write) const {
    options.threads = 0;
    (void)write;
    switch (preset_) {
      case Preset::Paper:
        // Section 4.1 as published: translation-only matching, delta = 0.99 as on the check-in island.
        options.instance.mode = InstanceMode::Paper;
        options.instance.similarity_threshold = 0.99;
        break;
      case Preset::Best:
        options.instance.mode = InstanceMode::Full;
        break;
      case Preset::InstanceDraco:
      case Preset::InstanceMeshopt:
        options.instance.mode = InstanceMode::Full;
        break;
    }
  }
#endif
  std::string name_;
  Preset preset_;
  std::string description_;
};

}  // namespace

ContenderList makeMepackContenders() {
  ContenderList list;
  list.push_back(std::make_unique<MepackContender>(
      "mepack-paper", Preset::Paper, "mepack, the paper's pipeline as published (similarity 0.99, improved QEM, spherical normals, dictionary + gzip)"));
  list.push_back(std::make_unique<MepackContender>("mepack-best", Preset::Best, "mepack, best-compression pipeline"));
  list.push_back(std::make_unique<MepackContender>("mepack-instance-draco", Preset::InstanceDraco,
                                                   "mepack instancing + simplification, then Draco"));
  list.push_back(std::make_unique<MepackContender>("mepack-instance-meshopt", Preset::InstanceMeshopt,
                                                   "mepack instancing + simplification, then meshopt"));
  return list;
}

}  // namespace mepack::compare
