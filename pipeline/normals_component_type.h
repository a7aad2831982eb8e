// What a component's type says about its shape, for the skip step of normal regeneration.
//
// The paper's first step (section 4.3.2) checks "whether the mesh description of the component is
// already accurate enough according to the component type and number of triangles". Geometry
// alone misjudges two cases: a pipe fitting or valve whose round parts are a small share of its
// edges (a flanged elbow, a valve body with a round handle) looks "mostly planar" and stays
// faceted; and a wall or slab with a few bevelled or noisy edges looks curved and gets smoothed
// gradients. The IFC class, and for untyped or proxy objects the names, settle most of these.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/model.h"

namespace mepack {

enum class ShapeHint : uint8_t {
  Unknown,  // no rule (e.g. IfcDuctSegment: round or rectangular); geometry decides
  Planar,   // predominantly plane faces: walls, slabs, plates, doors, cable trays, ...
  Curved,   // round cross-sections: pipes, elbows, bends, valves, pumps, tanks, ...
};

const char* shapeHintName(ShapeHint hint);

// From the IFC class first (IfcPipeSegment, IfcPipeFitting, IfcValve, ... are curved; IfcWall,
// IfcSlab, IfcPlate, ... planar), then from the words of the predefined type, object type, type
// name and name, case-insensitively: English keys at the start of a word ("pipe", "elbow",
// "bend", "round", ...: "ground" is not round), German ones anywhere in a word because German
// compounds them ("Rohr", "Bogen", "Ventil": "Heizungsrohr"). Curved words win over planar
// ones. Unknown when nothing matches.
ShapeHint shapeHintForComponent(const Component& component);

// One hint per mesh of the model (levels of detail included) from the components that use it:
// Curved if any of them is curved, Planar if all that have a hint are planar, else Unknown.
std::vector<ShapeHint> meshShapeHints(const Model& model);

}  // namespace mepack
