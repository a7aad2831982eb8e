// Straight segments that differ only in length (beyond the paper's rigid mapping).
//
// A pipe, duct or cable tray of one section cut to many lengths is, in its own frame, a prism:
// its surface is a cross-section extruded along an axis. Stretching a representative prism along
// its axis reproduces every other length exactly, so such segments can share one mesh through a
// node transform with a scale along the segment axis (glTF node TRS allows non-uniform scale, and
// normals follow through the normal matrix; for a prism the side normals are perpendicular to
// the axis and the cap normals along it, so they keep their directions under the stretch).
//
// This file finds the segment axis and the section of a mesh and builds the stretch; the
// instancing stage (pipeline/instance.cpp, InstanceOptions::stretch_segments) pairs segments of
// compatible sections, aligns the stretched representative onto each member with the rigid
// alignment and accepts only matches verified within its tolerance, as every other match.
#pragma once

#include <array>

#include "pipeline/mesh_geometry.h"
#include "pipeline/model.h"

namespace mepack {

struct SegmentAxis {
  bool found = false;
  int local_axis = -1;          // 0, 1, 2 when the axis is a coordinate axis of the mesh frame, else -1
  Vec3 direction = {0, 0, 1};   // unit, mesh coordinates
  double start = 0, end = 0;    // extent of the vertices along direction (mesh units)
  // Rotation-invariant features of the section (the vertices on the start plane, projected):
  // square roots of its two principal second moments about its centroid (descending), and its
  // largest distance from the centroid. Mesh units.
  std::array<double, 3> section = {0, 0, 0};
  double length() const { return end - start; }
};

// The segment axis of a mesh, if it looks like a prism: along the axis the vertices lie on a few
// planes (at most max_planes, within epsilon), and the start and end planes hold the same
// section (the same points, projected, within epsilon). Coordinate axes are tried first, then
// the principal axes of the surface; the first that fits is returned. Only a candidate test:
// whether a stretched copy really reproduces a member is decided by the stage's verification.
SegmentAxis findSegmentAxis(const Mesh& mesh, double epsilon = 1e-5, int max_planes = 4);

// Scale by `factor` along coordinate axis `axis` (0..2), keeping the plane at `origin` (along
// that axis) fixed.
Transform stretchAlongAxis(int axis, double origin, double factor);

// The mesh with `transform` applied to its positions (normals, when present, by the inverse
// transpose, renormalized).
Mesh transformedMesh(const Mesh& mesh, const Transform& transform);

}  // namespace mepack
