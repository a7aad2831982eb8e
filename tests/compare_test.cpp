// Smoke run of the comparison harness on a tiny hand-made model: every contender appears,
// outputs validate, the lossless rows have no surface error, the lossy codecs stay within their
// quantization bounds, and a failing input is reported as failed rows, not dropped.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "compare/gltf_decode.h"
#include "compare/harness.h"
#include "compare/report_writer.h"
#include "compare/surface_metrics.h"
#include "formats/model_io.h"
#include "pipeline/mesh_geometry.h"
#include "tests/test_support.h"

namespace mepack {
namespace {

// A closed cylinder along Y: radius r, height h, `segments` around, with split normals at the caps.
Mesh pipeMesh(float r, float h, int segments) {
  Mesh mesh;
  mesh.name = "pipe";
  Primitive p;
  auto vertex = [&](float x, float y, float z, float nx, float ny, float nz) {
    p.positions.insert(p.positions.end(), {x, y, z});
    p.normals.insert(p.normals.end(), {nx, ny, nz});
    return uint32_t(p.positions.size() / 3 - 1);
  };
  for (int i = 0; i < segments; ++i) {
    float a0 = float(2 * M_PI * i / segments), a1 = float(2 * M_PI * (i + 1) / segments);
    float c0 = std::cos(a0), s0 = std::sin(a0), c1 = std::cos(a1), s1 = std::sin(a1);
    uint32_t b0 = vertex(r * c0, 0, r * s0, c0, 0, s0), b1 = vertex(r * c1, 0, r * s1, c1, 0, s1);
    uint32_t t0 = vertex(r * c0, h, r * s0, c0, 0, s0), t1 = vertex(r * c1, h, r * s1, c1, 0, s1);
    p.indices.insert(p.indices.end(), {b0, t1, b1, b0, t0, t1});
    uint32_t cb = vertex(0, 0, 0, 0, -1, 0), bb0 = vertex(r * c0, 0, r * s0, 0, -1, 0), bb1 = vertex(r * c1, 0, r * s1, 0, -1, 0);
    p.indices.insert(p.indices.end(), {cb, bb0, bb1});
    uint32_t ct = vertex(0, h, 0, 0, 1, 0), tt0 = vertex(r * c0, h, r * s0, 0, 1, 0), tt1 = vertex(r * c1, h, r * s1, 0, 1, 0);
    p.indices.insert(p.indices.end(), {ct, tt1, tt0});
  }
  mesh.primitives.push_back(p);
  return mesh;
}

Model tinyModel() {
  Model model;
  model.meshes.push_back(pipeMesh(0.05f, 1.0f, 24));
  model.meshes.push_back(pipeMesh(0.05f, 1.0f, 24));  // a duplicate: instancing has work
  model.meshes.push_back(pipeMesh(0.2f, 0.3f, 40));
  Material steel;
  steel.name = "steel";
  steel.base_color = {0.6f, 0.6f, 0.65f, 1.f};
  model.materials.push_back(steel);
  for (auto& mesh : model.meshes) mesh.primitives[0].material = 0;
  for (int i = 0; i < 4; ++i) {
    Component c;
    c.name = "Pipe " + std::to_string(i);
    c.id = "pipe-" + std::to_string(i);
    c.ifc_class = "IfcPipeSegment";
    c.mesh = i % 2;
    c.transform = translation(i * 0.5, 0, 0);
    c.properties.push_back({"Pset_PipeSegmentTypeCommon", "NominalDiameter", "0.1", "m", PropertyType::Real});
    model.components.push_back(c);
  }
  Component pump;
  pump.name = "Pump";
  pump.id = "pump-0";
  pump.ifc_class = "IfcPump";
  pump.mesh = 2;
  pump.transform = translation(0, 2, 1);
  model.components.push_back(pump);
  return model;
}

compare::HarnessOptions smokeOptions(const test::TempDir& dir) {
  compare::HarnessOptions o;
  o.output_dir = dir.file("report");
  o.runs = 1;
  o.source_dir = test::sourceDir();
  o.mepack_exe = test::cliPath();
  o.surface_samples = 2000;
  return o;
}

TEST(CompareHarness, SmokeRunMeasuresEveryContenderOnATinyModel) {
  test::TempDir dir;
  std::string input = dir.file("tiny.glb");
  ASSERT_TRUE(writeModel(tinyModel(), input).ok());
  compare::HarnessOptions o = smokeOptions(dir);
  o.inputs = {input};
  compare::HarnessReport report = compare::runComparison(o);

  ASSERT_EQ(report.models.size(), 1u);
  const compare::ModelResult& m = report.models[0];
  ASSERT_TRUE(m.ok) << m.error;
  EXPECT_EQ(m.components, 5);
  // Every contender is a row, none left out.
  std::set<std::string> names;
  for (const auto& c : m.contenders) names.insert(c.name);
  for (const auto& c : compare::makeAllContenders()) EXPECT_TRUE(names.count(c->name())) << c->name() << " missing";
  EXPECT_EQ(names.size(), m.contenders.size());

  for (const auto& c : m.contenders) {
    SCOPED_TRACE(c.name);
    ASSERT_TRUE(c.ok) << c.error;
    EXPECT_GT(c.bytes, 0);
    EXPECT_GT(c.gzip_bytes, 0);
    EXPECT_TRUE(c.decode_error.empty()) << c.decode_error;
    EXPECT_TRUE(std::isfinite(c.encode_seconds));
    EXPECT_TRUE(std::isfinite(c.decode_seconds));
    EXPECT_EQ(c.validator_errors, 0) << (c.validator_messages.empty() ? "" : c.validator_messages[0]);
    EXPECT_GT(c.stored_triangles, 0);
    ASSERT_TRUE(std::isfinite(c.hausdorff_mm)) << c.surface_note;
    EXPECT_LE(c.rms_mm, c.hausdorff_mm + 1e-12);
  }
  auto row = [&](const std::string& name) -> const compare::ContenderResult& {
    for (const auto& c : m.contenders)
      if (c.name == name) return c;
    static compare::ContenderResult none;
    ADD_FAILURE() << name << " not found";
    return none;
  };
  // Lossless rows reproduce the baseline exactly.
  EXPECT_LT(row("raw").hausdorff_mm, 1e-6);
  EXPECT_LT(row("raw+gzip").hausdorff_mm, 1e-6);
  EXPECT_LT(row("raw").normal_mean_deg, 1e-3);
  EXPECT_LT(row("raw+gzip").bytes, row("raw").bytes);
  // Quantizing codecs stay within half a quantization step of the largest mesh's extent (plus slack).
  double diag_mm = m.diagonal_m * 1000;
  EXPECT_GT(row("draco-q14-10-12-cl7").hausdorff_mm, 0);
  EXPECT_LT(row("draco-q14-10-12-cl7").hausdorff_mm, diag_mm / (1 << 12));
  EXPECT_LT(row("draco-q11-8-10-cl10").hausdorff_mm, diag_mm / (1 << 9));
  EXPECT_LT(row("meshopt").hausdorff_mm, diag_mm / (1 << 12));
  EXPECT_LT(row("meshopt").bytes, row("raw").bytes);
  EXPECT_LT(row("draco-q14-10-12-cl7").bytes, row("raw").bytes);
  // 8-bit normals: a few degrees at most on smooth cylinders.
  EXPECT_LT(row("meshopt").normal_mean_deg, 2.0);

  // Report files: one CSV line per row, charts and the page.
  ASSERT_TRUE(compare::writeReport(report, o.output_dir).ok());
  std::ifstream csv(o.output_dir + "/results.csv");
  size_t lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, m.contenders.size() + 1);
  EXPECT_TRUE(std::filesystem::exists(o.output_dir + "/charts/scatter_tiny.svg"));
  EXPECT_TRUE(std::filesystem::exists(o.output_dir + "/charts/bars_tiny.svg"));
  EXPECT_TRUE(std::filesystem::exists(o.output_dir + "/index.html"));
  std::string md = compare::reportToMarkdown(report, "charts");
  EXPECT_NE(md.find("| tiny |"), std::string::npos);
}

TEST(CompareHarness, UnreadableInputIsReportedAsFailedRowsNotDropped) {
  test::TempDir dir;
  std::string input = dir.file("broken.glb");
  std::ofstream(input) << "not a glTF file";
  compare::HarnessOptions o = smokeOptions(dir);
  o.inputs = {input};
  o.only = {"raw*", "draco-q14-10-12-cl7"};
  compare::HarnessReport report = compare::runComparison(o);
  ASSERT_EQ(report.models.size(), 1u);
  EXPECT_FALSE(report.models[0].ok);
  ASSERT_EQ(report.models[0].contenders.size(), 3u);  // raw, raw+gzip, draco-q14-10-12-cl7
  for (const auto& c : report.models[0].contenders) {
    EXPECT_FALSE(c.ok);
    EXPECT_NE(c.error.find("input failed"), std::string::npos) << c.error;
  }
  std::string md = compare::reportToMarkdown(report, "charts");
  EXPECT_NE(md.find("failed"), std::string::npos);
}

TEST(CompareDecode, MeshoptAndDracoOutputsDecodeToTheBaselineTriangleCount) {
  test::TempDir dir;
  std::string input = dir.file("tiny.glb");
  ASSERT_TRUE(writeModel(tinyModel(), input).ok());
  compare::HarnessOptions o = smokeOptions(dir);
  o.inputs = {input};
  o.only = {"raw", "draco-q14-10-12-cl10", "meshopt"};
  o.validate = false;
  compare::HarnessReport report = compare::runComparison(o);
  ASSERT_EQ(report.models.size(), 1u);
  ASSERT_TRUE(report.models[0].ok);
  for (const auto& c : report.models[0].contenders) {
    ASSERT_TRUE(c.ok) << c.name << ": " << c.error;
    // 5 components: 4 pipes of 24*4 triangles, one pump of 40*4.
    EXPECT_EQ(c.drawn_triangles, 4 * 96 + 160) << c.name;
    EXPECT_EQ(c.nodes, 5) << c.name;
    EXPECT_EQ(c.draw_calls, 5) << c.name;
  }
}

TEST(CompareDecode, StoredTrianglesCountGeometrySharedBetweenMeshesOnce) {
  // Two meshes of one geometry in two materials, as the instancing stage's material variants.
  Model model = tinyModel();
  model.meshes[1] = model.meshes[0];
  Material red;
  red.name = "red";
  model.materials.push_back(red);
  model.meshes[1].primitives[0].material = 1;
  test::TempDir dir;
  for (bool share : {false, true}) {
    WriteOptions w;
    w.share_geometry = share;
    std::string path = dir.file(share ? "shared.glb" : "plain.glb");
    ASSERT_TRUE(writeModel(model, path, w).ok());
    auto asset = compare::readGltfAsset(path);
    ASSERT_TRUE(asset.ok()) << asset.error();
    auto world = compare::decodeFileToWorld(path);
    ASSERT_TRUE(world.ok()) << world.error();
    // Meshes 0 and 1: 96 triangles each, mesh 2 160; per mesh the scene counts 96 + 96 + 160.
    EXPECT_EQ(world.value().counts.stored_triangles, 96u + 96u + 160u);
    EXPECT_EQ(compare::storedTriangles(asset.value()), share ? 96u + 160u : 96u + 96u + 160u) << share;
  }
}

TEST(CompareHarness, ReportIsTheSameForOneOrTwoJobs) {
  test::TempDir dir;
  std::string input = dir.file("tiny.glb");
  ASSERT_TRUE(writeModel(tinyModel(), input).ok());
  std::vector<compare::HarnessReport> reports;
  for (int jobs : {1, 2}) {
    compare::HarnessOptions o = smokeOptions(dir);
    o.output_dir = dir.file("report" + std::to_string(jobs));
    o.inputs = {input};
    o.only = {"raw", "draco-q11-8-10-cl7", "meshopt", "mepack*"};
    o.validate = false;
    o.jobs = jobs;
    reports.push_back(compare::runComparison(o));
  }
  ASSERT_EQ(reports[0].models.size(), 1u);
  ASSERT_EQ(reports[1].models.size(), 1u);
  const auto& a = reports[0].models[0].contenders;
  const auto& b = reports[1].models[0].contenders;
  ASSERT_EQ(a.size(), 7u);
  ASSERT_EQ(b.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(a[i].name);
    EXPECT_EQ(a[i].name, b[i].name);  // report order, not completion order
    ASSERT_TRUE(a[i].ok && b[i].ok) << a[i].error << b[i].error;
    EXPECT_EQ(a[i].bytes, b[i].bytes);
    EXPECT_EQ(a[i].hausdorff_mm, b[i].hausdorff_mm);
    EXPECT_EQ(a[i].normal_mean_deg, b[i].normal_mean_deg);
    EXPECT_EQ(a[i].stored_triangles, b[i].stored_triangles);
  }
}

// A square in the plane y = `y`, facing +y (or -y when `down`), with its face normal as vertex
// normals: 2 triangles, appended to `p`.
void addSquare(Primitive& p, float y, bool down, float half = 0.5f) {
  uint32_t base = uint32_t(p.vertexCount());
  float ny = down ? -1.f : 1.f;
  for (auto [x, z] : {std::pair{-half, -half}, {half, -half}, {half, half}, {-half, half}}) {
    p.positions.insert(p.positions.end(), {x, y, z});
    p.normals.insert(p.normals.end(), {0.f, ny, 0.f});
  }
  if (down) p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  else p.indices.insert(p.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
}

compare::SurfaceMeasure measureAgainst(const Primitive& reference, const Primitive& candidate) {
  compare::SurfaceMeasureOptions o;
  o.samples = 2000;
  o.threads = 1;
  return compare::ReferenceSurface(reference, o).measure(candidate);
}

TEST(CompareNormalError, ThinWallSampledNearItsFarSideIsMatchedToTheSameSide) {
  // A 0.3 mm thick wall; the output's top face sits 0.2 mm low, so its nearest reference point
  // is on the bottom face, which faces the other way. The shading is right: ~0 degrees.
  Primitive reference, candidate;
  addSquare(reference, 0.0003f, false);
  addSquare(reference, 0.f, true);
  addSquare(candidate, 0.0001f, false);
  addSquare(candidate, 0.f, true);
  compare::SurfaceMeasure m = measureAgainst(reference, candidate);
  ASSERT_TRUE(m.measured) << m.note;
  EXPECT_NEAR(m.hausdorff_m, 0.0002, 1e-6);
  EXPECT_LT(m.normal_max_deg, 0.01);
  EXPECT_LT(m.face_normal_max_deg, 0.01);
}

TEST(CompareNormalError, CoincidentBackFaceDoesNotReadAsAFlip) {
  // Double-sided IFC geometry: the same square twice, facing both ways, measured against itself.
  Primitive both;
  addSquare(both, 0.f, true);
  addSquare(both, 0.f, false);
  compare::SurfaceMeasure m = measureAgainst(both, both);
  ASSERT_TRUE(m.measured) << m.note;
  EXPECT_LT(m.normal_max_deg, 0.01);
  EXPECT_LT(m.face_normal_max_deg, 0.01);
}

TEST(CompareNormalError, FlippedNormalsStillReadAsAboutOneHundredEightyDegrees) {
  Primitive reference, flipped;
  addSquare(reference, 0.f, false);
  addSquare(flipped, 0.f, true);
  compare::SurfaceMeasure m = measureAgainst(reference, flipped);
  ASSERT_TRUE(m.measured) << m.note;
  EXPECT_GT(m.normal_mean_deg, 179.0);
  EXPECT_GT(m.face_normal_mean_deg, 179.0);
}

TEST(CompareNormalError, PrimitiveWithoutNormalsIsMeasuredWithFlatNormals) {
  // A tent (two faces meeting at 90 degrees) stored without NORMAL: glTF draws it flat, so
  // the flattened soup carries each face's normal, not a blend across the ridge.
  Primitive tent;
  tent.positions = {-1, 0, 0, 0, 1, 0, 0, 1, 1, -1, 0, 1, 1, 0, 0, 1, 0, 1};
  tent.indices = {0, 1, 2, 0, 2, 3, 1, 4, 5, 1, 5, 2};
  Model model;
  Mesh mesh;
  mesh.primitives.push_back(tent);
  model.meshes.push_back(mesh);
  Component c;
  c.mesh = 0;
  model.components.push_back(c);
  compare::WorldSoup world = compare::modelToWorld(model);
  EXPECT_FALSE(world.had_normals);
  ASSERT_EQ(world.soup.indices.size(), 12u);
  ASSERT_EQ(world.soup.normals.size(), world.soup.positions.size());
  for (uint32_t t = 0; t < 4; ++t) {
    Vec3 n = normalized(triangleCross(world.soup, t));
    for (int k = 0; k < 3; ++k) {
      uint32_t v = world.soup.indices[t * 3 + k];
      Vec3 vn{world.soup.normals[v * 3], world.soup.normals[v * 3 + 1], world.soup.normals[v * 3 + 2]};
      EXPECT_NEAR(dot(n, vn), 1.0, 1e-6) << "triangle " << t;
    }
  }
}

TEST(CompareBenchmarksDoc, EmbedsTheSummaryOfALinkedPageWithItsLinksRebased) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.file("docs/benchmarks"));
  {
    std::ofstream page(dir.file("docs/benchmarks/station.md"));
    page << "# Station\n\nnot copied\n<!-- benchmarks-summary -->\n| scale | wall s |\n|---:|---:|\n"
            "| 1 | 61.5 |\n\nSee [the curve](curve.svg) and [paper](https://example.org).\n"
            "<!-- /benchmarks-summary -->\nnot copied either\n";
  }
  compare::HarnessReport report;
  report.machine = compare::machineInfo();
  report.versions = nlohmann::json::object();
  ASSERT_TRUE(compare::writeBenchmarksDoc(report, dir.file("docs")).ok());
  std::ifstream in(dir.file("docs/benchmarks.md"));
  std::string md((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(md.find("[benchmarks/station.md](benchmarks/station.md)"), std::string::npos);
  EXPECT_NE(md.find("| 1 | 61.5 |"), std::string::npos);
  EXPECT_NE(md.find("[the curve](benchmarks/curve.svg)"), std::string::npos);
  EXPECT_NE(md.find("[paper](https://example.org)"), std::string::npos);
  EXPECT_EQ(md.find("not copied"), std::string::npos);
}

}  // namespace
}  // namespace mepack
