// The error budget (pipeline/error_budget.h): the split has known answers, each mesh gets what
// its instances left, an overdrawn simplification is caught, and the whole default pipeline
// keeps every component of a generated model within the budget after encoding and decoding.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "assets/generator/mep_generator.h"
#include "compare/surface_distance.h"
#include "formats/model_io.h"
#include "pipeline/error_budget.h"
#include "pipeline/pipeline.h"
#include "tests/test_support.h"

using namespace mepack;

namespace {

// A flat n x n grid of unit cells (size metres) in the xy plane, with the centre vertex lifted
// by `bump` metres.
Mesh bumpedGrid(int n, double size, double bump) {
  Primitive p;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const bool centre = i == n / 2 && j == n / 2;
      p.positions.insert(p.positions.end(), {float(i * size / n), float(j * size / n), float(centre ? bump : 0.0)});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
  Mesh mesh;
  mesh.name = "grid";
  mesh.primitives.push_back(std::move(p));
  return mesh;
}

// The same square as two triangles (what an unbounded simplification makes of the grid).
Mesh flatSquare(double size) {
  Primitive p;
  p.positions = {0, 0, 0, float(size), 0, 0, 0, float(size), 0, float(size), float(size), 0};
  p.indices = {0, 1, 3, 0, 3, 2};
  Mesh mesh;
  mesh.name = "grid";
  mesh.primitives.push_back(std::move(p));
  return mesh;
}

double deviation(const Mesh& a, const Transform& ta, const Mesh& b, const Transform& tb) {
  SurfaceDistanceOptions o;
  o.samples = 4000;
  SurfaceDistance d = surfaceDistance(soupFromMesh(a, ta), soupFromMesh(b, tb), o);
  return d.valid ? d.hausdorff : std::numeric_limits<double>::infinity();
}

// The generator's tiny preset with many near copies (0.1-0.5 mm noise, other tessellations), so
// that instancing and simplification both move surfaces.
Model noisyTinyModel() {
  GeneratorOptions g;
  g.preset = GeneratorPreset::Tiny;
  g.perturbed_fraction = 0.5;
  g.retessellated_fraction = 0.2;
  return generateMepModel(g);
}

}  // namespace

