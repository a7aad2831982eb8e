// The measured quantization (pipeline/error_budget_quantization.h): a mesh's tolerance grows only
// as far as the decoded mesh, measured against its stage input, stays within what the budget
// leaves it; where nothing is left it stays as it was.
#include "pipeline/error_budget_quantization.h"

#include <cmath>

#include <gtest/gtest.h>

#include "compare/surface_distance.h"
#include "formats/mesh_stream_codec.h"
#include "primitive_fixtures.h"

using namespace mepack;

namespace {

// An axis-aligned box of the given size (metres), 8 vertices, 12 triangles.
Mesh box(float sx, float sy, float sz) {
  Primitive p;
  for (int i = 0; i < 8; ++i) p.positions.insert(p.positions.end(), {i & 1 ? sx : 0.f, i & 2 ? sy : 0.f, i & 4 ? sz : 0.f});
  p.indices = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  Mesh mesh;
  mesh.primitives.push_back(std::move(p));
  return mesh;
}

Mesh tube() {
  Mesh mesh;
  mesh.primitives.push_back(test::cappedTube(0.05f, 0.8f, 24));
  mesh.primitives.back().normals.clear();
  return mesh;
}

Model modelOf(std::vector<Mesh> meshes) {
  Model model;
  model.meshes = std::move(meshes);
  for (size_t m = 0; m < model.meshes.size(); ++m) {
    Component c;
    c.mesh = int32_t(m);
    model.components.push_back(c);
  }
  return model;
}

double hausdorff(const Mesh& a, const Mesh& b) {
  SurfaceDistanceOptions o;
  o.samples = 50000;
  o.include_vertices = true;
  SurfaceDistance d = surfaceDistance(soupFromMesh(a), soupFromMesh(b), o);
  return d.valid ? d.hausdorff : INFINITY;
}

// The mesh as the decoder gives it back at `tolerance` on each grid the encoder may choose.
std::vector<Mesh> decodedMeshes(const Mesh& mesh, double tolerance) {
  MeshStreamOptions o;
  o.position_tolerance = tolerance;
  std::vector<Mesh> out;
  for (Primitive& p : decodedOnEveryGrid(mesh.primitives[0], o)) {
    Mesh m;
    m.primitives.push_back(std::move(p));
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace

TEST(MeasuredQuantization, AxisAlignedBoxesAndTubesGrowAndStayWithinTheBudget) {
  const Model model = modelOf({box(0.31f, 0.17f, 0.093f), tube()});
  const ErrorBudgetSplit split = splitErrorBudget(ErrorBudgetOptions(), 0);
  const double base = 2e-4;
  std::vector<double> tolerance = {base, base};
  QuantizationMeasureOptions options;
  options.threads = 1;
  const QuantizationMeasureStats stats =
      widenQuantizationByMeasurement(model, model.meshes, split, {0.0, 0.0}, ErrorBudgetOptions(), options, tolerance);
  EXPECT_EQ(stats.meshes_measured, 2u);
  EXPECT_EQ(stats.meshes_widened, 2u);
  const double allowed = split.budget - split.weld - split.translation;
  for (size_t m = 0; m < 2; ++m) {
    SCOPED_TRACE(m);
    EXPECT_GT(tolerance[m], base);
    ASSERT_GE(stats.mesh_deviation[m], 0.0);
    EXPECT_LE(stats.mesh_deviation[m], options.margin * allowed);
    // Measured again, independently and more densely, on every grid the encoder may pick.
    for (const Mesh& decoded : decodedMeshes(model.meshes[m], tolerance[m])) EXPECT_LE(hausdorff(model.meshes[m], decoded), allowed);
  }
  // A box's corners are its bounds, which the grid holds exactly (its extent is a whole number of
  // steps): it moves nothing, where the Euclidean bound assumed the full diagonal.
  EXPECT_GT(tolerance[0], 1.4 * base);
  // The composition now uses the measured deviation in place of simplification + quantization.
  const ComponentBound b = componentBound(model, split, {0.0, 0.0}, {0.0, 0.0}, tolerance, &stats.mesh_deviation);
  EXPECT_EQ(b.over_budget, 0u);
  EXPECT_LE(b.largest, split.budget);
}

TEST(MeasuredQuantization, NothingLeftOfTheBudgetKeepsTheBoundBasedTolerance) {
  Mesh thin = tube();
  for (size_t i = 1; i < thin.primitives[0].positions.size(); i += 3) thin.primitives[0].positions[i] *= 0.5f;
  const Model model = modelOf({tube(), thin});
  const ErrorBudgetSplit split = splitErrorBudget(ErrorBudgetOptions(), 0);
  // Both components' instances already deviate by nearly the whole budget.
  const std::vector<double> instance = {split.budget - split.weld - split.translation - 1e-5,
                                        split.budget - split.weld - split.translation - 1e-5};
  const double base = 4e-4;
  std::vector<double> tolerance = {base, base};
  QuantizationMeasureOptions options;
  const QuantizationMeasureStats stats =
      widenQuantizationByMeasurement(model, model.meshes, split, instance, ErrorBudgetOptions(), options, tolerance);
  EXPECT_EQ(stats.meshes_widened, 0u);
  EXPECT_EQ(tolerance[0], base);
  EXPECT_EQ(tolerance[1], base);
  EXPECT_EQ(stats.mesh_deviation[0], -1.0);
}

TEST(MeasuredQuantization, MeshesSharingAPrimitiveAndFixedBitsAreLeftAlone) {
  Model model = modelOf({box(0.3f, 0.2f, 0.1f), box(0.3f, 0.2f, 0.1f), tube()});
  const ErrorBudgetSplit split = splitErrorBudget(ErrorBudgetOptions(), 0);
  std::vector<double> tolerance = {2e-4, 2e-4, 2e-4};
  QuantizationMeasureOptions options;
  QuantizationMeasureStats stats =
      widenQuantizationByMeasurement(model, model.meshes, split, {}, ErrorBudgetOptions(), options, tolerance);
  EXPECT_EQ(stats.meshes_shared, 2u);  // the writer stores the box once, at the smaller tolerance
  EXPECT_EQ(tolerance[0], 2e-4);
  EXPECT_EQ(tolerance[1], 2e-4);
  EXPECT_GT(tolerance[2], 2e-4);
  // Fixed position bits (-vp N) do not follow tolerances at all.
  tolerance = {2e-4, 2e-4, 2e-4};
  options.stream.position_bits = 12;
  stats = widenQuantizationByMeasurement(model, model.meshes, split, {}, ErrorBudgetOptions(), options, tolerance);
  EXPECT_EQ(stats.meshes_measured, 0u);
  EXPECT_EQ(tolerance[2], 2e-4);
}

TEST(MeasuredQuantization, IsMeasuredAgainstTheStageInputNotTheSimplifiedMesh) {
  // The simplified mesh (a bare box) deviates from the stage input (the box with a 0.96 mm bump on
  // a face) by more than the margin leaves of the budget, so the quantization gets nothing more.
  Mesh input = box(0.3f, 0.3f, 0.3f);
  Primitive& p = input.primitives[0];
  // A raised centre on the top face (z = 0.3): four triangles to a new apex.
  const uint32_t apex = uint32_t(p.vertexCount());
  p.positions.insert(p.positions.end(), {0.15f, 0.15f, 0.30096f});
  p.indices.erase(p.indices.begin() + 6, p.indices.begin() + 12);
  p.indices.insert(p.indices.end(), {4, 5, apex, 5, 7, apex, 7, 6, apex, 6, 4, apex});
  const Model model = modelOf({box(0.3f, 0.3f, 0.3f)});
  const ErrorBudgetSplit split = splitErrorBudget(ErrorBudgetOptions(), 0);
  std::vector<double> tolerance = {5e-5};
  QuantizationMeasureOptions options;
  const QuantizationMeasureStats stats =
      widenQuantizationByMeasurement(model, {input}, split, {}, ErrorBudgetOptions(), options, tolerance);
  EXPECT_EQ(stats.meshes_widened, 0u);
  EXPECT_EQ(tolerance[0], 5e-5);
  // Against itself it would have grown.
  tolerance = {5e-5};
  EXPECT_EQ(widenQuantizationByMeasurement(model, model.meshes, split, {}, ErrorBudgetOptions(), options, tolerance).meshes_widened, 1u);
}
