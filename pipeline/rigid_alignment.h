// Rigid alignment of two meshes: beyond the paper, which compares meshes after translation only
// (its sections 5 and 6 name rotation as the main limit).
//
// MEP models are mostly orthogonal, so the 24 axis-aligned rotations (the rotation group of the
// cube) are tried first; each is exact for copies turned by multiples of 90 degrees, and the
// translation then follows from the bounding-box centres without error. For arbitrary angles the
// principal axes of the surface's second moments give up to four candidate rotations (the sign
// ambiguity of the eigenvectors), each refined by a few iterations of point-to-point ICP with
// Kabsch's SVD solution. Candidates are scored by a symmetric, sampled point-to-surface RMS
// (vertices and triangle centres of each against the other's triangles: vertices alone are
// fooled by a U channel turned upside down, whose corners all land on the original's faces), and ICP ends with iterations that pair each
// sample with the closest point of the other surface: a copy tessellated differently (more
// segments along a flat duct, say) then aligns exactly, where nearest-vertex pairs alone pull it
// off by up to half a segment.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "pipeline/kdtree.h"
#include "pipeline/similarity.h"

namespace mepack {

using Matrix3 = std::array<double, 9>;  // row-major 3x3

struct RigidAlignmentOptions {
  bool axis_rotations = true;       // try the 24 axis-aligned rotations
  bool arbitrary_rotations = true;  // principal axes + ICP when no axis-aligned rotation is good enough
  int icp_iterations = 12;
  int icp_surface_iterations = 3;   // of those, the last ones pair points with the other surface
  size_t sample_count = 128;        // points per side used to score candidates and drive ICP
  // Stop after the axis-aligned rotations when one scores at most this RMS (metres).
  double good_enough_rms = 1e-4;
  // When the best axis-aligned rotation scores at most this RMS (metres), the copy is taken to be
  // axis-aligned (a re-tessellated or perturbed one) and that candidate is the answer: the
  // principal-axes starts for arbitrary angles are skipped. 0: always try them.
  double axis_accept_rms = 0;
  // Candidates whose RMS exceeds this (metres) are of no use to the caller (the instancing stage
  // passes its tolerance: a surface within the tolerance everywhere is within it in RMS too), so
  // they are dropped as soon as that is certain; none left: found = false. Infinity: keep all.
  double max_rms = std::numeric_limits<double>::infinity();
  // An axis-aligned candidate must reproduce the target's box extents within this fraction of the
  // largest extent (cheap rejection before scoring).
  double extent_tolerance = 0.05;
};

// Area-weighted second moments of a surface about its area centroid.
struct SurfaceMoments {
  Vec3 centroid = {0, 0, 0};
  Vec3 eigenvalues = {0, 0, 0};           // descending, square metres (per unit area)
  std::array<Vec3, 3> axes = {};          // unit eigenvectors, matching eigenvalues
};
SurfaceMoments surfaceMoments(const SurfaceSample& surface);

// A mesh prepared for alignment, in its own frame.
struct AlignmentShape {
  SurfaceSample surface;
  Vec3 aabb_min = {0, 0, 0}, aabb_max = {0, 0, 0};
  SurfaceMoments moments;
  PointKdTree tree;
  TriangleTree surface_tree;      // over surface.triangles: scoring and ICP measure to the surface
  std::vector<uint32_t> samples;
  std::vector<Vec3> centre_samples;  // centres of a deterministic subset of triangles, also scored  // deterministic subset of surface.points for scoring
};
AlignmentShape prepareAlignmentShape(SurfaceSample surface, size_t sample_count = 256);

struct RigidAlignment {
  Transform transform = kIdentityTransform;  // maps source coordinates onto target coordinates
  double rms = 0;           // symmetric sampled point-to-surface RMS after alignment (metres)
  int axis_rotation = -1;   // index into axisAlignedRotations(), -1 when principal axes + ICP won
  bool found = false;
};

// The 24 proper rotations whose matrices have one +-1 per row and column; index 0 is the identity.
const std::array<Matrix3, 24>& axisAlignedRotations();

// The rigid transform that best maps source onto target.
RigidAlignment alignRigid(const AlignmentShape& source, const AlignmentShape& target,
                          const RigidAlignmentOptions& options = {});

// Symmetric sampled point-to-surface RMS of `transform` (source -> target), metres: the sampled
// vertices and triangle centres of each side against the other's surface.
// Infinity as soon as the RMS is certain to exceed `bound` (candidates that cannot win).
double alignmentRms(const AlignmentShape& source, const AlignmentShape& target, const Transform& transform,
                    double bound = std::numeric_limits<double>::infinity());

Transform rigidTransform(const Matrix3& rotation, const Vec3& translation);

}  // namespace mepack
