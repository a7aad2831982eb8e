// mepack's own presets, run in-process on a copy of the input model: runPipeline
// (pipeline/pipeline.h), writeModel, then the output codec.
//   mepack-paper            the paper's pipeline as published: translation-only similarity
//                           mapping at delta 0.99 (section 4.1, as on the check-in island), the
//                           improved QEM (4.2), spherical normals 8+8 bits and the fixed
//                           dictionary + deflate (4.3.1) in MEPACK_mesh_compression/_properties;
//   mepack-best             our best compression: rigid-motion instancing, improved QEM,
//                           MEPACK_* with octahedral 12+12 normals and quantization chosen per
//                           mesh within the error budget's quantization share
//                           (pipeline/error_budget.h);
//   mepack-instance-draco   our instancing + simplification feeding Draco (14/10/12, level 7);
//   mepack-instance-meshopt the same feeding the meshopt codec (compare/standard_codecs.h).
// The stages that ran (from the pipeline's own report) are listed in the row's notes.
// Decoding MEPACK_* for measurement uses mepack's C++ decoder (formats/gltf_decode.h).
#include <array>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <mutex>

#include "compare/contender.h"
#include "compare/gltf_asset.h"
#include "compare/io_util.h"
#include "compare/standard_codecs.h"
#include "formats/gltf_decode.h"
#include "formats/gltf_document.h"
#include "formats/mepack_extension.h"
#include "formats/model_io.h"
#include "pipeline/pipeline.h"

namespace mepack::compare {
namespace {

enum class Preset { Paper, Best, InstanceDraco, InstanceMeshopt };

// The pipeline's output for one model and one set of options.
struct SharedPipeline {
  Status status;
  std::string plain_path;       // the optimized model as a plain GLB
  std::vector<double> seconds;  // runPipeline + writeModel, per timed run
  nlohmann::json report;        // the pipeline's report of the first run
  std::vector<double> gltf_mesh_position_tolerance;  // the error budget's, per glTF mesh
};

// Computes each key once; concurrent callers of the same key wait for the first one.
class PipelineCache {
 public:
  template <class Compute>
  std::shared_ptr<const SharedPipeline> get(const std::string& key, Compute compute) {
    std::promise<std::shared_ptr<const SharedPipeline>> promise;
    std::shared_future<std::shared_ptr<const SharedPipeline>> future;
    bool mine = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = entries_.find(key);
      if (it == entries_.end()) {
        future = promise.get_future().share();
        entries_.emplace(key, future);
        mine = true;
      } else {
        future = it->second;
      }
    }
    if (mine) {
      std::shared_ptr<const SharedPipeline> value;
      try {
        value = compute();
      } catch (const std::exception& e) {  // the waiting presets must not hang on a throw
        auto failed = std::make_shared<SharedPipeline>();
        failed->status = Status::error(std::string("pipeline threw: ") + e.what());
        value = failed;
      }
      promise.set_value(value);
    }
    return future.get();
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::shared_future<std::shared_ptr<const SharedPipeline>>> entries_;
};

class MepackContender : public Contender {
 public:
  MepackContender(std::string name, Preset preset, std::string description, std::shared_ptr<PipelineCache> cache)
      : name_(std::move(name)), preset_(preset), description_(std::move(description)), cache_(std::move(cache)) {}
  std::string name() const override { return name_; }
  std::string family() const override { return "mepack"; }
  std::string description() const override { return description_; }
  bool isMepack() const override { return true; }

