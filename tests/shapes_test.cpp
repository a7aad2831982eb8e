#include "assets/generator/shapes.h"

#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/mesh_geometry.h"

using namespace mepack;

namespace {

// Indices with vertices of bitwise-equal position merged, so split vertices at hard edges do
// not count as boundaries.
std::vector<uint32_t> positionWeldedIndices(const Primitive& p) {
  std::map<std::array<uint32_t, 3>, uint32_t> first;
  std::vector<uint32_t> remap(p.vertexCount());
  for (size_t v = 0; v < p.vertexCount(); ++v) {
    std::array<uint32_t, 3> key;
    std::memcpy(key.data(), &p.positions[v * 3], 12);
    remap[v] = first.emplace(key, uint32_t(v)).first->second;
  }
  std::vector<uint32_t> out;
  for (uint32_t i : p.indices) out.push_back(remap[i]);
  return out;
}

// Directed edges that have no matching reverse edge: 0 for a closed, consistently wound mesh.
size_t unmatchedEdges(const Primitive& p) {
  std::vector<uint32_t> idx = positionWeldedIndices(p);
  std::map<std::pair<uint32_t, uint32_t>, int> balance;
  for (size_t t = 0; t < idx.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = idx[t + k], b = idx[t + (k + 1) % 3];
      if (a < b) ++balance[{a, b}];
      else --balance[{b, a}];
    }
  size_t unmatched = 0;
  for (const auto& [edge, count] : balance) unmatched += size_t(std::abs(count));
  return unmatched;
}

double signedVolume(const Primitive& p) {
  double volume = 0;
  for (size_t t = 0; t < p.triangleCount(); ++t) {
    Vec3 a = vertexPosition(p, p.indices[t * 3]), b = vertexPosition(p, p.indices[t * 3 + 1]),
         c = vertexPosition(p, p.indices[t * 3 + 2]);
    volume += dot(a, cross(b, c)) / 6.0;
  }
  return volume;
}

bool allFinite(const Primitive& p) {
  for (float f : p.positions)
    if (!std::isfinite(f)) return false;
  for (float f : p.normals)
    if (!std::isfinite(f)) return false;
  return true;
}

struct NamedShape {
  std::string name;
  std::function<Primitive(const ShapeOptions&)> make;
};

std::vector<NamedShape> allShapes() {
  return {
      {"box", [](const ShapeOptions& o) { return makeBox({0.4, 0.3, 0.2}, o); }},
      {"sphere", [](const ShapeOptions& o) { return makeSphere({0.3}, o); }},
      {"cone", [](const ShapeOptions& o) { return makeCone({0.2, 0.5}, o); }},
      {"torus", [](const ShapeOptions& o) { return makeTorus({0.3, 0.04, 24, 8}, o); }},
      {"solid pipe", [](const ShapeOptions& o) { return makePipe({0.05, 2.0, 0}, o); }},
      {"hollow pipe", [](const ShapeOptions& o) { return makePipe({0.05, 2.0, 0.045}, o); }},
      {"elbow", [](const ShapeOptions& o) { return makeElbow({0.05, 0.075, 90, 0}, o); }},
      {"hollow 45 elbow", [](const ShapeOptions& o) { return makeElbow({0.05, 0.1, 45, 0.044}, o); }},
      {"equal tee", [](const ShapeOptions& o) { return makeTee({0.05, 0.3, 0.05, 0.15}, o); }},
      {"reducing tee", [](const ShapeOptions& o) { return makeTee({0.05, 0.3, 0.03, 0.12}, o); }},
      {"reducer", [](const ShapeOptions& o) { return makeReducer({0.05, 0.032, 0.15, 0.03}, o); }},
      {"frustum reducer", [](const ShapeOptions& o) { return makeReducer({0.05, 0.032, 0.15, 0}, o); }},
      {"flange", [](const ShapeOptions& o) { return makeFlange({0.0825, 0.03, 0.018, 0}, o); }},
      {"bolted flange", [](const ShapeOptions& o) { return makeFlange({0.0825, 0.03, 0.018, 8}, o); }},
      {"gate valve", [](const ShapeOptions& o) { return makeValve({ValveKind::Gate}, o); }},
      {"ball valve", [](const ShapeOptions& o) { return makeValve({ValveKind::Ball}, o); }},
      {"pump", [](const ShapeOptions& o) { return makePump({}, o); }},
      {"solid duct", [](const ShapeOptions& o) { return makeDuct({0.4, 0.25, 1.2, 0}, o); }},
      {"hollow duct", [](const ShapeOptions& o) { return makeDuct({0.4, 0.25, 1.2, 0.001}, o); }},
      {"duct bend", [](const ShapeOptions& o) { return makeDuctBend({0.4, 0.25, 0.4, 90, 0}, o); }},
      {"hollow duct bend", [](const ShapeOptions& o) { return makeDuctBend({0.4, 0.25, 0.4, 60, 0.001}, o); }},
      {"cable tray", [](const ShapeOptions& o) { return makeCableTray({}, o); }},
      {"light fixture", [](const ShapeOptions& o) { return makeLightFixture({}, o); }},
      {"hanger", [](const ShapeOptions& o) { return makeHanger({}, o); }},
  };
}

std::vector<ShapeOptions> optionVariants() {
  std::vector<ShapeOptions> variants;
  for (VertexSharing sharing : {VertexSharing::SplitAtHardEdges, VertexSharing::Welded})
    for (ShapeNormals normals : {ShapeNormals::None, ShapeNormals::Smooth, ShapeNormals::Faceted})
      for (int around : {6, 16}) {
        ShapeOptions o;
        o.sharing = sharing;
        o.normals = normals;
        o.segments_around = around;
        o.segments_along = around == 6 ? 3 : 1;
        o.segments_bend = around == 6 ? 4 : 12;
        variants.push_back(o);
      }
  return variants;
}

std::string describe(const ShapeOptions& o) {
  return "around " + std::to_string(o.segments_around) + " along " + std::to_string(o.segments_along) +
         (o.sharing == VertexSharing::Welded ? " welded" : " split") +
         (o.normals == ShapeNormals::None ? "" : o.normals == ShapeNormals::Smooth ? " smooth" : " faceted");
}

}  // namespace

