// Geometry shared between meshes that differ only in material.
//
// The instancing stage (pipeline/instance.h) maps a component onto a representative's geometry
// even when their materials differ; the component then references a mesh that holds the
// representative's geometry with the component's own materials (a "material variant"). The
// model keeps such a copy as an ordinary mesh, so every stage and reader sees complete meshes;
// the glTF writer (formats/gltf_writer.h) recognizes primitives with the same geometry and
// points them at one set of POSITION/NORMAL/TEXCOORD_0/COLOR_0/index accessors, each with its
// own material. Recognition is by content (bit for bit), not by a flag, so a later stage that
// changes one copy and not the other only loses the sharing, never the correctness.
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "pipeline/model.h"

namespace mepack {

// True when two primitives have the same geometry bit for bit: positions, normals, uvs, colours
// and indices. Materials may differ.
bool sameGeometry(const Primitive& a, const Primitive& b);

// A hash of a primitive's geometry (never of its material): the sizes and a sample of up to a
// few hundred words of each array, so hashing a station's 10 million triangles costs little;
// equal for primitives of sameGeometry (collisions are resolved by sameGeometry).
uint64_t geometryHash(const Primitive& primitive);

// Primitives seen so far, by geometry. find() returns the id given to the first added primitive
// of the same geometry, or -1; add() records one. The primitives must outlive the index.
class GeometryIndex {
 public:
  int64_t find(const Primitive& primitive) const;
  void add(const Primitive& primitive, int64_t id);

 private:
  std::unordered_multimap<uint64_t, std::pair<const Primitive*, int64_t>> entries_;
};

// What a model stores once geometry is shared (what the glTF writer writes), over the meshes
// that components reference (their own mesh and their levels of detail).
struct GeometrySharing {
  size_t meshes = 0;      // distinct meshes referenced by components' `mesh` (glTF meshes of components)
  size_t geometries = 0;  // ... of which distinct geometry sets (a mesh's primitives without materials)
  size_t triangles = 0;   // stored triangles: each distinct primitive geometry once (LODs included)
  size_t vertices = 0;    // stored vertices, likewise
  size_t bytes = 0;       // raw float/uint32 geometry arrays, likewise (pipeline/model.h ByteBreakdown without properties)
};
GeometrySharing measureGeometrySharing(const Model& model);

}  // namespace mepack
