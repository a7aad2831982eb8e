// The edge-collapse machinery shared by the paper's simplifier and the classic QEM baseline:
// a position-level view of a mesh (associated vertices move together), the priority queue of
// candidate collapses, the validity checks every collapse must pass, and the collapse itself.
//
// What a policy (pipeline/simplify_paper.cpp, pipeline/simplify_classic.cpp) decides: the cost
// and target position of collapsing an edge, and whether it may happen at all. What the engine
// guarantees on top of any policy:
//  - topology: the link condition at position level (the two end positions share exactly the
//    neighbours of the triangles on the edge), so no fold, duplicate face or non-manifold edge
//    appears and no new boundary edge opens;
//  - no flipped triangles: a collapse that turns any surviving triangle's normal by more than
//    max_normal_change_degrees, or makes it degenerate, is rejected;
//  - bounded deviation (when max_error > 0): the new vertex, the centres and edge midpoints of its
//    new triangles stay within max_error of the original surface, and every original vertex,
//    edge midpoint and triangle centre stays within max_error of simplified triangles facing
//    the same way (within max_normal_change_degrees) (each such point is owned by a vertex and checked against that vertex's
//    triangles, so the bound holds after every collapse, not only locally);
//  - materials: triangles keep their primitive and vertices only merge within a triangle, so
//    nothing is merged across materials; attributes of merged vertices are interpolated.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "compare/surface_distance.h"
#include "pipeline/mesh_geometry.h"
#include "pipeline/model.h"
#include "pipeline/surface_division.h"

namespace mepack {

struct CollapseCandidate {
  uint32_t from = 0;   // position that disappears
  uint32_t to = 0;     // position that survives, moved to `position`
  Vec3 position{0, 0, 0};
  double delta = 0;    // the collapse error (the paper's Delta(v))
  double cost = 0;     // priority (the paper's C, Eq. 8)
  double error = 0;    // deviation from the original measured by the engine's guard (metres)
};

class CollapsePolicy;

struct CollapseSettings {
  size_t target_triangles = 0;            // stop at or below this many triangles
  double max_error = 0;                   // local units (metres); <= 0: unbounded
  double max_normal_change_degrees = 60;  // reject collapses that turn a triangle more than this
  // The guard's "facing the same way" for original points, degrees (<= 0: max_normal_change).
  double max_facing_change_degrees = 0;
  // Called whenever the triangle count falls below the next of `checkpoints` (descending);
  // returning false stops the simplification (the caller keeps its last good snapshot).
  std::vector<size_t> checkpoints;
  std::function<bool(size_t triangles)> on_checkpoint;
};

struct CollapseCounters {
  size_t collapses = 0;
  size_t rejected_topology = 0;
  size_t rejected_flip = 0;
  size_t rejected_error = 0;
  size_t rejected_policy = 0;  // e.g. surface budget spent (the paper's step g)
  bool stopped_by_checkpoint = false;
};

class CollapseMesh {
 public:
  CollapseMesh(const Mesh& mesh, SurfaceDivision division);

  const SurfaceDivision& division() const { return division_; }
  size_t aliveTriangles() const { return alive_triangles_; }
  const Vec3& position(uint32_t p) const { return position_[p]; }
  uint32_t positionCount() const { return uint32_t(position_.size()); }
  bool positionAlive(uint32_t p) const { return position_alive_[p] != 0; }
  uint32_t trianglePosition(uint32_t t, int corner) const { return vertex_position_[triangles_[t * 3 + corner]]; }
  bool triangleAlive(uint32_t t) const { return triangle_alive_[t] != 0; }
  uint32_t triangleSurface(uint32_t t) const { return division_.triangle_surface[t]; }
  // Alive triangles around position p (cleans dead entries as a side effect).
  const std::vector<uint32_t>& trianglesAround(uint32_t p);
  // Distinct neighbour positions of p over alive triangles, ascending.
  void neighbours(uint32_t p, std::vector<uint32_t>& out);
  // Alive triangles containing both positions.
  void edgeTriangles(uint32_t a, uint32_t b, std::vector<uint32_t>& out);

  // Runs the collapse loop with `policy` until the target, the policy, or the queue stops it.
  CollapseCounters simplify(CollapsePolicy& policy, const CollapseSettings& settings);

  // The current state as a mesh with the input's primitive layout (unused vertices dropped).
  Mesh extract(const Mesh& original) const;

