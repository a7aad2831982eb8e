#include "pipeline/rigid_alignment.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace mepack {

namespace {

Vec3 rotate3(const Matrix3& r, const Vec3& v) {
  return {r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
          r[6] * v[0] + r[7] * v[1] + r[8] * v[2]};
}

std::array<Matrix3, 24> makeAxisRotations() {
  std::array<Matrix3, 24> out{};
  size_t count = 0;
  // Identity first so that symmetric shapes (many equally good rotations) keep their own frame.
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& perm : perms)
    for (int signs = 0; signs < 8; ++signs) {
      Matrix3 m{};
      for (int row = 0; row < 3; ++row) m[row * 3 + perm[row]] = (signs >> row) & 1 ? -1.0 : 1.0;
      double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                   m[2] * (m[3] * m[7] - m[4] * m[6]);
      if (det > 0 && count < out.size()) out[count++] = m;
    }
  return out;
}

}  // namespace

const std::array<Matrix3, 24>& axisAlignedRotations() {
  static const std::array<Matrix3, 24> rotations = makeAxisRotations();
  return rotations;
}

Transform rigidTransform(const Matrix3& r, const Vec3& t) {
  return {r[0], r[3], r[6], 0, r[1], r[4], r[7], 0, r[2], r[5], r[8], 0, t[0], t[1], t[2], 1};
}

SurfaceMoments surfaceMoments(const SurfaceSample& s) {
  SurfaceMoments m;
  double area_sum = 0;
  Vec3 centroid = {0, 0, 0};
  for (size_t t = 0; t + 2 < s.triangles.size(); t += 3) {
    const Vec3& a = s.points[s.triangles[t]];
    const Vec3& b = s.points[s.triangles[t + 1]];
    const Vec3& c = s.points[s.triangles[t + 2]];
    double area = 0.5 * length(cross(sub(b, a), sub(c, a)));
    centroid = add(centroid, scale(add(add(a, b), c), area / 3.0));
    area_sum += area;
  }
  if (!(area_sum > 0)) {
    // No area: fall back to the vertex mean so that points-only input still has a centre.
    for (const Vec3& p : s.points) centroid = add(centroid, p);
    m.centroid = s.points.empty() ? Vec3{0, 0, 0} : scale(centroid, 1.0 / double(s.points.size()));
    m.axes = {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};
    return m;
  }
  m.centroid = scale(centroid, 1.0 / area_sum);
  // Exact second moment of a triangle about the origin: A/12 (a a' + b b' + c c' + s s'), s = a + b + c.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t t = 0; t + 2 < s.triangles.size(); t += 3) {
    Eigen::Vector3d v[3];
    for (int k = 0; k < 3; ++k) {
      Vec3 p = sub(s.points[s.triangles[t + k]], m.centroid);
      v[k] = Eigen::Vector3d(p[0], p[1], p[2]);
    }
    double area = 0.5 * (v[1] - v[0]).cross(v[2] - v[0]).norm();
    Eigen::Vector3d sum = v[0] + v[1] + v[2];
    cov += (area / 12.0) * (v[0] * v[0].transpose() + v[1] * v[1].transpose() + v[2] * v[2].transpose() +
                            sum * sum.transpose());
  }
  cov /= area_sum;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  for (int k = 0; k < 3; ++k) {
    int e = 2 - k;  // Eigen sorts ascending
    m.eigenvalues[k] = std::max(0.0, solver.eigenvalues()[e]);
    Eigen::Vector3d axis = solver.eigenvectors().col(e);
    m.axes[k] = {axis[0], axis[1], axis[2]};
  }
  // A right-handed frame, so that candidate rotations built from two frames are proper.
  m.axes[2] = cross(m.axes[0], m.axes[1]);
  return m;
}

AlignmentShape prepareAlignmentShape(SurfaceSample surface, size_t sample_count) {
  AlignmentShape shape;
  for (size_t i = 0; i < surface.points.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      shape.aabb_min[k] = i == 0 ? surface.points[i][k] : std::min(shape.aabb_min[k], surface.points[i][k]);
      shape.aabb_max[k] = i == 0 ? surface.points[i][k] : std::max(shape.aabb_max[k], surface.points[i][k]);
    }
  shape.moments = surfaceMoments(surface);
  shape.tree = PointKdTree(surface.points);
  size_t n = surface.points.size();
  size_t count = std::min(n, std::max<size_t>(1, sample_count));
  // Evenly strided subset: deterministic and spread over the whole vertex list.
  for (size_t k = 0; k < count && n > 0; ++k) shape.samples.push_back(uint32_t(k * n / count));
  shape.surface = std::move(surface);
  return shape;
}

double alignmentRms(const AlignmentShape& source, const AlignmentShape& target, const Transform& transform) {
  Transform inverse;
  if (!invert(transform, inverse)) return std::numeric_limits<double>::infinity();
  double sum = 0;
  size_t count = 0;
  for (uint32_t i : source.samples) {
    double d2 = 0;
    target.tree.nearest(transformPoint(transform, source.surface.points[i]), &d2);
    sum += d2;
    ++count;
  }
  for (uint32_t i : target.samples) {
    double d2 = 0;
    source.tree.nearest(transformPoint(inverse, target.surface.points[i]), &d2);
    sum += d2;
    ++count;
  }
  return count ? std::sqrt(sum / double(count)) : std::numeric_limits<double>::infinity();
}

