#include "pipeline/error_budget_levels.h"

#include <algorithm>

#include "formats/mesh_stream_codec.h"
#include "formats/zlib_stream.h"

namespace mepack {

size_t estimatedGeometryBytes(const Mesh& mesh, double position_tolerance, const Model& model, size_t mesh_index,
                              const NormalOptions* normals) {
  // The normals decide much of the size: where the decoder cannot rebuild them they are sent
  // for every vertex. So the candidate gets them as the normals stage will make them, in a model
  // of its own with the components that draw it (the stage looks at their IFC classes).
  Model one;
  one.meshes.push_back(mesh);
  if (normals != nullptr && normals->method != NormalMethod::Keep) {
    for (const Component& c : model.components)
      if (c.mesh >= 0 && size_t(c.mesh) == mesh_index) {
        Component copy;
        copy.name = c.name;
        copy.ifc_class = c.ifc_class;
        copy.predefined_type = c.predefined_type;
        copy.object_type = c.object_type;
        copy.type_name = c.type_name;
        copy.transform = c.transform;
        copy.mesh = 0;
        one.components.push_back(std::move(copy));
      }
    NormalOptions o = *normals;
    o.threads = 1;  // called per mesh from a parallel loop
    regenerateNormals(one, o);
  }
  MeshStreamOptions o;
  o.position_tolerance = std::max(position_tolerance, 1e-9);
  // As mepack optimize encodes: normals the decoder makes again by the pipeline's method are not
  // sent (MeshStreamOptions::made_normals).
  if (normals != nullptr && normals->method != NormalMethod::Keep) {
    o.made_normals = *normals;
    o.made_normals.threads = 1;
  }
  size_t bytes = 0;
  for (const Primitive& p : one.meshes[0].primitives) {
    if (p.indices.empty() || p.vertexCount() == 0) continue;
    const std::vector<uint8_t> stream = encodeMeshStream(p, o);
    bytes += deflateBytes(stream.data(), stream.size(), 9).size();
  }
  return bytes;
}

}  // namespace mepack
