// IFC import (IFC2X3 and IFC4, STEP text) on IFC++ with its Carve geometry kernel.
//
// Each IfcProduct with a body representation becomes one Component: GlobalId, Name, IFC class
// ("IfcPipeSegment"), PredefinedType / ObjectType, the type object's name, every property set
// and quantity set of the instance and its type, its systems, its storey and its colour.
//
// Geometry stays in the product's own frame and the placement becomes the transform, so that
// identical products can later be instanced. Products drawn from the same IfcRepresentationMap
// (IfcMappedItem) share one Mesh and differ only in their transforms. Lengths are in metres
// whatever the file's units. IFC is Z up and glTF is Y up: every component transform starts with
// the rotation (x, y, z) -> (x, z, -y), i.e. transform = R_zup_to_yup * placement [* mapping].
//
// IFC++'s headers are heavy and pollute the global namespace; they are included only by
// formats/ifc_*.cpp, never by this header.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {

struct IfcReadOptions {
  bool include_spaces = false;      // also import IfcSpace volumes (skipped by default)
  bool share_mapped_items = true;   // IfcMappedItem over one IfcRepresentationMap -> one shared Mesh
  bool silence_library_output = true;  // swallow what IFC++/Carve print to stdout/stderr while reading
  int circle_segments = 14;         // vertices per full circle when tessellating curved solids (IFC++ default 14)
  // Files larger than this are imported in chunks (formats/ifc_chunk.h) of about chunk_bytes of
  // STEP text each, which bounds IFC++'s memory (~15 bytes per byte of text); 0 never chunks.
  // The chunked import gives the same model as the single pass.
  uint64_t chunk_above_bytes = 64ull << 20;
  uint64_t chunk_bytes = 48ull << 20;
  // 2: the next chunk is parsed while one is converted (IFC++'s parser on a second thread; the
  // geometry stays on one, as Carve has global state). The model is the same for 1 and 2.
  int threads = 2;
};

// Reads an IFC file. Returns an error (one line, naming the file) when the file is not IFC or
// holds no IFC project; survivable problems (a product whose geometry fails) become warnings in
// Model::warnings, naming the product's GlobalId and class. Never throws.
Result<Model> readIfc(const std::string& path, const IfcReadOptions& options = {});

// Same as readIfc on bytes already in memory; `name` is used in messages only.
Result<Model> readIfcFromMemory(const std::string& bytes, const std::string& name,
                                const IfcReadOptions& options = {});

// True when the bytes start like a STEP (ISO-10303-21) file: the cheap check used by dispatch.
bool looksLikeIfc(const std::string& first_bytes);

// One product's geometry as IFC++'s own converter bakes it into world coordinates (mapped items
// and placements applied by IFC++, metres, then the same Z-up to Y-up rotation as readIfc).
// Used by tests to check that mesh x transform from readIfc reproduces IFC++'s world geometry.
struct IfcBakedProduct {
  std::string id;                 // GlobalId
  std::string ifc_class;
  std::vector<float> positions;   // x, y, z per triangle corner (a triangle soup), metres, world
};
Result<std::vector<IfcBakedProduct>> bakeIfcWorldGeometry(const std::string& path,
                                                          const IfcReadOptions& options = {});

}  // namespace mepack
