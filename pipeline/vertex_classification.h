// Vertex classification for simplification (the paper's section 4.2.2, Figure 4).
//
// Per surface (index topology), a vertex is simple-enclosed when the edges opposite it in its
// triangles form one closed polyline and each of its edges has exactly two triangles. Among
// those, by the number of feature edges (dihedral angle above a threshold) at the vertex:
// none = ordinary, exactly two = inner-edge, one or more than two = poignant-angular. Otherwise
// the vertex is open-complex: complex when one of its edges is not shared by exactly one or two
// triangles (or its fan is not one disc or half-disc), boundary when its opposite edges form an
// open polyline.
//
// The paper names reducible, lagging-reducible and irreducible vertices but leaves the mapping to
// its Figure 4; we read it as follows (docs/simplification.md):
//   ordinary                                    -> reducible (k = 1 in Eq. 6)
//   inner-edge; boundary on a smooth line       -> lagging-reducible (k = 2), and it may only move
//                                                  along its two feature/boundary edges
//   poignant-angular, complex, boundary corner  -> irreducible
// A boundary vertex is on a smooth line when its two boundary edges turn by less than the feature
// angle and no feature edge meets it. Associated vertices are combined into one class per
// position: irreducible if any of them is, else lagging if any is, and a lagging position whose
// lines (over all its surfaces) do not continue through exactly two neighbours -- a corner where
// three seams meet -- is irreducible.
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline/mesh_geometry.h"
#include "pipeline/surface_division.h"

namespace mepack {

enum class VertexType : uint8_t { Ordinary, InnerEdge, PoignantAngular, Complex, Boundary };
enum class Reducibility : uint8_t { Reducible, LaggingReducible, Irreducible };

struct VertexClassification {
  std::vector<VertexType> vertex_type;          // per vertex of the division
  std::vector<Reducibility> position_kind;      // per associated position
  std::vector<std::vector<uint32_t>> lines;     // per position: neighbour positions it may slide to
  // Per position: neighbours across a feature edge in any surface (also for irreducible
  // positions); empty where a complex or boundary vertex sits. Used beyond the paper (slides).
  std::vector<std::vector<uint32_t>> feature_neighbours;
  size_t feature_edges = 0;                     // undirected feature edges found (index topology)
};

// `vertex_points`: the coordinates of each vertex of the division (metres).
VertexClassification classifyVertices(const SurfaceDivision& division, const std::vector<Vec3>& vertex_points,
                                      double feature_angle_degrees);

}  // namespace mepack
