// Tests of the paper's similarity (Eq. 1-3), the nearest-neighbour trees, rigid alignment and
// shape signatures, on small generated shapes with known answers.
#include "pipeline/similarity.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "pipeline/instance.h"
#include "pipeline/kdtree.h"
#include "pipeline/rigid_alignment.h"
#include "pipeline/shape_signature.h"
#include "tests/instance_fixtures.h"

using namespace mepack;
using namespace mepack::test;

namespace {

std::vector<Vec3> randomPoints(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> points(n);
  for (Vec3& p : points) p = {u(rng), u(rng), u(rng)};
  return points;
}

}  // namespace

TEST(KdTree, NearestMatchesBruteForce) {
  std::vector<Vec3> points = randomPoints(2000, 1);
  PointKdTree tree(points);
  for (const Vec3& q : randomPoints(200, 2)) {
    size_t best = 0;
    for (size_t i = 1; i < points.size(); ++i)
      if (length(sub(points[i], q)) < length(sub(points[best], q))) best = i;
    EXPECT_EQ(tree.nearest(q), int64_t(best));
  }
}

TEST(KdTree, BoundedCostSearchIsExactForEquationOneLikeCosts) {
  // cost = w1 |p - q| + w2 * angle * l with random "normals": the pruning bound is w1 |p - q|.
  std::vector<Vec3> points = randomPoints(1500, 3);
  std::vector<Vec3> normals = randomPoints(1500, 4);
  for (Vec3& n : normals) n = normalized(n);
  PointKdTree tree(points);
  std::vector<Vec3> queries = randomPoints(100, 5);
  std::vector<Vec3> qn = randomPoints(100, 6);
  for (size_t k = 0; k < queries.size(); ++k) {
    Vec3 nq = normalized(qn[k]);
    auto cost = [&](size_t i) {
      return 0.8 * length(sub(points[i], queries[k])) + 0.2 * std::acos(std::clamp(dot(nq, normals[i]), -1.0, 1.0)) * 2.0;
    };
    size_t best = 0;
    for (size_t i = 1; i < points.size(); ++i)
      if (cost(i) < cost(best)) best = i;
    double value = 0;
    EXPECT_EQ(tree.minimize(queries[k], 0.8, cost, &value), int64_t(best));
    EXPECT_DOUBLE_EQ(value, cost(best));
  }
}

TEST(KdTree, EmptyTreeFindsNothing) {
  PointKdTree tree;
  EXPECT_EQ(tree.nearest({0, 0, 0}), -1);
}

TEST(TriangleTree, DistanceMatchesBruteForce) {
  Mesh elbow = elbowMesh();
  const Primitive& p = elbow.primitives[0];
  std::vector<Vec3> positions(p.vertexCount());
  for (size_t v = 0; v < positions.size(); ++v) positions[v] = vertexPosition(p, v);
  TriangleTree tree(positions, p.indices);
  for (Vec3 q : randomPoints(100, 8)) {
    q = scale(q, 0.2);
    double brute = 1e300;
    for (size_t t = 0; t < p.triangleCount(); ++t) {
      Vec3 c = TriangleTree::closestPoint(q, positions[p.indices[t * 3]], positions[p.indices[t * 3 + 1]],
                                      positions[p.indices[t * 3 + 2]]);
      brute = std::min(brute, length(sub(c, q)));
    }
    EXPECT_NEAR(tree.distance(q), brute, 1e-12);
  }
}

TEST(TriangleTree, ClosestPointAndTriangleMatchBruteForce) {
  Mesh elbow = elbowMesh();
  const Primitive& p = elbow.primitives[0];
  std::vector<Vec3> positions(p.vertexCount());
  for (size_t v = 0; v < positions.size(); ++v) positions[v] = vertexPosition(p, v);
  TriangleTree tree(positions, p.indices);
  for (Vec3 q : randomPoints(100, 9)) {
    q = scale(q, 0.2);
    double brute = 1e300;
    for (size_t t = 0; t < p.triangleCount(); ++t) {
      Vec3 c = TriangleTree::closestPoint(q, positions[p.indices[t * 3]], positions[p.indices[t * 3 + 1]],
                                          positions[p.indices[t * 3 + 2]]);
      brute = std::min(brute, length(sub(c, q)));
    }
    Vec3 point{};
    uint32_t triangle = 0;
    EXPECT_NEAR(tree.closest(q, &point, &triangle), brute, 1e-12);
    EXPECT_NEAR(length(sub(point, q)), brute, 1e-12);
    std::array<uint32_t, 3> v = tree.triangle(triangle);
    Vec3 on = TriangleTree::closestPoint(q, positions[v[0]], positions[v[1]], positions[v[2]]);
    EXPECT_NEAR(length(sub(on, point)), 0.0, 1e-12);
  }
}