  ContenderRun run(const ContenderInput& in) const override {
    ContenderRun r;
    std::filesystem::path dir(in.work_dir);
    r.output_path = (dir / (name_ + ".glb")).string();
    PipelineOptions options;
    MepackEncodeOptions encode;
    configure(options, encode);
    r.command = "runPipeline + writeModel + " + std::string(codecName());
    // The presets with the same pipeline options share one pipeline run per model (the
    // pipeline is deterministic): its output is encoded by each preset's codec, and each
    // row's encode time is the pipeline's median time plus that codec's time.
    std::string key = (dir.parent_path() / ("pipeline-" + pipelineKey() + ".glb")).string();
    std::shared_ptr<const SharedPipeline> pipeline = cache_->get(key, [&] { return runSharedPipeline(in, options, key); });
    if (!pipeline->status.ok()) { r.status = pipeline->status; return r; }
    // The error budget's quantization share (pipeline/error_budget.h), as `mepack optimize` does.
    const nlohmann::json budget = pipeline->report.value("error_budget", nlohmann::json::object());
    if (budget.value("encoder_position_tolerance", 0.0) > 0)
      encode.mesh.position_tolerance = budget["encoder_position_tolerance"].get<double>();
    encode.mesh_position_tolerance = pipeline->gltf_mesh_position_tolerance;
    double pipeline_seconds = median(pipeline->seconds);
    for (int i = 0; anotherRun(in, r.encode_seconds); ++i) {
      double t = nowSeconds();
      Status s = encodeOutput(pipeline->plain_path, r.output_path, encode, r.notes, i == 0);
      r.encode_seconds.push_back(pipeline_seconds + nowSeconds() - t);
      if (!s.ok()) { r.status = s; return r; }
    }
    r.stats = pipeline->report;
    nlohmann::json stages_json = pipeline->report.value("stages", nlohmann::json::array());
    if (pipelineKey() == "full")
      r.notes.push_back("one pipeline run shared by mepack-best, mepack-instance-draco and mepack-instance-meshopt (same options, "
                        "deterministic); encode time = its median " + std::to_string(int(pipeline_seconds * 1000)) +
                        " ms (" + std::to_string(pipeline->seconds.size()) + " runs) + this codec");
    std::string ran;
    for (const auto& st : stages_json) ran += (ran.empty() ? "" : ", ") + st.value("name", std::string("?"));
    r.notes.insert(r.notes.begin(), "stages ran: " + (ran.empty() ? std::string("none") : ran) + ", then " + codecName());
    if (preset_ == Preset::Paper || preset_ == Preset::Best) {
      // MEPACK_* is only readable by mepack's decoder: decode once to plain glTF for the surface
      // error, and time decoding (parse + decodeMepack) from bytes in memory.
      r.decoded_path = (dir / "decoded.glb").string();
      Status s = decodeFile(r.output_path, r.decoded_path);
      if (!s.ok()) { r.status = Status::error("mepack decode failed: " + s.message()); return r; }
      auto bytes = readFile(r.output_path);
      if (!bytes.ok()) { r.status = bytes.status(); return r; }
      while (anotherRun(in, r.decode_seconds)) {
        double t = nowSeconds();
        auto doc = mepack::parseGlb(bytes.value().data(), bytes.value().size());
        Status d = doc.ok() ? decodeMepack(doc.value()) : doc.status();
        r.decode_seconds.push_back(nowSeconds() - t);
        if (!d.ok()) { r.status = Status::error("mepack decode failed: " + d.message()); return r; }
      }
    }
    return r;
  }

 private:
  const char* codecName() const {
    switch (preset_) {
      case Preset::Paper: return "MEPACK_* (spherical normals, dictionary)";
      case Preset::Best: return "MEPACK_* (oct12 normals, dictionary)";
      case Preset::InstanceDraco: return "Draco 14/10/12 cl7";
      case Preset::InstanceMeshopt: return "meshopt";
    }
    return "?";
  }

  void configure(PipelineOptions& options, MepackEncodeOptions& encode) const {
    switch (preset_) {
      case Preset::Paper:
        options.instance.mode = InstanceMode::Paper;
        options.instance.similarity_threshold = 0.99;
        options.simplify.algorithm = SimplifyAlgorithm::Paper;
        encode.mesh.normal_codec = NormalCodec::Spherical8;
        break;
      case Preset::Best:
      case Preset::InstanceDraco:
      case Preset::InstanceMeshopt:
        options.instance.mode = InstanceMode::Full;
        options.simplify.algorithm = SimplifyAlgorithm::Paper;
        break;
    }
  }

