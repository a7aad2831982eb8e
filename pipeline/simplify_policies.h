// The two collapse policies behind pipeline/simplify.h (internal to the simplification stage).
#pragma once

#include <memory>

#include "pipeline/edge_collapse.h"

namespace mepack {

struct PaperPolicyOptions {
  double feature_angle_degrees = 30.0;
  double tolerance = 0.0;     // metres, for the per-surface budgets (step g); <= 0: unlimited
  double budget_scale = 1.0;
  // Beyond the paper: order collapses by their measured deviation from the original surface
  // (metres, the engine's guard samples) instead of the volume error; the volume quadric still
  // places the vertex (Eq. 7) and charges the budgets. Eq. 8/9 then run in metres.
  bool measured_order = false;
  // Eq. 8's history terms h(v1) + h(v2) in the cost (false: the cost is Delta alone).
  bool history_in_cost = true;
  // Beyond the paper: an irreducible position (poignant-angular, boundary corner; not complex)
  // may collapse onto a neighbour along one of its feature or boundary edges, which keeps its
  // place; the survivor becomes the corner.
  bool feature_slides = false;
  // Beyond the paper: a collapse involving a lagging-reducible end places the survivor at one
  // end of the edge (either direction), not at the best point in between.
  // When both ends fail the engine's checks, the paper's point on the segment is the last resort.
  bool endpoint_lines = false;
};

struct PaperPolicyReport {
  size_t surfaces = 0, surfaces_exhausted = 0;
  size_t reducible = 0, lagging = 0, irreducible = 0;
};

// The paper's improved QEM (section 4.2): classification, volume quadrics recomputed from the
// current triangles (Eq. 4), rules a)-c) with weights k (Eq. 5, 6), Eq. 7 placement, history
// (Eq. 8, 9), per-surface budgets (step g). `report` is filled in as the policy runs.
std::unique_ptr<CollapsePolicy> makePaperPolicy(const PaperPolicyOptions& options, PaperPolicyReport* report);

// Garland-Heckbert 1997: accumulated area-weighted plane quadrics, boundary penalty planes,
// optimal placement; no surfaces, no classes, no history.
std::unique_ptr<CollapsePolicy> makeClassicPolicy();

}  // namespace mepack