namespace {

// Point-to-point ICP with symmetric correspondences, Kabsch's SVD for each update.
Transform refineIcp(const AlignmentShape& source, const AlignmentShape& target, Transform transform, int iterations) {
  for (int it = 0; it < iterations; ++it) {
    Transform inverse;
    if (!invert(transform, inverse)) break;
    std::vector<std::pair<Vec3, Vec3>> pairs;  // (source point, target point)
    pairs.reserve(source.samples.size() + target.samples.size());
    for (uint32_t i : source.samples) {
      const Vec3& p = source.surface.points[i];
      int64_t j = target.tree.nearest(transformPoint(transform, p));
      if (j >= 0) pairs.push_back({p, target.surface.points[size_t(j)]});
    }
    for (uint32_t i : target.samples) {
      const Vec3& q = target.surface.points[i];
      int64_t j = source.tree.nearest(transformPoint(inverse, q));
      if (j >= 0) pairs.push_back({source.surface.points[size_t(j)], q});
    }
    if (pairs.size() < 3) break;
    Eigen::Vector3d pc = Eigen::Vector3d::Zero(), qc = Eigen::Vector3d::Zero();
    for (const auto& [p, q] : pairs) {
      pc += Eigen::Vector3d(p[0], p[1], p[2]);
      qc += Eigen::Vector3d(q[0], q[1], q[2]);
    }
    pc /= double(pairs.size());
    qc /= double(pairs.size());
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    for (const auto& [p, q] : pairs)
      h += (Eigen::Vector3d(p[0], p[1], p[2]) - pc) * (Eigen::Vector3d(q[0], q[1], q[2]) - qc).transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
    Eigen::Vector3d t = qc - r * pc;
    Matrix3 rm = {r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2)};
    Transform next = rigidTransform(rm, {t[0], t[1], t[2]});
    double change = 0;
    for (int k = 0; k < 16; ++k) change = std::max(change, std::fabs(next[k] - transform[k]));
    transform = next;
    if (change < 1e-12) break;
  }
  return transform;
}

}  // namespace

RigidAlignment alignRigid(const AlignmentShape& source, const AlignmentShape& target, const RigidAlignmentOptions& options) {
  RigidAlignment best;
  best.rms = std::numeric_limits<double>::infinity();
  if (source.surface.points.empty() || target.surface.points.empty()) return best;
  Vec3 src_centre = scale(add(source.aabb_min, source.aabb_max), 0.5);
  Vec3 tgt_centre = scale(add(target.aabb_min, target.aabb_max), 0.5);
  Vec3 src_ext = sub(source.aabb_max, source.aabb_min);
  Vec3 tgt_ext = sub(target.aabb_max, target.aabb_min);
  double largest = std::max({src_ext[0], src_ext[1], src_ext[2], tgt_ext[0], tgt_ext[1], tgt_ext[2]});
  auto consider = [&](const Transform& t, int axis_index) {
    double rms = alignmentRms(source, target, t);
    if (rms < best.rms) {
      best.rms = rms;
      best.transform = t;
      best.axis_rotation = axis_index;
      best.found = true;
    }
  };

  if (options.axis_rotations) {
    const auto& rotations = axisAlignedRotations();
    for (size_t r = 0; r < rotations.size(); ++r) {
      // A box turned by an axis rotation is the turned box, so extents and centres map exactly.
      Vec3 ext = rotate3(rotations[r], src_ext);
      bool fits = true;
      for (int k = 0; k < 3; ++k)
        if (std::fabs(std::fabs(ext[k]) - tgt_ext[k]) > options.extent_tolerance * largest) fits = false;
      if (!fits) continue;
      consider(rigidTransform(rotations[r], sub(tgt_centre, rotate3(rotations[r], src_centre))), int(r));
      if (best.rms <= options.good_enough_rms * 1e-3) break;  // exact: nothing can do better
    }
    if (best.found && best.rms <= options.good_enough_rms) return best;
  }

  if (options.arbitrary_rotations) {
    // Principal axes: R maps source axis k onto +-target axis k; proper rotations only.
    const SurfaceMoments& ms = source.moments;
    const SurfaceMoments& mt = target.moments;
    std::vector<Transform> starts;
    for (int signs = 0; signs < 4; ++signs) {
      double s0 = signs & 1 ? -1.0 : 1.0, s1 = signs & 2 ? -1.0 : 1.0, s2 = s0 * s1;
      double s[3] = {s0, s1, s2};
      Matrix3 r{};
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) {
          double v = 0;
          for (int k = 0; k < 3; ++k) v += s[k] * mt.axes[k][row] * ms.axes[k][col];
          r[row * 3 + col] = v;
        }
      starts.push_back(rigidTransform(r, sub(mt.centroid, rotate3(r, ms.centroid))));
    }
    // The best axis-aligned candidate, if any, is refined too (a nearly orthogonal copy).
    if (best.found) starts.push_back(best.transform);
    for (const Transform& start : starts) consider(refineIcp(source, target, start, options.icp_iterations), -1);
  }
  return best;
}

}  // namespace mepack