  Status encodeOutput(const std::string& plain, const std::string& out, const MepackEncodeOptions& encode,
                      std::vector<std::string>& notes, bool first) const {
    if (preset_ == Preset::Paper || preset_ == Preset::Best) {
      auto doc = readGltfDocument(plain);
      if (!doc.ok()) return doc.status();
      MEPACK_RETURN_IF_ERROR(encodeMepack(doc.value(), encode));
      return writeGltfDocument(doc.value(), out);
    }
    auto asset = readGltfAsset(plain);
    if (!asset.ok()) return asset.status();
    Result<GltfAsset> coded = Status::error("not run");
    if (preset_ == Preset::InstanceDraco) {
      std::vector<std::string> codec_notes;
      double verify = 0;
      coded = encodeDracoAsset(asset.value(), DracoSettings{}, codec_notes, verify);
      if (first) notes.insert(notes.end(), codec_notes.begin(), codec_notes.end());
    } else {
      coded = encodeMeshoptAsset(asset.value());
    }
    if (!coded.ok()) return coded.status();
    return writeGlb(coded.value(), out);
  }

  // Which pipeline options the preset uses (presets with the same key share a run).
  std::string pipelineKey() const { return preset_ == Preset::Paper ? "paper" : "full"; }

  static std::shared_ptr<const SharedPipeline> runSharedPipeline(const ContenderInput& in, const PipelineOptions& options,
                                                                 const std::string& plain_path) {
    auto out = std::make_shared<SharedPipeline>();
    out->plain_path = plain_path;
    while (anotherRun(in, out->seconds)) {
      Model model = *in.model;
      double t = nowSeconds();
      PipelineReport report = runPipeline(model, options);
      WriteOptions write;  // geometry shared between material variants, as `mepack optimize` writes it
      write.share_geometry = options.instance.enabled && options.instance.share_geometry;
      Status s = writeModel(model, plain_path, write);
      out->seconds.push_back(nowSeconds() - t);
      if (!s.ok()) { out->status = s; break; }
      if (out->seconds.size() == 1) {
        out->report = report.json;
        out->gltf_mesh_position_tolerance = report.gltf_mesh_position_tolerance;
        out->report["simplification_by_class"] = trianglesByClass(*in.model, model);
      }
    }
    return out;
  }

  // Per IFC class: components and the triangles drawn for them before and after the pipeline
  // (each component's own mesh, so instancing does not change the count: the difference is
  // simplification), for the paper's Figure 11 rates.
  static nlohmann::json trianglesByClass(const Model& before, const Model& after) {
    std::map<std::string, std::array<size_t, 3>> rows;  // components, before, after
    auto add = [&](const Model& m, int column) {
      for (const Component& c : m.components) {
        if (c.mesh < 0 || size_t(c.mesh) >= m.meshes.size()) continue;
        auto& row = rows[c.ifc_class.empty() ? std::string("(no class)") : c.ifc_class];
        if (column == 1) ++row[0];
        row[size_t(column)] += m.meshes[size_t(c.mesh)].triangleCount();
      }
    };
    add(before, 1);
    add(after, 2);
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, row] : rows) j[name] = {{"components", row[0]}, {"triangles_before", row[1]}, {"triangles_after", row[2]}};
    return j;
  }

  std::string name_;
  Preset preset_;
  std::string description_;
  std::shared_ptr<PipelineCache> cache_;
};

}  // namespace

ContenderList makeMepackContenders() {
  ContenderList list;
  auto cache = std::make_shared<PipelineCache>();
  list.push_back(std::make_unique<MepackContender>(
      "mepack-paper", Preset::Paper,
      "mepack, the paper's pipeline as published: translation-only mapping at 0.99, improved QEM, spherical normals, dictionary + deflate",
      cache));
  list.push_back(std::make_unique<MepackContender>(
      "mepack-best", Preset::Best, "mepack, best compression: rigid-motion instancing, improved QEM, MEPACK_* with oct12 normals", cache));
  list.push_back(std::make_unique<MepackContender>("mepack-instance-draco", Preset::InstanceDraco,
                                                   "mepack instancing + simplification, then Draco 14/10/12 level 7", cache));
  list.push_back(std::make_unique<MepackContender>("mepack-instance-meshopt", Preset::InstanceMeshopt,
                                                   "mepack instancing + simplification, then the meshopt codec", cache));
  return list;
}

}  // namespace mepack::compare