TEST(Shapes, EveryShapeIsClosedWoundOutwardAndFiniteForEveryOption) {
  for (const NamedShape& shape : allShapes())
    for (const ShapeOptions& o : optionVariants()) {
      Primitive p = shape.make(o);
      SCOPED_TRACE(shape.name + ", " + describe(o));
      ASSERT_GT(p.triangleCount(), 0u);
      EXPECT_TRUE(allFinite(p));
      EXPECT_EQ(unmatchedEdges(p), 0u);
      EXPECT_GT(signedVolume(p), 0.0);
      for (uint32_t i : p.indices) ASSERT_LT(i, p.vertexCount());
      if (o.normals == ShapeNormals::None) {
        EXPECT_TRUE(p.normals.empty());
      } else {
        ASSERT_EQ(p.normals.size(), p.positions.size());
        for (size_t v = 0; v < p.vertexCount(); ++v)
          EXPECT_NEAR(length({p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]}), 1.0, 1e-5);
      }
    }
}

TEST(Shapes, SmoothNormalsOfSplitShapesPointOutOfTheFacesTheyTouch) {
  ShapeOptions o;
  o.normals = ShapeNormals::Smooth;
  for (const NamedShape& shape : allShapes()) {
    SCOPED_TRACE(shape.name);
    Primitive p = shape.make(o);
    std::vector<Vec3> faces = faceNormals(p);
    for (size_t t = 0; t < p.triangleCount(); ++t)
      for (int k = 0; k < 3; ++k) {
        uint32_t v = p.indices[t * 3 + k];
        Vec3 n = {p.normals[v * 3], p.normals[v * 3 + 1], p.normals[v * 3 + 2]};
        ASSERT_GT(dot(n, faces[t]), 0.0) << "triangle " << t;
      }
  }
}