TEST(ErrorBudget, SplitOfOneMillimetreAddsUpToTheBudget) {
  ErrorBudgetOptions o;  // 1 mm
  o.quantization_share = 0.1;
  o.simplify_floor_share = 0.2;
  ErrorBudgetSplit s = splitErrorBudget(o, 1e-5);
  ASSERT_TRUE(s.enabled);
  EXPECT_DOUBLE_EQ(s.budget, 1e-3);
  EXPECT_NEAR(s.weld, 1e-5 * std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(s.quantization, 1e-4, 1e-15);
  EXPECT_NEAR(s.translation, 1e-3 * o.translation_share, 1e-15);
  EXPECT_NEAR(s.simplify_max, 1e-3 - 1e-4 - 1e-5 * std::sqrt(3.0) - s.translation, 1e-15);
  EXPECT_NEAR(s.instance_tolerance, s.simplify_max - 2e-4, 1e-15);
  EXPECT_NEAR(s.simplify_floor, 2e-4, 1e-15);
  // The worst case of the triangle inequality spends exactly the budget.
  EXPECT_NEAR(s.weld + s.translation + s.instance_tolerance + s.simplify_floor + s.quantization, s.budget, 1e-15);
  EXPECT_NEAR(s.weld + s.translation + s.simplify_max + s.quantization, s.budget, 1e-15);
}

TEST(ErrorBudget, ExplicitStageBoundsTakeTheirPartAndTheOthersShareTheRest) {
  ErrorBudgetOptions o;
  o.max_error = 2e-3;
  o.quantization = 5e-4;         // --vp-tolerance
  o.instance_tolerance = 1e-3;   // --instance-tolerance
  ErrorBudgetSplit s = splitErrorBudget(o, 0);
  EXPECT_DOUBLE_EQ(s.weld, 0);
  EXPECT_DOUBLE_EQ(s.quantization, 5e-4);
  EXPECT_DOUBLE_EQ(s.instance_tolerance, 1e-3);
  EXPECT_NEAR(s.simplify_max, 1.5e-3 - s.translation, 1e-15);  // translation: its share of 2 mm
  EXPECT_NEAR(s.simplify_floor, 5e-4 - s.translation, 1e-15);
  o.simplify_cap = 2e-4;  // --simplify-error: an upper limit on every mesh's share
  EXPECT_NEAR(simplificationShare(s, o, 0.0), 2e-4, 1e-15);
}

TEST(ErrorBudget, BudgetSmallerThanItsPartsNeverGoesNegative) {
  ErrorBudgetOptions o;
  o.max_error = 1e-4;
  o.quantization = 5e-4;  // more than the whole budget
  ErrorBudgetSplit s = splitErrorBudget(o, 1e-5);
  EXPECT_GE(s.quantization, 0);
  EXPECT_LE(s.weld + s.quantization, s.budget + 1e-15);
  EXPECT_DOUBLE_EQ(s.simplify_max, 0);
  EXPECT_GE(s.instance_tolerance, 0);
  EXPECT_DOUBLE_EQ(simplificationShare(s, o, 0.0), 0);
}

TEST(ErrorBudget, ZeroBudgetTurnsItOffAndStagesKeepTheirOwnBounds) {
  ErrorBudgetOptions o;
  o.max_error = 0;
  EXPECT_FALSE(splitErrorBudget(o, 1e-5).enabled);
  Model model = noisyTinyModel();
  PipelineOptions options;
  options.budget.max_error = 0;
  options.instance.tolerance = 0.0042;
  options.threads = 2;
  PipelineReport report = runPipeline(model, options);
  EXPECT_EQ(report.encoder_position_tolerance, 0);
  EXPECT_FALSE(report.json["error_budget"]["enabled"].get<bool>());
  for (const auto& stage : report.json["stages"])
    if (stage["name"] == "instance") {
      EXPECT_DOUBLE_EQ(stage["stats"]["tolerance_m"].get<double>(), 0.0042);
    }
}

TEST(ErrorBudget, EachMeshGetsWhatItsWorstInstancedComponentLeft) {
  Model model;
  model.meshes.resize(3);
  model.components.resize(4);
  model.components[0].mesh = 0;
  model.components[1].mesh = 0;
  model.components[2].mesh = 1;
  model.components[3].mesh = -1;
  const std::vector<double> component_deviation = {1e-4, 6e-4, 0.0, 9e-4};
  const std::vector<double> mesh_deviation = meshInstanceDeviation(model, component_deviation);
  ASSERT_EQ(mesh_deviation.size(), 3u);
  EXPECT_DOUBLE_EQ(mesh_deviation[0], 6e-4);  // the worse of its two components
  EXPECT_DOUBLE_EQ(mesh_deviation[1], 0.0);   // mapped exactly: keeps the whole share
  EXPECT_DOUBLE_EQ(mesh_deviation[2], 0.0);   // drawn by nobody
  ErrorBudgetOptions o;
  ErrorBudgetSplit s = splitErrorBudget(o, 0);
  EXPECT_NEAR(simplificationShare(s, o, mesh_deviation[0]), s.simplify_max - 6e-4, 1e-15);
  EXPECT_NEAR(simplificationShare(s, o, mesh_deviation[1]), s.simplify_max, 1e-15);
  // A component mapped at the instancing tolerance still leaves the floor.
  EXPECT_NEAR(simplificationShare(s, o, s.instance_tolerance), s.simplify_floor, 1e-15);
}

TEST(ErrorBudget, SimplificationOverItsShareIsRedoneOrReverted) {
  // The grid's bump is 2 mm high; "simplified" to a flat square it deviates 2 mm. With a 1 mm
  // share the check must not keep the flat square: it re-simplifies within 1 mm or reverts.
  const Mesh grid = bumpedGrid(8, 1.0, 0.002);
  Model model;
  model.meshes = {flatSquare(1.0)};
  model.components.resize(1);
  model.components[0].mesh = 0;
  ASSERT_NEAR(deviation(grid, kIdentityTransform, model.meshes[0], kIdentityTransform), 0.002, 1e-4);
  SimplifyOptions simplify;
  simplify.min_triangles = 0;
  ErrorBudgetOptions o;
  SimplifyBudgetCheck check = enforceSimplificationBudget(model, {grid}, {0.001}, {1.0}, simplify, o);
  EXPECT_EQ(check.meshes_measured, 1u);
  EXPECT_EQ(check.meshes_resimplified + check.meshes_reverted, 1u);
  EXPECT_GT(model.meshes[0].triangleCount(), 2u);
  EXPECT_LE(deviation(grid, kIdentityTransform, model.meshes[0], kIdentityTransform), 0.001);
  EXPECT_LE(check.largest_deviation, 0.001);
  // Within its share, the same simplification is kept.
  model.meshes = {flatSquare(1.0)};
  check = enforceSimplificationBudget(model, {grid}, {0.003}, {1.0}, simplify, o);
  EXPECT_EQ(check.meshes_resimplified + check.meshes_reverted, 0u);
  EXPECT_EQ(model.meshes[0].triangleCount(), 2u);
  EXPECT_NEAR(check.largest_deviation, 0.002, 1e-4);
}

TEST(ErrorBudget, WorldStretchOfAComponentShrinksItsMeshShare) {
  // A component scaled 2x: a deviation of d in mesh units is 2d in the world.
  const Mesh grid = bumpedGrid(8, 1.0, 0.002);
  Model model;
  model.meshes = {flatSquare(1.0)};
  model.components.resize(1);
  model.components[0].mesh = 0;
  model.components[0].transform = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  const std::vector<double> scale = meshWorldScale(model);
  ASSERT_EQ(scale.size(), 1u);
  EXPECT_NEAR(scale[0], 2.0, 1e-12);
  SimplifyOptions simplify;
  simplify.min_triangles = 0;
  SimplifyBudgetCheck check = enforceSimplificationBudget(model, {grid}, {0.003}, scale, simplify, {});
  EXPECT_EQ(check.meshes_resimplified + check.meshes_reverted, 1u);  // 2 mm x 2 = 4 mm > 3 mm
  EXPECT_LE(check.largest_deviation, 0.003);
  ErrorBudgetSplit split = splitErrorBudget({}, 0);
  EXPECT_NEAR(encoderPositionTolerance(model, split), split.quantization / 2, 1e-15);
}

// Runs the pipeline on a copy of `original`, encodes it with MEPACK_* at the budget's position
// tolerance (or `fallback_tolerance` without a budget), decodes it and returns the largest
// deviation of any component from its original (metres, world). *report gets the pipeline's.
double largestDecodedDeviation(const Model& original, const PipelineOptions& options, double fallback_tolerance,
                               PipelineReport* report) {
  Model model = original;
  *report = runPipeline(model, options);
  test::TempDir dir;
  WriteOptions write;
  write.encode.codec = OutputCodec::Mepack;
  write.encode.mepack.mesh.position_tolerance =
      report->encoder_position_tolerance > 0 ? report->encoder_position_tolerance : fallback_tolerance;
  write.encode.mepack.mesh_position_tolerance = report->gltf_mesh_position_tolerance;  // as mepack optimize
  const std::string path = dir.file("out.glb");
  EXPECT_TRUE(writeEncodedModel(model, path, write).ok());
  Result<Model> decoded = readModel(path);
  EXPECT_TRUE(decoded.ok()) << decoded.error();
  if (!decoded.ok() || decoded.value().components.size() != original.components.size()) return INFINITY;
  double largest = 0;
  for (size_t i = 0; i < original.components.size(); ++i) {
    const Component& a = original.components[i];
    const Component& c = decoded.value().components[i];
    EXPECT_EQ(a.name, c.name);
    if (a.mesh < 0) continue;
    if (c.mesh < 0) return INFINITY;
    largest = std::max(largest, deviation(original.meshes[size_t(a.mesh)], a.transform,
                                          decoded.value().meshes[size_t(c.mesh)], c.transform));
  }
  return largest;
}

TEST(ErrorBudget, DefaultPipelineKeepsEveryGeneratedComponentWithinTheBudgetAfterDecoding) {
  const Model original = noisyTinyModel();
  ASSERT_GT(original.components.size(), 10u);
  for (double budget : {1e-3, 5e-4}) {
    SCOPED_TRACE(budget);
    PipelineOptions options;
    options.budget.max_error = budget;
    options.threads = 2;
    PipelineReport report;
    const double largest = largestDecodedDeviation(original, options, 0, &report);
    const auto& b = report.json["error_budget"];
    ASSERT_TRUE(b["enabled"].get<bool>());
    EXPECT_EQ(b["achieved_m"]["components_over_budget"].get<size_t>(), 0u);
    const double bound = b["achieved_m"]["largest_component_bound"].get<double>();
    EXPECT_LE(bound, budget * (1 + 1e-9));
    EXPECT_LE(largest, budget);
    // The measured worst component stays under the bound the report promises (the bound has
    // the full quantization tolerance, the measurement the actual rounding).
    EXPECT_LE(largest, bound + 1e-6);
    // The stages did move surfaces: the worst component is more than half the budget off.
    EXPECT_GT(largest, 0.5 * budget);
  }
}

TEST(ErrorBudget, WithoutTheBudgetTheSameModelGoesBeyondOneMillimetre) {
  // The control of the test above: each stage at its own bound (instancing 1 mm,
  // simplification 1 mm, quantization 0.5 mm) adds up past 1 mm on this model.
  PipelineOptions options;
  options.budget.max_error = 0;
  options.threads = 2;
  PipelineReport report;
  EXPECT_GT(largestDecodedDeviation(noisyTinyModel(), options, 5e-4, &report), 1e-3);
}

TEST(ErrorBudget, ResultDoesNotDependOnTheThreadCount) {
  const Model original = noisyTinyModel();
  Model one = original, two = original;
  PipelineOptions options;
  options.threads = 1;
  PipelineReport a = runPipeline(one, options);
  options.threads = 2;
  PipelineReport b = runPipeline(two, options);
  EXPECT_EQ(a.json["error_budget"], b.json["error_budget"]);
  ASSERT_EQ(one.meshes.size(), two.meshes.size());
  for (size_t m = 0; m < one.meshes.size(); ++m)
    for (size_t p = 0; p < one.meshes[m].primitives.size(); ++p) {
      EXPECT_EQ(one.meshes[m].primitives[p].positions, two.meshes[m].primitives[p].positions);
      EXPECT_EQ(one.meshes[m].primitives[p].indices, two.meshes[m].primitives[p].indices);
    }
}

TEST(ErrorBudget, CliMaxErrorAndExplicitStageBoundsReachTheReport) {
  test::TempDir dir;
  const std::string in = dir.file("tiny.glb");
  ASSERT_EQ(test::runCommand(test::shellQuote(test::cliPath()) + " generate tiny -o " + test::shellQuote(in)), 0);
  auto run = [&](const std::string& flags) {
    const std::string report = dir.file("r.json");
    std::remove(report.c_str());
    int code = test::runCommand(test::shellQuote(test::cliPath()) + " optimize -i " + test::shellQuote(in) + " -o " +
                                test::shellQuote(dir.file("o.glb")) + " -r " + test::shellQuote(report) + " " + flags);
    EXPECT_EQ(code, 0) << flags;
    std::ifstream f(report);
    return nlohmann::json::parse(f, nullptr, false);
  };
  nlohmann::json r = run("--max-error 0.002");
  ASSERT_TRUE(r.is_object());
  EXPECT_DOUBLE_EQ(r["error_budget"]["max_error_m"].get<double>(), 0.002);
  EXPECT_NEAR(r["error_budget"]["split_m"]["quantization"].get<double>(), 0.002 * ErrorBudgetOptions().quantization_share, 1e-12);
  EXPECT_LE(r["error_budget"]["achieved_m"]["largest_component_bound"].get<double>(), 0.002);
  r = run("--vp-tolerance 0.0003 --instance-tolerance 0.0004");
  EXPECT_DOUBLE_EQ(r["error_budget"]["split_m"]["quantization"].get<double>(), 0.0003);
  EXPECT_DOUBLE_EQ(r["error_budget"]["split_m"]["instance_tolerance"].get<double>(), 0.0004);
  r = run("--max-error 0 --instance-tolerance 0.0004");
  EXPECT_FALSE(r["error_budget"]["enabled"].get<bool>());
  for (const auto& stage : r["stages"])
    if (stage["name"] == "instance") {
      EXPECT_DOUBLE_EQ(stage["stats"]["tolerance_m"].get<double>(), 0.0004);
    }
}

TEST(ErrorBudget, CliTurnsTheMeshoptCandidateAndTheLevelChoiceOff) {
  test::TempDir dir;
  const std::string in = dir.file("tiny.glb");
  ASSERT_EQ(test::runCommand(test::shellQuote(test::cliPath()) + " generate tiny -o " + test::shellQuote(in)), 0);
  auto simplifyStats = [&](const std::string& flags) {
    const std::string report = dir.file("r.json");
    std::remove(report.c_str());
    EXPECT_EQ(test::runCommand(test::shellQuote(test::cliPath()) + " optimize -i " + test::shellQuote(in) + " -o " +
                               test::shellQuote(dir.file("o.glb")) + " -r " + test::shellQuote(report) + " " + flags),
              0)
        << flags;
    std::ifstream f(report);
    nlohmann::json r = nlohmann::json::parse(f, nullptr, false);
    EXPECT_EQ(r["error_budget"]["achieved_m"]["components_over_budget"], 0) << flags;
    for (const auto& stage : r["stages"])
      if (stage["name"] == "simplify") return stage["stats"];
    return nlohmann::json();
  };
  nlohmann::json on = simplifyStats("");
  ASSERT_TRUE(on.contains("meshes_meshopt"));
  ASSERT_TRUE(on["budget"].contains("meshes_relevelled"));
  nlohmann::json off = simplifyStats("--no-simplify-meshopt --no-budget-levels");
  EXPECT_EQ(off["meshes_meshopt"], 0);
  EXPECT_EQ(off["budget"]["meshes_relevelled"], 0);
  EXPECT_EQ(off["budget"]["estimated_bytes_saved"], 0);
}

TEST(ErrorBudget, MeshesOfEqualGeometryGetTheSmallestShareAmongThem) {
  // The instance stage's material variants carry the representative's geometry with other
  // materials; they must simplify alike so the writer can still store the geometry once.
  Model model;
  model.meshes = {flatSquare(1.0), flatSquare(1.0), flatSquare(2.0)};
  model.meshes[1].primitives[0].material = 3;
  std::vector<double> share = {8e-4, 3e-4, 9e-4};
  equalizeSharesOfEqualGeometry(model, share);
  EXPECT_DOUBLE_EQ(share[0], 3e-4);
  EXPECT_DOUBLE_EQ(share[1], 3e-4);
  EXPECT_DOUBLE_EQ(share[2], 9e-4);  // another geometry keeps its own
}

TEST(ErrorBudget, QuantizationOfEachMeshGetsWhatTheOtherStagesLeftForItsComponents) {
  Model model;
  model.meshes = {flatSquare(1.0), flatSquare(2.0), flatSquare(3.0)};
  model.components.resize(2);
  model.components[0].mesh = 0;  // instanced 0.3 mm off
  model.components[1].mesh = 0;  // exact, but scaled 2x
  model.components[1].transform = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  ErrorBudgetOptions o;
  o.translation_share = 0;  // the arithmetic below; with the share: the end of the test
  ErrorBudgetSplit split = splitErrorBudget(o, 0);  // 1 mm, no weld
  const double floor = 1e-4;
  std::vector<double> t = meshQuantizationTolerance(model, split, {3e-4, 0.0}, {2e-4, 0.0, 0.0}, floor);
  ASSERT_EQ(t.size(), 3u);
  // Component 0: 1 - 0.3 - 0.2 = 0.5 mm; component 1: (1 - 0.2 x 2) / 2 = 0.3 mm in mesh units.
  EXPECT_NEAR(t[0], 3e-4, 1e-12);
  EXPECT_DOUBLE_EQ(t[1], floor);  // drawn by nobody
  EXPECT_DOUBLE_EQ(t[2], floor);
  // The bound of the composition with these tolerances spends at most the budget.
  ComponentBound b = componentBound(model, split, {3e-4, 0.0}, {2e-4, 0.0, 0.0}, t);
  EXPECT_NEAR(b.largest, 1e-3, 1e-12);
  EXPECT_EQ(b.over_budget, 0u);
  // A mesh whose stages used more than the budget allows still gets the floor, and the bound
  // says it is over.
  t = meshQuantizationTolerance(model, split, {9.9e-4, 0.0}, {2e-4, 0.0, 0.0}, floor);
  EXPECT_DOUBLE_EQ(t[0], floor);
  EXPECT_EQ(componentBound(model, split, {9.9e-4, 0.0}, {2e-4, 0.0, 0.0}, t).over_budget, 1u);
  // The translation share (a rigid move of the component) comes off like weld: component 1 gets
  // (1 - 0.4 - translation) / 2, and the bound still spends exactly the budget.
  const ErrorBudgetSplit moved = splitErrorBudget(ErrorBudgetOptions(), 0);
  ASSERT_GT(moved.translation, 0.0);
  t = meshQuantizationTolerance(model, moved, {3e-4, 0.0}, {2e-4, 0.0, 0.0}, floor);
  EXPECT_NEAR(t[0], 3e-4 - moved.translation / 2, 1e-12);
  b = componentBound(model, moved, {3e-4, 0.0}, {2e-4, 0.0, 0.0}, t);
  EXPECT_NEAR(b.largest, 1e-3, 1e-12);
  EXPECT_EQ(b.over_budget, 0u);
}

TEST(ErrorBudget, MeshesSharingAPrimitiveGetTheSmallestQuantizationAmongThem) {
  // The encoder stores a primitive that several meshes share once (formats/mepack_extension.h).
  Model model;
  model.meshes = {flatSquare(1.0), flatSquare(1.0), flatSquare(2.0)};
  model.components.resize(3);
  for (int i = 0; i < 3; ++i) model.components[size_t(i)].mesh = i;
  ErrorBudgetOptions o;
  o.translation_share = 0;
  ErrorBudgetSplit split = splitErrorBudget(o, 0);
  std::vector<double> t = meshQuantizationTolerance(model, split, {0.0, 6e-4, 0.0}, {}, 1e-4);
  EXPECT_NEAR(t[0], 4e-4, 1e-12);
  EXPECT_NEAR(t[1], 4e-4, 1e-12);
  EXPECT_NEAR(t[2], 1e-3, 1e-12);
}

TEST(ErrorBudget, GltfMeshValuesFollowTheWritersMeshNumbering) {
  Model model;
  model.meshes = {flatSquare(1.0), flatSquare(2.0), Mesh{}, flatSquare(3.0)};
  model.meshes[0].name = "zero";
  model.meshes[1].name = "unused";
  model.meshes[2].name = "empty";
  model.meshes[3].name = "three";
  model.components.resize(3);
  model.components[0].mesh = 3;
  model.components[1].mesh = 0;
  model.components[2].mesh = 2;
  const std::vector<double> values = gltfMeshValues(model, {10, 11, 12, 13});
  test::TempDir dir;
  const std::string path = dir.file("m.gltf");
  ASSERT_TRUE(writeModel(model, path).ok());
  std::ifstream f(path);
  nlohmann::json doc = nlohmann::json::parse(f);
  ASSERT_EQ(values.size(), doc["meshes"].size());
  ASSERT_EQ(values, (std::vector<double>{10, 13}));
  EXPECT_EQ(doc["meshes"][0]["name"], "zero");
  EXPECT_EQ(doc["meshes"][1]["name"], "three");
}
