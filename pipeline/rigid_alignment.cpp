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
  shape.surface_tree = TriangleTree(surface.points, surface.triangles);
  size_t n = surface.points.size();
  size_t count = std::min(n, std::max<size_t>(1, sample_count));
  // Evenly strided subset: deterministic and spread over the whole vertex list.
  for (size_t k = 0; k < count && n > 0; ++k) shape.samples.push_back(uint32_t(k * n / count));
  size_t triangles = surface.triangles.size() / 3;
  size_t centres = std::min(triangles, std::max<size_t>(1, sample_count / 4));
  for (size_t k = 0; k < centres && triangles > 0; ++k) {
    const uint32_t* t = &surface.triangles[3 * (k * triangles / centres)];
    shape.centre_samples.push_back(
        scale(add(add(surface.points[t[0]], surface.points[t[1]]), surface.points[t[2]]), 1.0 / 3.0));
  }
  shape.surface = std::move(surface);
  return shape;
}

namespace {

// alignmentRms over the first `max_rounds` rounds of samples only (a quick ranking score).
// Infinity once certain that the RMS over *all* samples exceeds `full_bound` (a subset's sum of
// squares never exceeds the whole one's), or this subset's RMS exceeds `bound`.
double sampledRms(const AlignmentShape& source, const AlignmentShape& target, const Transform& transform, double bound,
                  size_t max_rounds, double full_bound = std::numeric_limits<double>::infinity());

size_t sampleCount(const AlignmentShape& source, const AlignmentShape& target) {
  return source.samples.size() + target.samples.size() + source.centre_samples.size() + target.centre_samples.size();
}

}  // namespace

double alignmentRms(const AlignmentShape& source, const AlignmentShape& target, const Transform& transform,
                    double bound) {
  return sampledRms(source, target, transform, bound, std::numeric_limits<size_t>::max());
}