TEST(Shapes, TriangleCountsMatchTheDocumentedFormulas) {
  for (int a : {3, 8, 16, 24})
    for (int l : {1, 2, 5})
      for (int b : {1, 6, 12}) {
        ShapeOptions o;
        o.segments_around = a;
        o.segments_along = l;
        o.segments_bend = b;
        size_t s = size_t(smallSegments(a));
        size_t k = size_t(std::max(2, a / 2));
        SCOPED_TRACE(describe(o) + " bend " + std::to_string(b));
        EXPECT_EQ(makeBox({}, o).triangleCount(), 12u);
        EXPECT_EQ(makeCone({}, o).triangleCount(), size_t(2 * a));
        EXPECT_EQ(makeSphere({}, o).triangleCount(), 2 * size_t(a) * (k - 1));
        EXPECT_EQ(makeTorus({0.3, 0.05, a, b + 2}, o).triangleCount(), 2 * size_t(a) * size_t(b + 2));
        EXPECT_EQ(makePipe({0.05, 1, 0}, o).triangleCount(), size_t(2 * a * (l + 1)));
        EXPECT_EQ(makePipe({0.05, 1, 0.04}, o).triangleCount(), size_t(4 * a * (l + 1)));
        EXPECT_EQ(makeElbow({0.05, 0.08, 90, 0}, o).triangleCount(), size_t(2 * a * b + 2 * a));
        EXPECT_EQ(makeElbow({0.05, 0.08, 90, 0.04}, o).triangleCount(), size_t(4 * a * b + 4 * a));
        EXPECT_EQ(makeTee({}, o).triangleCount(), size_t(4 * a * (l + 1)));
        EXPECT_EQ(makeReducer({0.05, 0.03, 0.15, 0.03}, o).triangleCount(), size_t(6 * a * l + 2 * a));
        EXPECT_EQ(makeReducer({0.05, 0.03, 0.15, 0}, o).triangleCount(), size_t(2 * a * l + 2 * a));
        EXPECT_EQ(makeFlange({0.08, 0.03, 0.02, 0}, o).triangleCount(), size_t(8 * a));
        EXPECT_EQ(makeFlange({0.08, 0.03, 0.02, 8}, o).triangleCount(), size_t(8 * a + 24 * 8));
        EXPECT_EQ(makeDuct({0.4, 0.2, 1, 0}, o).triangleCount(), size_t(8 * l + 4));
        EXPECT_EQ(makeDuct({0.4, 0.2, 1, 0.001}, o).triangleCount(), size_t(16 * l + 16));
        EXPECT_EQ(makeDuctBend({0.4, 0.2, 0.4, 90, 0}, o).triangleCount(), size_t(8 * b + 4));
        EXPECT_EQ(makeDuctBend({0.4, 0.2, 0.4, 90, 0.001}, o).triangleCount(), size_t(16 * b + 16));
        EXPECT_EQ(makeCableTray({}, o).triangleCount(), size_t(16 * l + 12));
        EXPECT_EQ(makeLightFixture({}, o).triangleCount(), 24u);
        EXPECT_EQ(makeHanger({}, o).triangleCount(), 2 * s * size_t(l + 1) + 2 * s * size_t(a));
      }
}

TEST(Shapes, BoundsMatchTheParameters) {
  ShapeOptions o;
  o.segments_around = 16;  // a multiple of 4 puts facet corners on the axes
  auto expectBounds = [](const Primitive& p, std::array<double, 3> lo, std::array<double, 3> hi) {
    Bounds b = computeBounds(p);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(b.min[k], lo[k], 1e-6) << "axis " << k;
      EXPECT_NEAR(b.max[k], hi[k], 1e-6) << "axis " << k;
    }
  };
  expectBounds(makeBox({0.4, 0.3, 0.2}, o), {-0.2, -0.15, -0.1}, {0.2, 0.15, 0.1});
  expectBounds(makeSphere({0.3}, o), {-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3});
  expectBounds(makeCone({0.2, 0.5}, o), {-0.2, -0.2, 0}, {0.2, 0.2, 0.5});
  expectBounds(makePipe({0.05, 2.5, 0.04}, o), {-0.05, -0.05, 0}, {0.05, 0.05, 2.5});
  // A 90-degree elbow of bend radius R ends at (R, 0, R) heading +X.
  expectBounds(makeElbow({0.05, 0.1, 90, 0}, o), {-0.05, -0.05, 0}, {0.1, 0.05, 0.15});
  expectBounds(makeTee({0.05, 0.3, 0.03, 0.15}, o), {-0.05, -0.05, 0}, {0.15, 0.05, 0.3});
  expectBounds(makeReducer({0.05, 0.03, 0.15, 0.03}, o), {-0.05, -0.05, 0}, {0.05, 0.05, 0.15});
  expectBounds(makeFlange({0.08, 0.03, 0.02, 0}, o), {-0.08, -0.08, 0}, {0.08, 0.08, 0.02});
  expectBounds(makeDuct({0.4, 0.25, 1.2, 0.001}, o), {-0.2, -0.125, 0}, {0.2, 0.125, 1.2});
  expectBounds(makeDuctBend({0.4, 0.25, 0.5, 90, 0}, o), {-0.2, -0.125, 0}, {0.5, 0.125, 0.7});
  expectBounds(makeCableTray({0.3, 0.06, 3, 0.0015}, o), {-0.15, 0, 0}, {0.15, 0.06, 3});
  expectBounds(makeLightFixture({0.6, 1.2, 0.08, 0.01, 0.02}, o), {-0.3, -0.01, -0.6}, {0.3, 0.08, 0.6});
  // z: the rod (radius 0.005) is thicker than the ring (0.004).
  expectBounds(makeHanger({0.05, 0.008, 0.005, 0.5}, o), {-0.058, -0.058, -0.005}, {0.058, 0.558, 0.005});
  // Composite products: the pump stands on y = 0, the valve spans its face-to-face length.
  Bounds pump = computeBounds(makePump({}, o));
  EXPECT_NEAR(pump.min[1], 0.0, 1e-6);
  Bounds valve = computeBounds(makeValve({ValveKind::Gate, 0.05, 0.25, 0.1, 0.25}, o));
  EXPECT_NEAR(valve.min[2], 0.0, 1e-6);
  EXPECT_NEAR(valve.max[2], 0.25, 1e-6);
  EXPECT_NEAR(valve.max[0], 0.1 + 0.007, 1e-6);  // handwheel radius plus its rim radius (7 % of it)
}

