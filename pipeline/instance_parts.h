// Parts shared between meshes (beyond the paper's whole-component mapping).
//
// Composite products are unions of closed solids (a clevis hanger is a clamp ring and a rod, a
// trapeze hanger a strut and two rods). Two hangers whose rods were cut to other lengths are
// different geometries, so whole-component mapping stores both, although their rings are the
// same part at the same place in their frames. This pass splits such meshes into one primitive
// per recurring part plus one for the rest, and gives every copy of a part the same vertices
// bit for bit, so the glTF writer stores the part once (pipeline/instance_geometry.h: primitives
// of equal geometry share their accessors, each with its own material). Every component keeps
// its node and its mesh; only primitives are shared.
//
// A part is a connected piece of a primitive (triangles joined through shared positions). Parts
// recur when their canonical forms agree: positions on a grid of `quantum` in the mesh frame
// (no motion: the frame already is the product's), triangles sorted with their winding kept.
// Copies are replaced by the first one (lowest mesh index), so each moves by at most the grid
// cell; the rebuilt mesh is measured against the original like an instance (a sampled
// symmetric Hausdorff distance) and kept only within the tolerance left to each component.
#pragma once

#include <cstddef>
#include <vector>

#include "pipeline/model.h"

namespace mepack {

struct PartSharingOptions {
  double quantum = 1e-5;         // metres (mesh units): grid of the canonical form
  size_t min_part_triangles = 24;  // smaller parts are not worth a primitive of their own
  size_t max_parts_per_mesh = 8;   // shared parts a mesh takes at most (the largest): each is a primitive, a draw call
  double tolerance = 0.001;      // metres, world: largest deviation of a component after the pass
  int threads = 0;
};

struct PartSharingStats {
  size_t meshes_split = 0;       // meshes rebuilt with shared parts
  size_t shared_parts = 0;       // distinct parts stored once for several meshes
  size_t part_copies = 0;        // copies replaced by the stored one
  size_t triangles_shared = 0;   // triangles no longer stored (over the copies in meshes of other geometries)
  size_t rejected = 0;           // meshes left as they were (deviation over what was left)
  double max_deviation = 0;      // metres, world: largest deviation a substitution added
};

// Runs the pass on the meshes components draw (meshes under components with levels of detail
// are left alone). component_deviation (indexed like model.components, may be empty: zeros)
// holds what earlier steps already used of the tolerance and gets the added deviation.
// Deterministic for any thread count.
PartSharingStats shareParts(Model& model, std::vector<double>& component_deviation, const PartSharingOptions& options = {});

}  // namespace mepack
