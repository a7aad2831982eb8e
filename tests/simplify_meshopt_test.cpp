// The meshopt candidate of the simplification stage (pipeline/simplify_meshopt.h) and the
// error budget's choice of simplification level by estimated bytes (pipeline/error_budget_levels.h).
#include "pipeline/simplify_meshopt.h"

#include <algorithm>
#include <array>
#include <set>

#include <gtest/gtest.h>

#include "assets/generator/shapes.h"
#include "compare/surface_distance.h"
#include "pipeline/error_budget.h"
#include "pipeline/error_budget_levels.h"
#include "pipeline/simplify.h"

namespace mepack {
namespace {

Mesh meshOf(Primitive p) {
  Mesh m;
  m.primitives.push_back(std::move(p));
  return m;
}

// A finely tessellated pipe elbow (about 0.1 m radius): curved, so the error bound, not flat
// regions, decides how far it simplifies.
Mesh elbow(int around = 48, int bend = 24) {
  ShapeOptions so;
  so.segments_around = around;
  so.segments_bend = bend;
  return meshOf(makeElbow({0.1, 0.15, 90, 0}, so));
}

std::set<std::array<float, 3>> positionsOf(const Mesh& m) {
  std::set<std::array<float, 3>> s;
  for (const Primitive& p : m.primitives)
    for (size_t v = 0; v < p.vertexCount(); ++v) s.insert({p.positions[v * 3], p.positions[v * 3 + 1], p.positions[v * 3 + 2]});
  return s;
}

double independentHausdorff(const Mesh& a, const Mesh& b) {
  SurfaceDistanceOptions o;
  o.samples = 60000;  // more and other samples than the candidate's own check
  return surfaceDistance(soupFromMesh(a), soupFromMesh(b), o).hausdorff;
}

TEST(MeshoptCandidate, SimplifiesAFineElbowWithinTheBoundKeepingInputVertices) {
  const Mesh in = elbow();
  const double tolerance = 1e-3;
  MeshoptCandidate c = meshoptCandidate(in, in, tolerance);
  ASSERT_TRUE(c.valid);
  EXPECT_LT(c.mesh.triangleCount(), in.triangleCount() * 7 / 10);
  EXPECT_LE(c.deviation, tolerance * 0.9);
  EXPECT_LE(independentHausdorff(in, c.mesh), tolerance);
  // meshopt_simplify only drops vertices: every kept position is an input position.
  const auto original = positionsOf(in);
  for (const auto& q : positionsOf(c.mesh)) EXPECT_TRUE(original.count(q)) << q[0] << " " << q[1] << " " << q[2];
}

TEST(MeshoptCandidate, TighterBoundKeepsMoreTrianglesAndStaysWithinIt) {
  const Mesh in = elbow();
  MeshoptCandidate loose = meshoptCandidate(in, in, 2e-3);
  MeshoptCandidate tight = meshoptCandidate(in, in, 2e-4);
  ASSERT_TRUE(loose.valid);
  if (tight.valid) {
    EXPECT_GT(tight.mesh.triangleCount(), loose.mesh.triangleCount());
    EXPECT_LE(tight.deviation, 2e-4 * 0.9);
  }
}

TEST(MeshoptCandidate, IsMeasuredAgainstTheReferenceNotItsStartingPoint) {
  // Starting from an already coarse version, the candidate's deviation is the one from the
  // original input: it can only be within the bound if the start left room.
  const Mesh in = elbow();
  MeshoptCandidate first = meshoptCandidate(in, in, 1e-3);
  ASSERT_TRUE(first.valid);
  MeshoptCandidate again = meshoptCandidate(first.mesh, in, 1e-3);
  if (again.valid) {
    EXPECT_LE(again.deviation, 0.9e-3);
    EXPECT_LE(independentHausdorff(in, again.mesh), 1e-3);
  }
}

TEST(MeshoptCandidate, SeveralPrimitivesKeepTheirCommonBorder) {
  // An elbow cut into two materials along its triangles: the border between them must not open.
  const Mesh whole = elbow();
  const Primitive& p = whole.primitives[0];
  Mesh two;
  two.primitives.resize(2);
  for (int k = 0; k < 2; ++k) {
    two.primitives[k].positions = p.positions;
    two.primitives[k].material = k;
  }
  const size_t half = p.triangleCount() / 2;
  for (size_t t = 0; t < p.triangleCount(); ++t)
    for (int c = 0; c < 3; ++c) two.primitives[t < half ? 0 : 1].indices.push_back(p.indices[t * 3 + c]);
  const EdgeCounts before = countEdges(two);
  MeshoptCandidate c = meshoptCandidate(two, two, 1e-3);
  ASSERT_TRUE(c.valid);
  EXPECT_LT(c.mesh.triangleCount(), two.triangleCount());
  const EdgeCounts after = countEdges(c.mesh);
  EXPECT_LE(after.boundary_edges, before.boundary_edges);
  EXPECT_LE(after.non_manifold_edges, before.non_manifold_edges);
  EXPECT_EQ(c.mesh.primitives[1].material, 1);
}

TEST(Simplify, MeshoptCandidateNeverKeepsMoreTrianglesAndStaysWithinTheBound) {
  const Mesh in = elbow();
  SimplifyOptions with, without;
  without.meshopt_candidate = false;
  for (double tol : {5e-4, 1e-3, 2e-3}) {
    MeshSimplifyResult a = simplifyMesh(in, with, tol);
    MeshSimplifyResult b = simplifyMesh(in, without, tol);
    EXPECT_LE(a.mesh.triangleCount(), b.mesh.triangleCount()) << "tol " << tol;
    EXPECT_LE(independentHausdorff(in, a.mesh), tol) << "tol " << tol;
    EXPECT_FALSE(b.meshopt);
  }
}

TEST(Simplify, PaperAsWrittenAndClassicBaselineDoNotTakeTheMeshoptCandidate) {
  const Mesh in = elbow();
  SimplifyOptions written;
  written.improved = false;
  EXPECT_FALSE(simplifyMesh(in, written, 1e-3).meshopt);
  SimplifyOptions classic;
  classic.algorithm = SimplifyAlgorithm::Classic;
  EXPECT_FALSE(simplifyMesh(in, classic, 1e-3).meshopt);
}

TEST(ErrorBudgetLevels, EstimatedBytesGrowWithTrianglesAndWithPrecision) {
  Model model;
  model.meshes = {elbow(24, 12)};
  const Mesh coarse = elbow(16, 8), fine = elbow(48, 24);
  EXPECT_LT(estimatedGeometryBytes(coarse, 1e-4, model, 0, nullptr), estimatedGeometryBytes(fine, 1e-4, model, 0, nullptr));
  EXPECT_LT(estimatedGeometryBytes(fine, 1e-3, model, 0, nullptr), estimatedGeometryBytes(fine, 1e-5, model, 0, nullptr));
  NormalOptions normals;
  EXPECT_GT(estimatedGeometryBytes(fine, 1e-4, model, 0, &normals), 0u);
}

// One elbow drawn by one component, simplified by the stage with a 0.8 mm share, then checked.
struct LevelCase {
  Model model;
  std::vector<Mesh> before;
  SimplifyOptions simplify;
  ErrorBudgetSplit split;
  ErrorBudgetOptions options;
};

LevelCase levelCase(int around, int bend) {
  LevelCase c;
  c.model.meshes = {elbow(around, bend)};
  c.model.components.resize(1);
  c.model.components[0].mesh = 0;
  c.model.components[0].ifc_class = "IfcPipeFitting";
  c.before = c.model.meshes;
  c.split = splitErrorBudget(c.options, 1e-5);
  c.simplify.mesh_max_error = {c.split.simplify_max};
  c.simplify.threads = 1;
  simplifyModel(c.model, c.simplify);
  return c;
}

TEST(ErrorBudgetLevels, ChosenLevelIsWithinTheShareAndNeverEstimatedLargerThanTheStagesResult) {
  for (auto [around, bend] : {std::pair<int, int>{48, 24}, {16, 8}}) {
    LevelCase c = levelCase(around, bend);
    const Mesh stage = c.model.meshes[0];
    NormalOptions normals;
    SimplifyBudgetCheck check = enforceSimplificationBudget(c.model, c.before, {c.split.simplify_max}, {1.0}, c.simplify,
                                                            c.options, &c.split, &normals);
    ASSERT_EQ(check.meshes_measured, 1u);
    const double kept = check.mesh_deviation[0];
    EXPECT_LE(kept, c.split.simplify_max);
    EXPECT_LE(independentHausdorff(c.before[0], c.model.meshes[0]), c.split.simplify_max * 1.02);
    // The comparison the choice made, redone: the kept level is estimated no larger.
    auto bytes = [&](const Mesh& m, double d) {
      return estimatedGeometryBytes(m, std::max(c.split.quantization, c.split.simplify_max + c.split.quantization - d), c.model, 0,
                                    &normals);
    };
    const double stage_deviation = independentHausdorff(c.before[0], stage);
    if (check.meshes_relevelled == 0) {
      EXPECT_EQ(c.model.meshes[0].primitives[0].indices, stage.primitives[0].indices);
    } else {
      EXPECT_GT(check.estimated_bytes_saved, 0u);
      EXPECT_LE(bytes(c.model.meshes[0], kept), bytes(stage, std::min(stage_deviation, c.split.simplify_max)) + 8)
          << around << "x" << bend;
    }
  }
}

TEST(ErrorBudgetLevels, TurnedOffOrWithoutTheSplitTheStagesResultIsKept) {
  for (int variant = 0; variant < 2; ++variant) {
    LevelCase c = levelCase(48, 24);
    const Mesh stage = c.model.meshes[0];
    c.options.choose_by_bytes = variant == 0;
    SimplifyBudgetCheck check = enforceSimplificationBudget(c.model, c.before, {c.split.simplify_max}, {1.0}, c.simplify,
                                                            c.options, variant == 0 ? nullptr : &c.split);
    EXPECT_EQ(check.meshes_relevelled, 0u);
    EXPECT_EQ(c.model.meshes[0].primitives[0].indices, stage.primitives[0].indices);
  }
}

TEST(ErrorBudgetLevels, ChoiceDoesNotDependOnTheThreadCount) {
  std::vector<Mesh> results;
  for (int threads : {1, 2}) {
    Model model;
    for (int k = 0; k < 4; ++k) {
      model.meshes.push_back(elbow(12 + 8 * k, 6 + 4 * k));
      Component comp;
      comp.mesh = k;
      model.components.push_back(comp);
    }
    const std::vector<Mesh> before = model.meshes;
    ErrorBudgetOptions options;
    ErrorBudgetSplit split = splitErrorBudget(options, 1e-5);
    SimplifyOptions simplify;
    simplify.mesh_max_error.assign(4, split.simplify_max);
    simplify.threads = threads;
    simplifyModel(model, simplify);
    NormalOptions normals;
    normals.threads = threads;
    enforceSimplificationBudget(model, before, simplify.mesh_max_error, std::vector<double>(4, 1.0), simplify, options, &split,
                                &normals);
    for (const Mesh& m : model.meshes) results.push_back(m);
  }
  for (size_t m = 0; m < 4; ++m) {
    EXPECT_EQ(results[m].primitives[0].positions, results[m + 4].primitives[0].positions);
    EXPECT_EQ(results[m].primitives[0].indices, results[m + 4].primitives[0].indices);
  }
}

}  // namespace
}  // namespace mepack