TEST(Shapes, WeldedSharesVerticesAtHardEdgesAndSplitDoesNot) {
  ShapeOptions split, welded;
  welded.sharing = VertexSharing::Welded;
  const size_t a = 16;
  // Solid pipe: split = side rings 2a + two caps of a + centre; welded = two rings + two centres.
  EXPECT_EQ(makePipe({0.05, 1, 0}, split).vertexCount(), 2 * a + 2 * (a + 1));
  EXPECT_EQ(makePipe({0.05, 1, 0}, welded).vertexCount(), 2 * a + 2);
  EXPECT_EQ(makeBox({}, split).vertexCount(), 24u);
  EXPECT_EQ(makeBox({}, welded).vertexCount(), 8u);
  ShapeOptions faceted;
  faceted.normals = ShapeNormals::Faceted;
  Primitive soup = makeBox({}, faceted);
  EXPECT_EQ(soup.vertexCount(), 36u);
  EXPECT_EQ(soup.normals.size(), soup.positions.size());
}

TEST(Shapes, SameParametersGiveIdenticalMeshesAndDifferentTessellationDoesNot) {
  ShapeOptions o, finer;
  finer.segments_around = 20;
  for (const NamedShape& shape : allShapes()) {
    SCOPED_TRACE(shape.name);
    Primitive a = shape.make(o), b = shape.make(o);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.indices, b.indices);
    EXPECT_EQ(a.normals, b.normals);
    // Flat-sided shapes and the torus (explicit segment counts) do not depend on segments_around.
    bool round = shape.name != "box" && shape.name != "torus" && shape.name.find("duct") == std::string::npos &&
                 shape.name != "cable tray" && shape.name != "light fixture";
    if (round) {
      EXPECT_NE(a.positions, shape.make(finer).positions);
    }
  }
}

TEST(Shapes, AppendPrimitiveOffsetsIndicesAndMovesPositions) {
  Primitive target = makeBox({});
  Primitive part = makeBox({});
  appendPrimitive(target, part, translation(2, 0, 0));
  ASSERT_EQ(target.vertexCount(), 48u);
  ASSERT_EQ(target.triangleCount(), 24u);
  EXPECT_EQ(target.indices[36], 24u + part.indices[0]);
  EXPECT_FLOAT_EQ(target.positions[24 * 3], part.positions[0] + 2.0f);
  EXPECT_EQ(unmatchedEdges(target), 0u);
}

TEST(Shapes, ClosednessCheckCatchesAHoleAndAFlippedWinding) {
  Primitive box = makeBox({});
  Primitive open = box;
  open.indices.resize(open.indices.size() - 3);
  EXPECT_GT(unmatchedEdges(open), 0u);
  Primitive flipped = box;
  for (size_t t = 0; t < flipped.indices.size(); t += 3) std::swap(flipped.indices[t + 1], flipped.indices[t + 2]);
  EXPECT_LT(signedVolume(flipped), 0.0);
  std::swap(flipped.indices[1], flipped.indices[2]);  // one triangle back: orientation now inconsistent
  EXPECT_GT(unmatchedEdges(flipped), 0u);
}
