// One contender of the comparison: a tool or library configuration that turns the raw glTF
// baseline of a model into a file to store and send. Each adapter lives in its own
// compare/contender_<tool>.cpp and exposes a factory below; the harness measures every
// output the same way (bytes, gzip, decode, validator, surface error), so an adapter only
// produces the file and its encode times. A contender that cannot run reports a failed Status
// with the reason: the harness lists it as failed, never leaves it out.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack::compare {

struct ContenderInput {
  std::string model_name;
  std::string raw_glb;     // the raw baseline (float positions and normals, no compression)
  const Model* model = nullptr;  // the same model in memory (as read from the input)
  std::string work_dir;    // a folder of this contender's own
  std::string source_dir;  // repository root: node_modules/.bin and compare/*.mjs live here
  int runs = 3;            // at most this many encode (and decode) repetitions; the median is reported
  // No further repetition once the runs so far took this long in total: a run of seconds is
  // long against the timer's noise, and repeating the slow CLI tools (node start-up each time)
  // was most of a full report's wall time.
  double repeat_budget_seconds = 2.0;
  double timeout_seconds = 300;
};

// True while another timed run is wanted, given the times measured so far.
inline bool anotherRun(const ContenderInput& in, const std::vector<double>& times) {
  if (times.empty()) return true;
  if (int(times.size()) >= in.runs) return false;
  double total = 0;
  for (double t : times) total += t;
  return total < in.repeat_budget_seconds;
}

struct ContenderRun {
  Status status;                       // failed: why (the row is reported as failed)
  std::string output_path;             // the file to store and send
  std::vector<double> encode_seconds;  // one entry per run
  std::string command;                 // the command line or library call that produced it
  std::vector<std::string> notes;      // e.g. which pipeline stages ran
  // When the output uses an extension only the contender's own decoder reads (MEPACK_*):
  // a plain glTF decoded from it (what the surface error is measured on) and decode times.
  std::string decoded_path;
  std::vector<double> decode_seconds;
  nlohmann::json stats;  // the tool's own report when it has one (mepack: the pipeline report)
};

class Contender {
 public:
  virtual ~Contender() = default;
  virtual std::string name() const = 0;         // unique row name, e.g. "draco-q14-cl7"
  virtual std::string family() const = 0;       // "raw", "draco", "meshopt", "gltfpack", ...
  virtual std::string description() const = 0;  // one line for the report
  virtual bool isMepack() const { return false; }
  virtual ContenderRun run(const ContenderInput& input) const = 0;
};

using ContenderList = std::vector<std::unique_ptr<Contender>>;

// One factory per adapter file.
ContenderList makeRawContenders();            // compare/contender_raw.cpp
ContenderList makeDracoContenders();          // compare/contender_draco.cpp
ContenderList makeMeshoptContenders();        // compare/contender_meshopt.cpp
ContenderList makeGltfpackContenders();       // compare/contender_gltfpack.cpp
ContenderList makeGltfTransformContenders();  // compare/contender_gltf_transform.cpp
ContenderList makeMepackContenders();         // compare/contender_mepack.cpp

// Every contender, in report order.
ContenderList makeAllContenders();

}  // namespace mepack::compare
