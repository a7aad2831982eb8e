// Fuzz target: the IFC import (formats/ifc_reader.h) on STEP text in memory: our header checks
// (ISO-10303-21, FILE_SCHEMA, DATA, END-ISO-10303-21), IFC++'s STEP parser, our unit handling
// (SI prefixes, conversion-based units, derived units), property/quantity extraction, mapped-item
// nesting limits and the per-product geometry conversion with every exception caught; on inputs of
// odd length also the STEP scanner (formats/step_scanner.h) and the chunked import
// (formats/ifc_chunk.h) with chunks of a few hundred bytes, so that closures, list filtering and
// the merge of chunk models see hostile text too.
// IFC++ and Carve are Debian's uninstrumented builds: they are exercised but give the fuzzer no
// coverage feedback (docs/hardening.md says what is in and out of scope).
// Library console output is left on (run with -close_fd_mask=3): the silencer redirects fd 2,
// which would also swallow a sanitizer report.
#include <cstddef>
#include <cstdint>
#include <string>

#include "formats/ifc_reader.h"
#include "pipeline/check_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mepack::IfcReadOptions options;
  options.silence_library_output = false;
  options.circle_segments = 8;  // small tessellations keep each run fast
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (size % 2 == 1) {
    options.chunk_above_bytes = 1;
    options.chunk_bytes = 256;
    options.threads = 1;
  } else {
    options.chunk_above_bytes = 0;  // the single pass
  }
  mepack::Result<mepack::Model> model = mepack::readIfcFromMemory(bytes, "fuzz.ifc", options);
  (void)model;
  return 0;
}
