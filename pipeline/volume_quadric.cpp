#include "pipeline/volume_quadric.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace mepack {

double Quadric::evaluate(const Vec3& v) const {
  const double x = v[0], y = v[1], z = v[2];
  return q[0] * x * x + 2 * q[1] * x * y + 2 * q[2] * x * z + 2 * q[3] * x + q[4] * y * y + 2 * q[5] * y * z +
         2 * q[6] * y + q[7] * z * z + 2 * q[8] * z + q[9];
}

Quadric planeQuadric(const Vec3& n, const Vec3& point, double w) {
  const double a = n[0], b = n[1], c = n[2], d = -dot(n, point);
  Quadric r;
  r.q = {w * a * a, w * a * b, w * a * c, w * a * d, w * b * b, w * b * c, w * b * d, w * c * c, w * c * d, w * d * d};
  return r;
}

Quadric volumeQuadric(const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 n = cross(sub(b, a), sub(c, a));
  double twice_area = length(n);
  if (!(twice_area > 0)) return {};
  double area = 0.5 * twice_area;
  return planeQuadric(scale(n, 1.0 / twice_area), a, area * area / 9.0);  // Eq. 4: S_p^2 / 9
}

Quadric areaPlaneQuadric(const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 n = cross(sub(b, a), sub(c, a));
  double twice_area = length(n);
  if (!(twice_area > 0)) return {};
  return planeQuadric(scale(n, 1.0 / twice_area), a, 0.5 * twice_area);
}

OptimalPosition bestOnSegment(const Quadric& q, const Vec3& v1, const Vec3& v2) {
  // f(s) = (v1 + s d)^T Q (v1 + s d) is a quadratic in s; its minimiser on [0, 1], checked
  // against the endpoints and the midpoint (the paper's fallbacks) with a bias to endpoints.
  const Vec3 d = sub(v2, v1);
  const double f0 = q.evaluate(v1), f1 = q.evaluate(v2), fm = q.evaluate(scale(add(v1, v2), 0.5));
  // f(s) = f0 + 2 s b + s^2 a; recover a and b from three samples.
  const double a = 2 * (f1 + f0 - 2 * fm);
  const double b = (f1 - f0 - a) / 2;
  OptimalPosition best{v1, f0, false};
  const double tie = 1e-12 * std::max({std::fabs(f0), std::fabs(f1), 1e-300});
  if (f1 < best.error - tie) best = {v2, f1, false};
  auto consider = [&](double s) {
    if (!(s > 0 && s < 1)) return;
    Vec3 p = add(v1, scale(d, s));
    double f = q.evaluate(p);
    if (f < best.error - tie - 1e-9 * std::fabs(best.error)) best = {p, f, false};
  };
  if (a > 0) consider(-b / a);
  consider(0.5);
  best.error = std::max(best.error, 0.0);
  return best;
}

OptimalPosition optimalPosition(const Quadric& q, const Vec3& v1, const Vec3& v2) {
  Eigen::Matrix3d A;
  A << q.q[0], q.q[1], q.q[2], q.q[1], q.q[4], q.q[5], q.q[2], q.q[5], q.q[7];
  Eigen::Vector3d rhs(-q.q[3], -q.q[6], -q.q[8]);
  // Eq. 7 needs the 3x3 block invertible; we also require it well conditioned, since a nearly
  // singular block (a flat or cylindrical patch) throws the minimiser far along the flat direction.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(A);  // closed form for 3x3: much cheaper than the iterative solver
  const Eigen::Vector3d ev = eigen.eigenvalues();
  const double largest = std::fabs(ev(2));
  if (largest > 0 && ev(0) > 1e-8 * largest) {
    Eigen::Vector3d x = eigen.eigenvectors() * ((eigen.eigenvectors().transpose() * rhs).array() / ev.array()).matrix();
    Vec3 p{x(0), x(1), x(2)};
    // Accept only near the edge: farther away the quadric's local planes no longer describe the surface.
    Vec3 mid = scale(add(v1, v2), 0.5);
    double edge = length(sub(v2, v1));
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]) && length(sub(p, mid)) <= edge) {
      OptimalPosition r{p, std::max(q.evaluate(p), 0.0), true};
      OptimalPosition s = bestOnSegment(q, v1, v2);
      return s.error <= r.error ? s : r;
    }
  }
  return bestOnSegment(q, v1, v2);
}

}  // namespace mepack