 private:
  // `measure`: compute the largest deviation at the samples exactly (measured_error_) instead of
  // stopping at the first triangle within the bound.
  bool validate(const CollapseCandidate& c, CollapseCounters& counters, const CollapseSettings& settings, bool measure);
  void apply(const CollapseCandidate& c);

  SurfaceDivision division_;
  std::vector<Vec3> position_;
  std::vector<uint8_t> position_alive_;
  std::vector<uint32_t> vertex_position_;
  std::vector<uint32_t> triangles_;
  std::vector<uint8_t> triangle_alive_;
  std::vector<std::vector<uint32_t>> position_triangles_;
  std::vector<std::vector<uint32_t>> position_vertices_;
  std::vector<double> normals_, uvs_, colors_;  // per vertex (3, 2, 4), zero where absent
  size_t alive_triangles_ = 0;
  // Deviation guard state.
  std::unique_ptr<TriangleBvh> original_bvh_;
  struct OwnedPoint {
    Vec3 point;
    Vec3 normal;  // unit normal of the original triangle the point samples
    // A current triangle found within the bound of the point, with its stamp then and the
    // distance: while the triangle is unchanged (same stamp) the point needs no new search.
    uint32_t witness = UINT32_MAX;
    uint32_t witness_stamp = 0;
    double witness_distance = 0;
  };
  std::vector<uint32_t> triangle_stamp_;  // bumped whenever a triangle's corners move
  uint32_t hints_[4] = {0, 0, 0, 0};      // original triangles that recently contained samples
  std::vector<std::vector<OwnedPoint>> owned_points_;
  // Points of neighbours that validate() found near the survivor's new triangles rather than
  // their owner's: (owner, point index), handed to the survivor when the collapse happens.
  struct PendingMove {
    uint32_t owner, index, to;
  };
  std::vector<PendingMove> pending_moves_;
  // The largest deviation validate() measured at its samples for the last candidate (metres).
  double measured_error_ = 0;
  // Scratch.
  std::vector<uint32_t> scratch_a_, scratch_b_, scratch_c_, ring_, wide_, own_fan_;
  struct FanTriangle {
    uint32_t t;
    Vec3 q0, q1, q2;
    Vec3 normal;  // unit
  };
  std::vector<FanTriangle> fan_geo_, wide_geo_, own_geo_;
};

class CollapsePolicy {
 public:
  virtual ~CollapsePolicy() = default;
  virtual void initialize(CollapseMesh& mesh) = 0;
  // Best collapse of edge {a, b}; false when the edge must not collapse.
  virtual bool evaluate(CollapseMesh& mesh, uint32_t a, uint32_t b, CollapseCandidate& out) = 0;
  // Last say just before a valid collapse happens (the paper's step g); false skips it.
  virtual bool admit(CollapseMesh& mesh, const CollapseCandidate& c) = 0;
  // After the collapse: update policy state.
  virtual void committed(CollapseMesh& mesh, const CollapseCandidate& c, const std::vector<uint32_t>& edge_surfaces) = 0;
  // True when the candidates of the survivor's neighbours change too (quadrics recomputed
  // from the current triangles), so their edges must be re-evaluated.
  virtual bool refreshNeighbourhood() const = 0;
  // True when nothing more may collapse (e.g. every surface's budget spent).
  virtual bool exhausted() const { return false; }
  // When true (and the engine has an error bound), the engine measures every candidate's
  // deviation from the original surface before collapsing it and re-keys it with
  // measuredCost(): an entry is collapsed only when its key is its measured cost (lazy
  // updates). evaluate()'s cost must then be an estimate of the measured cost (a lower bound,
  // ideally), in the same units.
  virtual bool measuresError() const { return false; }
  virtual double measuredCost(const CollapseCandidate& c) const { return c.cost; }
  // Every candidate collapse of edge {a, b} the engine should measure when it pops the edge
  // (evaluate()'s is one of them); empty: only evaluate()'s.
  virtual void alternatives(CollapseMesh&, uint32_t, uint32_t, std::vector<CollapseCandidate>& out) { out.clear(); }
  // Other collapses of edge {a, b} to try, in order, when `chosen` (evaluate()'s) fails the
  // engine's checks; empty: none (the edge waits until its neighbourhood changes).
  virtual void fallbacks(CollapseMesh&, uint32_t, uint32_t, const CollapseCandidate&, std::vector<CollapseCandidate>& out) { out.clear(); }
};

}  // namespace mepack