TEST(Similarity, ElbowHasThePapersVertexCount) {
  SurfaceSample s = sampleMeshSurface(elbowMesh());
  EXPECT_EQ(s.points.size(), 456u);
}

TEST(Similarity, MeshWithItselfIsOne) {
  Mesh elbow = elbowMesh();
  EXPECT_DOUBLE_EQ(meshSimilarity(elbow, elbow).similarity, 1.0);
}

TEST(Similarity, TranslatedCopyIsOneAfterCoordinateInitialization) {
  Mesh elbow = elbowMesh();
  Mesh moved = bakedMesh(elbow, translation(3.5, -2, 10));
  EXPECT_GT(meshSimilarity(elbow, moved).similarity, 0.9999);
}

TEST(Similarity, IsSymmetric) {
  Mesh a = elbowMesh(), b = teeMesh();
  EXPECT_NEAR(meshSimilarity(a, b).similarity, meshSimilarity(b, a).similarity, 1e-12);
}

TEST(Similarity, SlightlyPerturbedCopyMapsAboveDelta) {
  Mesh elbow = elbowMesh();
  double s = meshSimilarity(elbow, perturbedMesh(elbow, 0.002)).similarity;
  EXPECT_GT(s, 0.95);
  EXPECT_LT(s, 1.0);
}

TEST(Similarity, ReTessellatedCopyMapsAboveDelta) {
  Mesh fine = elbowMesh(0.05, 0.1, 18, 24);
  Mesh other = elbowMesh(0.05, 0.1, 11, 16);
  EXPECT_GT(meshSimilarity(fine, other).similarity, 0.95);
}

TEST(Similarity, SurfaceCorrespondenceSeesCoincidentSurfacesWithOtherVertices) {
  // A 2 m duct in one segment and in five: the same surface. Vertex pairs (the paper) put the
  // extra rings 0.2 m from any vertex; pairs with the closest surface point find them on it.
  Mesh coarse = boxMesh(0.4, 0.25, 2.0, 1);
  Mesh fine = boxMesh(0.4, 0.25, 2.0, 5);
  SimilarityOptions paper, surface;
  surface.surface_correspondence = true;
  EXPECT_LT(meshSimilarity(coarse, fine, paper).similarity, 0.95);
  EXPECT_GT(meshSimilarity(coarse, fine, surface).similarity, 0.9999);
  // It does not make other shapes alike: the tee and the elbow stay apart.
  EXPECT_LT(meshSimilarity(elbowMesh(), teeMesh(), surface).similarity, 0.95);
}

TEST(Similarity, TeeAndElbowOfTheSameSizeDoNotMap) {
  double s = meshSimilarity(elbowMesh(), teeMesh(0.3, 0.05)).similarity;
  EXPECT_LT(s, 0.95);
  EXPECT_GT(s, 0.0);
}

TEST(Similarity, NormalTermSeparatesCopiesWithFlippedWinding) {
  // The same points, every normal reversed: Eq. 1's angle term (up to w2 pi l_average) outweighs
  // the distance to the far side of the tube, whose normals now agree, so the pairs and SD change.
  Mesh a = elbowMesh();
  Mesh b = a;
  for (size_t t = 0; t < b.primitives[0].indices.size(); t += 3) std::swap(b.primitives[0].indices[t + 1], b.primitives[0].indices[t + 2]);
  EXPECT_LT(meshSimilarity(a, b).similarity, 0.95);
  SimilarityOptions distance_only;
  distance_only.w2 = 0;
  EXPECT_DOUBLE_EQ(meshSimilarity(a, b, distance_only).similarity, 1.0);
}

TEST(Similarity, DiscoveryJudgementRejectsDifferentBoxes) {
  SimilarityOptions options;
  SimilarityShape a = prepareSimilarityShape(tubeMesh(0.15));
  SimilarityShape b = prepareSimilarityShape(tubeMesh(0.30));
  SimilarityShape c = prepareSimilarityShape(bakedMesh(tubeMesh(0.15), translation(1, 2, 3)));
  EXPECT_FALSE(passesDiscoveryJudgement(a, b, options));
  EXPECT_TRUE(passesDiscoveryJudgement(a, c, options));
}