namespace {

double sampledRms(const AlignmentShape& source, const AlignmentShape& target, const Transform& transform, double bound,
                  size_t max_rounds, double full_bound) {
  Transform inverse;
  if (!invert(transform, inverse)) return std::numeric_limits<double>::infinity();
  size_t rounds = std::min(max_rounds, std::max({source.samples.size(), target.samples.size(),
                                                  source.centre_samples.size(), target.centre_samples.size()}));
  size_t count = std::min(rounds, source.samples.size()) + std::min(rounds, target.samples.size()) +
                 std::min(rounds, source.centre_samples.size()) + std::min(rounds, target.centre_samples.size());
  if (count == 0) return std::numeric_limits<double>::infinity();
  // Every term is non-negative, so once the partial sum passes bound^2 x count the RMS will too.
  double limit = std::min(bound * bound * double(count), full_bound * full_bound * double(sampleCount(source, target)));
  double sum = 0;
  auto distance2 = [](const AlignmentShape& to, const Vec3& q) {
    if (to.surface_tree.empty()) {  // no triangles (points only): nearest vertex
      double d2 = 0;
      to.tree.nearest(q, &d2);
      return d2;
    }
    double d = to.surface_tree.distance(q);
    return d * d;
  };
  // Round robin over the four sample lists, so that a wrong candidate shows early.
  for (size_t k = 0; k < rounds; ++k) {
    if (k < source.samples.size()) sum += distance2(target, transformPoint(transform, source.surface.points[source.samples[k]]));
    if (k < target.samples.size()) sum += distance2(source, transformPoint(inverse, target.surface.points[target.samples[k]]));
    if (k < source.centre_samples.size()) sum += distance2(target, transformPoint(transform, source.centre_samples[k]));
    if (k < target.centre_samples.size()) sum += distance2(source, transformPoint(inverse, target.centre_samples[k]));
    if (sum > limit) return std::numeric_limits<double>::infinity();
  }
  return std::sqrt(sum / double(count));
}

// The point of `to`'s surface closest to q (to_surface), else its nearest vertex.
bool closestOn(const AlignmentShape& to, const Vec3& q, bool to_surface, Vec3* out) {
  if (to_surface && !to.surface_tree.empty()) {
    uint32_t triangle = 0;
    return std::isfinite(to.surface_tree.closest(q, out, &triangle));
  }
  int64_t j = to.tree.nearest(q);
  if (j < 0) return false;
  *out = to.surface.points[size_t(j)];
  return true;
}

// ICP with symmetric point-to-surface correspondences, Kabsch's SVD for each update.
// The first iterations pair each sample with the other side's nearest vertex (cheap: a k-d
// tree); the last `surface_iterations` with the closest point of its surface (a triangle tree),
// which removes the half-segment pull of differently tessellated copies.
Transform refineIcp(const AlignmentShape& source, const AlignmentShape& target, Transform transform, int iterations,
                    int surface_iterations) {
  for (int it = 0; it < iterations; ++it) {
    bool to_surface = it >= iterations - surface_iterations;
    Transform inverse;
    if (!invert(transform, inverse)) break;
    std::vector<std::pair<Vec3, Vec3>> pairs;  // (source point, target point)
    pairs.reserve(source.samples.size() + target.samples.size());
    for (uint32_t i : source.samples) {
      const Vec3& p = source.surface.points[i];
      Vec3 q;
      if (closestOn(target, transformPoint(transform, p), to_surface, &q)) pairs.push_back({p, q});
    }
    for (uint32_t i : target.samples) {
      const Vec3& q = target.surface.points[i];
      Vec3 p;
      if (closestOn(source, transformPoint(inverse, q), to_surface, &p)) pairs.push_back({p, q});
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
    if (change < 1e-12) {
      if (to_surface || surface_iterations <= 0) break;
      it = std::max(it, iterations - surface_iterations - 1);  // converged on vertices: to the surface phase
    }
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
  // No candidate above max_rms can be of use: it is pruned as soon as that is certain.
  double hard = options.max_rms;
  auto consider = [&](const Transform& t, int axis_index) {
    double rms = alignmentRms(source, target, t, std::min(best.rms, hard));
    if (rms < best.rms) {
      best.rms = rms;
      best.transform = t;
      best.axis_rotation = axis_index;
      best.found = true;
    }
  };

  // Candidates are ranked by a quick score on a few samples and then scored in that order: the
  // bound of the best so far stops the losers after a few samples each.
  const size_t kQuickRounds = 8;
  // drop_hopeless: candidates certain to exceed max_rms are left out (not for ICP starts, which
  // ICP may still bring within it).
  auto ranked = [&](std::vector<std::pair<Transform, int>> candidates, bool drop_hopeless) {
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<std::pair<double, size_t>> order(candidates.size());
    for (size_t i = 0; i < candidates.size(); ++i)
      order[i] = {sampledRms(source, target, candidates[i].first, inf, kQuickRounds, drop_hopeless ? hard : inf), i};
    std::sort(order.begin(), order.end());
    std::vector<std::pair<Transform, int>> out;
    for (const auto& [score, i] : order)
      if (std::isfinite(score) || !drop_hopeless) out.push_back(candidates[i]);
    return out;
  };

  if (options.axis_rotations) {
    const auto& rotations = axisAlignedRotations();
    std::vector<std::pair<Transform, int>> candidates;
    for (size_t r = 0; r < rotations.size(); ++r) {
      // A box turned by an axis rotation is the turned box, so extents and centres map exactly.
      Vec3 ext = rotate3(rotations[r], src_ext);
      bool fits = true;
      for (int k = 0; k < 3; ++k)
        if (std::fabs(std::fabs(ext[k]) - tgt_ext[k]) > options.extent_tolerance * largest) fits = false;
      if (fits) candidates.push_back({rigidTransform(rotations[r], sub(tgt_centre, rotate3(rotations[r], src_centre))), int(r)});
    }
    // Ranked best first, so the first candidate within good_enough_rms ends the search: the
    // other rotations of a symmetric part (a pipe has eight) would score the same.
    for (const auto& [t, r] : ranked(std::move(candidates), true)) {
      consider(t, r);
      if (best.rms <= options.good_enough_rms) break;
    }
    // The best rotation again with the translation between the area centroids: the box centres
    // follow the extreme vertices, so a copy with vertex noise is better placed by the centroid
    // (an area integral, which also ignores how flat faces are tessellated).
    if (best.found && best.rms > options.good_enough_rms * 1e-3) {
      const Matrix3& r = rotations[size_t(best.axis_rotation)];
      int index = best.axis_rotation;
      consider(rigidTransform(r, sub(target.moments.centroid, rotate3(r, source.moments.centroid))), index);
    }
    if (best.found && best.rms <= options.good_enough_rms) return best;
  }

  // An axis-aligned copy within the accepted RMS is taken as it is: ICP cannot do better than
  // the box or centroid translation for it and could slide a long prism along itself.
  if (best.found && best.rms <= options.axis_accept_rms) return best;
  if (options.arbitrary_rotations) {
    // Principal axes: R maps source axis k onto +-target axis k; proper rotations only.
    const SurfaceMoments& ms = source.moments;
    const SurfaceMoments& mt = target.moments;
    std::vector<std::pair<Transform, int>> starts;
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
      starts.push_back({rigidTransform(r, sub(mt.centroid, rotate3(r, ms.centroid))), -1});
    }
    // The best axis-aligned candidate, if any, is refined too (a nearly orthogonal copy).
    if (best.found) starts.push_back({best.transform, best.axis_rotation});
    // The start itself first: the moments are area integrals, so for a copy tessellated
    // otherwise it is already right, and nearest-vertex ICP may pull it off. ICP refines the
    // two best-ranked starts only (a wrong sign choice is far off and stays so).
    std::vector<std::pair<Transform, int>> order = ranked(std::move(starts), false);
    for (size_t i = 0; i < order.size(); ++i) {
      consider(order[i].first, -1);
      if (best.rms <= options.good_enough_rms) break;
      if (i >= 2) continue;
      consider(refineIcp(source, target, order[i].first, options.icp_iterations, options.icp_surface_iterations), -1);
      if (best.rms <= options.good_enough_rms) break;  // the remaining starts cannot matter
    }
  }
  return best;
}

}  // namespace mepack
