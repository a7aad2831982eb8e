// Wavefront OBJ reader: each `o`/`g` group becomes a component, `usemtl` runs become primitives
// of that component's mesh, `.mtl` colours (Kd, d / Tr) become materials.
//
// - Positions are taken as metres (OBJ has no units); `v x y z r g b` vertex colours are read.
// - Faces may use v, v/vt, v//vn, v/vt/vn with positive or negative (relative) indices;
//   polygons are fan-triangulated; faces with fewer than 3 vertices are skipped with a warning.
// - A primitive keeps normals/uvs only when every face corner in it has them.
// - Unknown statements are ignored (one warning for all); an index out of range, a malformed
//   number or a non-finite coordinate is an error naming the line. Never crashes on hostile input.
#pragma once

#include <cstddef>
#include <string>

#include "formats/model_io.h"
#include "formats/result.h"
#include "pipeline/model.h"

namespace mepack {

Result<Model> readObj(const std::string& path, const ReadOptions& options = {});

// The same from text in memory. `mtl_dir` is where mtllib files are looked up ("" = none);
// `default_name` names faces before the first o/g.
Result<Model> readObjFromMemory(const char* text, size_t size, const std::string& mtl_dir,
                                const std::string& default_name = "object", const ReadOptions& options = {});

}  // namespace mepack
