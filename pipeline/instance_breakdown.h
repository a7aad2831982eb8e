// Where the stored triangles of an optimized model are: one row per stored geometry (a glTF
// mesh and its material variants count once, as the writer stores them), with what
// simplification did to it and the error-budget share it got, and a summary per component
// type. For the JSON report of `mepack optimize` (pipeline/pipeline.cpp) and docs/similarity.md.
#pragma once

#include <cstddef>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/model.h"

namespace mepack {

// Per-mesh inputs, indexed like model.meshes (each may be empty or shorter: missing values are
// reported as unknown):
//   triangles_before_simplify: triangles of the mesh as the simplification stage got it;
//   instance_deviation: largest verified instancing deviation of the components drawing it
//     (metres, world; pipeline/error_budget.h meshInstanceDeviation);
//   simplify_share: the simplification bound it was given (metres, world);
//   simplify_deviation: the deviation of its simplified surface measured after the stage
//     (metres, world; 0 when unchanged).
struct StoredGeometryInputs {
  std::vector<size_t> triangles_before_simplify;
  std::vector<double> instance_deviation;
  std::vector<double> simplify_share;
  std::vector<double> simplify_deviation;
};

// {"geometries": n, "triangles": stored, "rows": [...the `rows` largest by stored triangles...],
//  "by_type": [...per (ifc_class, type_name) of the geometry's first component...],
//  "by_share": [...geometries and triangles per band of the simplification share they got...]}. Deterministic.
// A row's "triangles" are its mesh's; its "stored_triangles" leave out primitives an earlier row
// (in mesh order) already stores (InstanceOptions::share_parts), and the totals and by_type sum
// those. "triangles_before_simplify" are per mesh as the simplification stage got it.
nlohmann::json storedGeometryBreakdown(const Model& model, const StoredGeometryInputs& inputs, size_t rows = 40);

}  // namespace mepack