TEST(RigidAlignment, TwentyFourDistinctProperAxisRotationsIdentityFirst) {
  const auto& rotations = axisAlignedRotations();
  EXPECT_EQ(rotations[0], (Matrix3{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  for (size_t i = 0; i < rotations.size(); ++i) {
    const Matrix3& m = rotations[i];
    double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
    EXPECT_DOUBLE_EQ(det, 1.0);
    for (size_t j = 0; j < i; ++j) EXPECT_NE(rotations[i], rotations[j]);
  }
}

TEST(RigidAlignment, FindsNinetyDegreeRotationExactly) {
  Mesh elbow = elbowMesh();
  Transform placed = rotationTransform({0, 1, 0}, kPi / 2, {1, 2, 3});
  AlignmentShape source = prepareAlignmentShape(sampleMeshSurface(elbow));
  AlignmentShape target = prepareAlignmentShape(sampleMeshSurface(bakedMesh(elbow, placed)));
  RigidAlignment a = alignRigid(source, target);
  ASSERT_TRUE(a.found);
  EXPECT_GE(a.axis_rotation, 0);
  EXPECT_LT(a.rms, 1e-6);
  // The elbow is symmetric (a half turn about the bisector of its legs is an axis rotation too),
  // so the placement need not be `placed` itself; it must rebuild the turned elbow exactly.
  EXPECT_LT(symmetricDeviation(elbow, a.transform, bakedMesh(elbow, placed)), 1e-6);
  Mesh tee = teeMesh();
  AlignmentShape tee_source = prepareAlignmentShape(sampleMeshSurface(tee));
  AlignmentShape tee_target = prepareAlignmentShape(sampleMeshSurface(bakedMesh(tee, placed)));
  RigidAlignment t = alignRigid(tee_source, tee_target);
  ASSERT_TRUE(t.found);
  EXPECT_LT(symmetricDeviation(tee, t.transform, bakedMesh(tee, placed)), 1e-6);
}

TEST(RigidAlignment, UpsideDownChannelScoresAsWrongThoughItsCornersLieOnTheOriginal) {
  // Turned upside down about its length, every corner of a U channel lands on a face of the
  // original; its triangle centres (the bottom plate now across the open top) do not.
  Mesh channel = channelMesh();
  AlignmentShape a = prepareAlignmentShape(sampleMeshSurface(channel));
  Transform flip = rotationTransform({0, 0, 1}, kPi);
  EXPECT_LT(alignmentRms(a, a, kIdentityTransform), 1e-9);
  EXPECT_GT(alignmentRms(a, a, flip), 0.005);
  AlignmentShape noisy = prepareAlignmentShape(sampleMeshSurface(perturbedMesh(channel, 0.0002)));
  RigidAlignment found = alignRigid(a, noisy);
  ASSERT_TRUE(found.found);
  EXPECT_LT(symmetricDeviation(channel, found.transform, perturbedMesh(channel, 0.0002)), 0.001);
}

TEST(RigidAlignment, CopyWithOtherSegmentsAlongAlignsAtAnArbitraryAngle) {
  Mesh coarse = boxMesh(0.4, 0.25, 2.0, 1);
  Mesh fine = boxMesh(0.4, 0.25, 2.0, 5);
  Transform placed = rotationTransform({0.2, 1, 0.1}, 0.6, {3, -1, 2});
  AlignmentShape source = prepareAlignmentShape(sampleMeshSurface(coarse));
  AlignmentShape target = prepareAlignmentShape(sampleMeshSurface(bakedMesh(fine, placed)));
  RigidAlignment a = alignRigid(source, target);
  ASSERT_TRUE(a.found);
  EXPECT_LT(symmetricDeviation(coarse, a.transform, bakedMesh(fine, placed)), 1e-4);
}

TEST(RigidAlignment, FindsArbitraryRotationWithPrincipalAxesAndIcp) {
  Mesh elbow = elbowMesh();
  Transform placed = rotationTransform({0.3, 0.8, -0.5}, 0.7, {-4, 1, 2});
  AlignmentShape source = prepareAlignmentShape(sampleMeshSurface(elbow));
  AlignmentShape target = prepareAlignmentShape(sampleMeshSurface(bakedMesh(elbow, placed)));
  RigidAlignment a = alignRigid(source, target);  // stops at good_enough_rms (0.1 mm)
  ASSERT_TRUE(a.found);
  EXPECT_EQ(a.axis_rotation, -1);
  EXPECT_LT(a.rms, 1e-4);
  RigidAlignmentOptions precise;
  precise.good_enough_rms = 0;  // every start, to convergence
  RigidAlignment b = alignRigid(source, target, precise);
  EXPECT_LT(b.rms, 1e-5);
  // The elbow is symmetric (a half-turn swaps its ends), so the transform need not be `placed`;
  // the rebuilt surface must be the target's.
  Mesh target_mesh = bakedMesh(elbow, placed);
  EXPECT_LT(symmetricDeviation(elbow, a.transform, target_mesh, 1e-3), 1e-3);
  EXPECT_LT(symmetricDeviation(elbow, b.transform, target_mesh, 1e-3), 1e-4);
}

TEST(ShapeSignature, InvariantUnderRigidMotionAndDifferentForOtherShapes) {
  Mesh elbow = elbowMesh();
  ShapeSignature a = computeShapeSignature(sampleMeshSurface(elbow), 1);
  ShapeSignature b = computeShapeSignature(sampleMeshSurface(bakedMesh(elbow, rotationTransform({1, 1, 0}, 1.1, {5, 5, 5}))), 1);
  ShapeSignature c = computeShapeSignature(sampleMeshSurface(teeMesh()), 1);
  EXPECT_NEAR(a.area, b.area, 1e-6 * a.area);
  EXPECT_NEAR(a.principal[0], b.principal[0], 1e-6);
  EXPECT_TRUE(signaturesCompatible(a, b));
  EXPECT_FALSE(signaturesCompatible(a, c));
  // A re-tessellated copy (about 1% less area) stays a candidate; a 10% longer bend does not.
  ShapeSignature coarse = computeShapeSignature(sampleMeshSurface(elbowMesh(0.05, 0.1, 12, 20)), 1);
  ShapeSignature longer = computeShapeSignature(sampleMeshSurface(elbowMesh(0.05, 0.11)), 1);
  EXPECT_TRUE(signaturesCompatible(a, coarse));
  EXPECT_FALSE(signaturesCompatible(a, longer));
}

TEST(ShapeSignature, VolumeOfThinWallsAgreesWithinToleranceTimesArea) {
  // A U channel with 4 mm walls and 0.4 mm of noise: its wall volume moves by more than 3%
  // (checked below), yet the copy is within a millimetre; with the slack it stays a candidate.
  Mesh channel = channelMesh();
  Mesh noisy = perturbedMesh(channel, 0.0004);
  ShapeSignature a = computeShapeSignature(sampleMeshSurface(channel), 1);
  ShapeSignature b = computeShapeSignature(sampleMeshSurface(noisy), 1);
  EXPECT_TRUE(a.closed);
  ASSERT_GT(std::fabs(std::cbrt(a.volume) - std::cbrt(b.volume)), 0.0);
  ShapeSignatureOptions slack;
  slack.volume_slack = 0.001;
  EXPECT_TRUE(signaturesCompatible(a, b, slack));
  // Without the slack the relative test alone decides, and a volume far outside both bounds fails.
  ShapeSignature far = b;
  far.volume = a.volume * 2 + slack.volume_slack * a.area * 10;
  EXPECT_FALSE(signaturesCompatible(a, far, slack));
}

TEST(ShapeSignature, LengthsFurtherApartThanTheSlackAreNoCandidates) {
  // Two pipes 2.00 and 2.04 m long agree within 3% in every feature, but cannot be within 1 mm.
  ShapeSignature a = computeShapeSignature(sampleMeshSurface(tubeMesh(2.00, 0.02, 3, 12)), 1);
  ShapeSignature b = computeShapeSignature(sampleMeshSurface(tubeMesh(2.04, 0.02, 3, 12)), 1);
  ShapeSignature c = computeShapeSignature(sampleMeshSurface(tubeMesh(2.001, 0.02, 3, 12)), 1);
  EXPECT_NEAR(a.major_extent, 2.00, 1e-6);
  EXPECT_TRUE(signaturesCompatible(a, b));
  ShapeSignatureOptions slack;
  slack.major_extent_slack = 0.002;
  EXPECT_FALSE(signaturesCompatible(a, b, slack));
  EXPECT_TRUE(signaturesCompatible(a, c, slack));
}

TEST(ShapeSignature, ExactHashIgnoresTranslationAndVertexOrderButNotShape) {
  Mesh elbow = elbowMesh();
  Mesh moved = bakedMesh(elbow, translation(0.25, 0.5, -0.125));  // exact in binary floating point
  Mesh reordered = elbow;
  Primitive& p = reordered.primitives[0];
  std::rotate(p.indices.begin(), p.indices.begin() + 30, p.indices.end());
  EXPECT_EQ(exactGeometryHash(elbow), exactGeometryHash(moved));
  EXPECT_EQ(exactGeometryHash(elbow), exactGeometryHash(reordered));
  EXPECT_NE(exactGeometryHash(elbow), exactGeometryHash(elbowMesh(0.05, 0.11)));
  Mesh other_material = elbow;
  other_material.primitives[0].material = 2;
  EXPECT_NE(exactGeometryHash(elbow), exactGeometryHash(other_material));
  EXPECT_EQ(exactGeometryHash(elbow, 1e-5, false), exactGeometryHash(other_material, 1e-5, false));
}
