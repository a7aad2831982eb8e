#include "assets/generator/shapes.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>
#include <vector>

#include "pipeline/mesh_geometry.h"

namespace mepack {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotations that take the canonical +Z axis of a part to another axis, written exactly so that
// quarter turns produce no -0 or 1e-17 noise.
const Transform kZToY = {1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1};  // z -> +y, y -> -z
const Transform kZToX = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1};  // z -> +x, x -> -z

Transform placed(const Transform& rotation, double x, double y, double z) {
  Transform t = rotation;
  t[12] = x;
  t[13] = y;
  t[14] = z;
  return t;
}

// Collects smooth patches (grids and fans of points with analytic normals) and turns them into
// a primitive according to the sharing and normal options. Each patch is oriented so that its
// geometric normals agree with the analytic ones, which is what makes the winding outward.
class Builder {
 public:
  explicit Builder(const ShapeOptions& options) : options_(options) {}

  // rows x cols points in row-major order; quads between neighbouring rows and columns, with
  // the last column (row) joined to the first when wrap_cols (wrap_rows).
  void grid(const std::vector<Vec3>& p, const std::vector<Vec3>& n, int rows, int cols, bool wrap_cols,
            bool wrap_rows = false) {
    uint32_t base = uint32_t(positions_.size());
    append(p, n);
    std::vector<uint32_t> tris;
    int row_quads = wrap_rows ? rows : rows - 1;
    int col_quads = wrap_cols ? cols : cols - 1;
    for (int r = 0; r < row_quads; ++r)
      for (int c = 0; c < col_quads; ++c) {
        uint32_t a = base + uint32_t(r * cols + c);
        uint32_t b = base + uint32_t(r * cols + (c + 1) % cols);
        uint32_t d = base + uint32_t(((r + 1) % rows) * cols + c);
        uint32_t e = base + uint32_t(((r + 1) % rows) * cols + (c + 1) % cols);
        tris.insert(tris.end(), {a, b, e, a, e, d});
      }
    addOriented(tris);
  }

  // Triangles from apex to consecutive points of a closed ring.
  void fan(const Vec3& apex, const Vec3& apex_normal, const std::vector<Vec3>& ring, const std::vector<Vec3>& ring_normals) {
    uint32_t base = uint32_t(positions_.size());
    append({apex}, {apex_normal});
    append(ring, ring_normals);
    std::vector<uint32_t> tris;
    uint32_t count = uint32_t(ring.size());
    for (uint32_t i = 0; i < count; ++i) tris.insert(tris.end(), {base, base + 1 + i, base + 1 + (i + 1) % count});
    addOriented(tris);
  }

  // A flat cap over a closed convex ring: a fan from its centroid.
  void disc(const std::vector<Vec3>& ring, const Vec3& normal) {
    Vec3 centre{0, 0, 0};
    for (const Vec3& p : ring) centre = add(centre, p);
    centre = scale(centre, 1.0 / double(ring.size()));
    fan(centre, normal, ring, std::vector<Vec3>(ring.size(), normal));
  }

  // A flat ring between two closed rings of equal size.
  void annulus(const std::vector<Vec3>& inner, const std::vector<Vec3>& outer, const Vec3& normal) {
    std::vector<Vec3> p = inner;
    p.insert(p.end(), outer.begin(), outer.end());
    grid(p, std::vector<Vec3>(p.size(), normal), 2, int(inner.size()), true);
  }

  // Explicit flat polygon (already triangulated by the caller through `tris`, local indices).
  void polygon(const std::vector<Vec3>& p, const Vec3& normal, const std::vector<uint32_t>& local_tris) {
    uint32_t base = uint32_t(positions_.size());
    append(p, std::vector<Vec3>(p.size(), normal));
    std::vector<uint32_t> tris;
    for (uint32_t i : local_tris) tris.push_back(base + i);
    addOriented(tris);
  }

  Primitive finish() const {
    Primitive out;
    if (options_.normals == ShapeNormals::Faceted) {
      // Triangle soup: three own vertices per triangle, each with the face normal.
      out.positions.reserve(indices_.size() * 3);
      out.normals.reserve(indices_.size() * 3);
      for (size_t t = 0; t < indices_.size(); t += 3) {
        const Vec3& a = positions_[indices_[t]];
        const Vec3& b = positions_[indices_[t + 1]];
        const Vec3& c = positions_[indices_[t + 2]];
        Vec3 n = normalized(cross(sub(b, a), sub(c, a)));
        for (const Vec3* q : {&a, &b, &c}) {
          for (int k = 0; k < 3; ++k) out.positions.push_back(float((*q)[k]) + 0.0f);
          for (int k = 0; k < 3; ++k) out.normals.push_back(float(n[k]));
          out.indices.push_back(uint32_t(out.indices.size()));
        }
      }
      return out;
    }
    if (options_.sharing == VertexSharing::SplitAtHardEdges) {
      for (size_t v = 0; v < positions_.size(); ++v)
        for (int k = 0; k < 3; ++k) out.positions.push_back(float(positions_[v][k]) + 0.0f);  // +0: no -0
      out.indices = indices_;
      if (options_.normals == ShapeNormals::Smooth)
        for (const Vec3& n : normals_) {
          Vec3 u = normalized(n);
          for (int k = 0; k < 3; ++k) out.normals.push_back(float(u[k]));
        }
      return out;
    }
    // Welded: one vertex per distinct float position, in order of first use.
    struct Key {
      uint32_t x, y, z;
      bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct KeyHash {
      size_t operator()(const Key& k) const { return (size_t(k.x) * 73856093u) ^ (size_t(k.y) * 19349663u) ^ (size_t(k.z) * 83492791u); }
    };
    std::unordered_map<Key, uint32_t, KeyHash> index_of;
    std::vector<uint32_t> remap(positions_.size());
    for (size_t v = 0; v < positions_.size(); ++v) {
      float f[3];
      uint32_t bits[3];
      for (int k = 0; k < 3; ++k) {
        f[k] = float(positions_[v][k]) + 0.0f;
        std::memcpy(&bits[k], &f[k], 4);
      }
      auto [it, inserted] = index_of.emplace(Key{bits[0], bits[1], bits[2]}, uint32_t(out.vertexCount()));
      if (inserted) out.positions.insert(out.positions.end(), f, f + 3);
      remap[v] = it->second;
    }
    out.indices.reserve(indices_.size());
    for (uint32_t i : indices_) out.indices.push_back(remap[i]);
    if (options_.normals == ShapeNormals::Smooth) {
      std::vector<Vec3> n = areaWeightedVertexNormals(out);
      for (const Vec3& u : n)
        for (int k = 0; k < 3; ++k) out.normals.push_back(float(u[k]));
    }
    return out;
  }

 private:
  void append(const std::vector<Vec3>& p, const std::vector<Vec3>& n) {
    positions_.insert(positions_.end(), p.begin(), p.end());
    normals_.insert(normals_.end(), n.begin(), n.end());
  }

  // Flips the whole patch when its geometric normals point against the analytic ones.
  void addOriented(std::vector<uint32_t>& tris) {
    double agreement = 0;
    for (size_t t = 0; t < tris.size(); t += 3) {
      const Vec3& a = positions_[tris[t]];
      Vec3 g = cross(sub(positions_[tris[t + 1]], a), sub(positions_[tris[t + 2]], a));
      Vec3 n = add(add(normals_[tris[t]], normals_[tris[t + 1]]), normals_[tris[t + 2]]);
      agreement += dot(g, n);
    }
    if (agreement < 0)
      for (size_t t = 0; t < tris.size(); t += 3) std::swap(tris[t + 1], tris[t + 2]);
    indices_.insert(indices_.end(), tris.begin(), tris.end());
  }

  ShapeOptions options_;
  std::vector<Vec3> positions_;
  std::vector<Vec3> normals_;
  std::vector<uint32_t> indices_;
};

// A frame along a path: centre, two section axes, tangent.
struct Frame {
  Vec3 centre, u, v, t;
};

std::vector<Frame> straightFrames(double length, int segments) {
  std::vector<Frame> frames;
  for (int i = 0; i <= segments; ++i)
    frames.push_back({{0, 0, length * double(i) / double(segments)}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  return frames;
}

// Start at the origin heading +Z, turn towards +X about (bend_radius, 0, 0).
std::vector<Frame> arcFrames(double bend_radius, double angle_degrees, int segments) {
  std::vector<Frame> frames;
  double angle = angle_degrees * kPi / 180.0;
  for (int i = 0; i <= segments; ++i) {
    double th = angle * double(i) / double(segments);
    double c = i == 0 ? 1.0 : std::cos(th), s = i == 0 ? 0.0 : std::sin(th);
    frames.push_back({{bend_radius - bend_radius * c, 0, bend_radius * s}, {c, 0, -s}, {0, 1, 0}, {s, 0, c}});
  }
  return frames;
}

double ringCos(int i, int n) { return std::cos(2.0 * kPi * double(i) / double(n)); }
double ringSin(int i, int n) { return std::sin(2.0 * kPi * double(i) / double(n)); }

std::vector<Vec3> circle(const Frame& f, double radius, int n) {
  std::vector<Vec3> ring;
  for (int i = 0; i < n; ++i) ring.push_back(add(f.centre, add(scale(f.u, radius * ringCos(i, n)), scale(f.v, radius * ringSin(i, n)))));
  return ring;
}

// Round tube surface along frames; normals point away from the axis, or towards it when inward.
void roundSurface(Builder& b, const std::vector<Frame>& frames, double radius, int n, bool inward) {
  std::vector<Vec3> p, nn;
  for (const Frame& f : frames)
    for (int i = 0; i < n; ++i) {
      Vec3 d = add(scale(f.u, ringCos(i, n)), scale(f.v, ringSin(i, n)));
      p.push_back(add(f.centre, scale(d, radius)));
      nn.push_back(inward ? scale(d, -1) : d);
    }
  b.grid(p, nn, int(frames.size()), n, true);
}

// A closed round solid (optionally hollow) swept along frames, with end caps.
void sweptRound(Builder& b, const std::vector<Frame>& frames, double outer, double inner, int n) {
  roundSurface(b, frames, outer, n, false);
  const Frame& first = frames.front();
  const Frame& last = frames.back();
  if (inner > 0) {
    roundSurface(b, frames, inner, n, true);
    b.annulus(circle(first, inner, n), circle(first, outer, n), scale(first.t, -1));
    b.annulus(circle(last, inner, n), circle(last, outer, n), last.t);
  } else {
    b.disc(circle(first, outer, n), scale(first.t, -1));
    b.disc(circle(last, outer, n), last.t);
  }
}

// Rectangle corners of a section, counter-clockwise about the tangent.
std::vector<Vec3> rectangle(const Frame& f, double w, double h) {
  const double xs[4] = {-w / 2, w / 2, w / 2, -w / 2};
  const double ys[4] = {-h / 2, -h / 2, h / 2, h / 2};
  std::vector<Vec3> corners;
  for (int k = 0; k < 4; ++k) corners.push_back(add(f.centre, add(scale(f.u, xs[k]), scale(f.v, ys[k]))));
  return corners;
}

// The four flat (or, along an arc, cylindrical) sides of a rectangular section swept on frames.
void rectangleSides(Builder& b, const std::vector<Frame>& frames, double w, double h, bool inward) {
  for (int side = 0; side < 4; ++side) {
    std::vector<Vec3> p, nn;
    for (const Frame& f : frames) {
      std::vector<Vec3> c = rectangle(f, w, h);
      // Side k runs from corner k to corner k+1; its outward normal is -v, +u, +v, -u.
      Vec3 out = side == 0 ? scale(f.v, -1) : side == 1 ? f.u : side == 2 ? f.v : scale(f.u, -1);
      if (inward) out = scale(out, -1);
      p.push_back(c[side]);
      p.push_back(c[(side + 1) % 4]);
      nn.push_back(out);
      nn.push_back(out);
    }
    b.grid(p, nn, int(frames.size()), 2, false);
  }
}

void sweptRectangle(Builder& b, const std::vector<Frame>& frames, double w, double h, double wall) {
  rectangleSides(b, frames, w, h, false);
  const Frame& first = frames.front();
  const Frame& last = frames.back();
  if (wall > 0 && wall * 2 < std::min(w, h)) {
    rectangleSides(b, frames, w - 2 * wall, h - 2 * wall, true);
    b.annulus(rectangle(first, w - 2 * wall, h - 2 * wall), rectangle(first, w, h), scale(first.t, -1));
    b.annulus(rectangle(last, w - 2 * wall, h - 2 * wall), rectangle(last, w, h), last.t);
  } else {
    // Two triangles per end rather than a fan: how exporters write a box face.
    b.polygon(rectangle(first, w, h), scale(first.t, -1), {0, 1, 2, 0, 2, 3});
    b.polygon(rectangle(last, w, h), last.t, {0, 1, 2, 0, 2, 3});
  }
}

int around(const ShapeOptions& o) { return std::max(3, o.segments_around); }
int along(const ShapeOptions& o) { return std::max(1, o.segments_along); }
int bend(const ShapeOptions& o) { return std::max(1, o.segments_bend); }

ShapeOptions withAround(ShapeOptions o, int n) {
  o.segments_around = n;
  return o;
}
ShapeOptions withAlong(ShapeOptions o, int n) {
  o.segments_along = n;
  return o;
}

}  // namespace

int smallSegments(int segments_around) { return std::max(6, segments_around / 2); }

void appendPrimitive(Primitive& target, const Primitive& part, const Transform& transform) {
  bool target_empty = target.positions.empty();
  bool keep_normals = target_empty ? !part.normals.empty() : (!target.normals.empty() && !part.normals.empty());
  if (!keep_normals) target.normals.clear();
  if (!target_empty || !part.uvs.empty() || !part.colors.empty()) {
    target.uvs.clear();  // generated shapes carry no uvs or colours; keep the arrays consistent
    target.colors.clear();
  }
  uint32_t base = uint32_t(target.vertexCount());
  bool identity = isIdentity(transform);
  for (size_t v = 0; v < part.vertexCount(); ++v) {
    std::array<double, 3> p = {part.positions[v * 3], part.positions[v * 3 + 1], part.positions[v * 3 + 2]};
    if (!identity) p = transformPoint(transform, p);
    for (int k = 0; k < 3; ++k) target.positions.push_back(float(p[k]) + 0.0f);
    if (keep_normals) {
      std::array<double, 3> n = {part.normals[v * 3], part.normals[v * 3 + 1], part.normals[v * 3 + 2]};
      if (!identity) n = transformDirection(transform, n);
      for (int k = 0; k < 3; ++k) target.normals.push_back(float(n[k]) + 0.0f);
    }
  }
  for (uint32_t i : part.indices) target.indices.push_back(base + i);
}

Primitive makeBox(const BoxShape& s, const ShapeOptions& o) {
  Builder b(o);
  Frame f{{0, 0, -s.size_z / 2}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  Frame g = f;
  g.centre = {0, 0, s.size_z / 2};
  sweptRectangle(b, {f, g}, s.size_x, s.size_y, 0);
  return b.finish();
}

Primitive makeSphere(const SphereShape& s, const ShapeOptions& o) {
  Builder b(o);
  int slices = around(o);
  int stacks = std::max(2, slices / 2);
  // Rings between the poles; latitude from +Y (pole) down to -Y.
  std::vector<Vec3> p, n;
  for (int k = 1; k < stacks; ++k) {
    double phi = kPi * double(k) / double(stacks);
    double y = std::cos(phi), r = std::sin(phi);
    for (int i = 0; i < slices; ++i) {
      Vec3 d = {r * ringCos(i, slices), y, -r * ringSin(i, slices)};
      n.push_back(d);
      p.push_back(scale(d, s.radius));
    }
  }
  if (stacks > 2) b.grid(p, n, stacks - 1, slices, true);
  std::vector<Vec3> top(p.begin(), p.begin() + slices), top_n(n.begin(), n.begin() + slices);
  std::vector<Vec3> bottom(p.end() - slices, p.end()), bottom_n(n.end() - slices, n.end());
  b.fan({0, s.radius, 0}, {0, 1, 0}, top, top_n);
  b.fan({0, -s.radius, 0}, {0, -1, 0}, bottom, bottom_n);
  return b.finish();
}

Primitive makeCone(const ConeShape& s, const ShapeOptions& o) {
  Builder b(o);
  int n = around(o);
  Frame base{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  std::vector<Vec3> ring = circle(base, s.radius, n), normals;
  double slant = std::hypot(s.radius, s.height);
  for (int i = 0; i < n; ++i) normals.push_back({s.height / slant * ringCos(i, n), s.height / slant * ringSin(i, n), s.radius / slant});
  b.fan({0, 0, s.height}, {0, 0, 1}, ring, normals);
  b.disc(ring, {0, 0, -1});
  return b.finish();
}

Primitive makeTorus(const TorusShape& s, const ShapeOptions& o) {
  Builder b(o);
  int major = std::max(3, s.major_segments), minor = std::max(3, s.minor_segments);
  // Rows go around the major circle, columns around the tube; both wrap.
  std::vector<Vec3> p, n;
  for (int j = 0; j < major; ++j) {
    Vec3 radial = {ringCos(j, major), ringSin(j, major), 0};
    for (int i = 0; i < minor; ++i) {
      Vec3 d = add(scale(radial, ringCos(i, minor)), Vec3{0, 0, ringSin(i, minor)});
      n.push_back(d);
      p.push_back(add(scale(radial, s.major_radius), scale(d, s.minor_radius)));
    }
  }
  b.grid(p, n, major, minor, true, true);
  return b.finish();
}

Primitive makePipe(const PipeShape& s, const ShapeOptions& o) {
  Builder b(o);
  sweptRound(b, straightFrames(s.length, along(o)), s.outer_radius, s.inner_radius < s.outer_radius ? s.inner_radius : 0,
             around(o));
  return b.finish();
}

Primitive makeElbow(const ElbowShape& s, const ShapeOptions& o) {
  Builder b(o);
  sweptRound(b, arcFrames(s.bend_radius, s.angle_degrees, bend(o)), s.outer_radius,
             s.inner_radius < s.outer_radius ? s.inner_radius : 0, around(o));
  return b.finish();
}

Primitive makeTee(const TeeShape& s, const ShapeOptions& o) {
  Primitive run = makePipe({s.run_radius, s.run_length, 0}, o);
  Primitive branch = makePipe({s.branch_radius, s.branch_length, 0}, o);
  appendPrimitive(run, branch, placed(kZToX, 0, 0, s.run_length / 2));
  return run;
}

Primitive makeReducer(const ReducerShape& s, const ShapeOptions& o) {
  Builder b(o);
  int n = around(o), l = along(o);
  bool straight = s.straight_length > 0 && 2 * s.straight_length < s.length;
  double z0 = straight ? s.straight_length : 0, z1 = straight ? s.length - s.straight_length : s.length;
  auto band = [&](double za, double zb, double ra, double rb) {
    std::vector<Vec3> p, nn;
    double dz = zb - za, dr = rb - ra, slant = std::hypot(dz, dr);
    for (int k = 0; k <= l; ++k) {
      double f = double(k) / double(l);
      double z = k == l ? zb : za + dz * f, r = k == l ? rb : ra + dr * f;
      for (int i = 0; i < n; ++i) {
        p.push_back({r * ringCos(i, n), r * ringSin(i, n), z});
        nn.push_back({dz / slant * ringCos(i, n), dz / slant * ringSin(i, n), -dr / slant});
      }
    }
    b.grid(p, nn, l + 1, n, true);
  };
  if (straight) band(0, z0, s.radius_start, s.radius_start);
  band(z0, z1, s.radius_start, s.radius_end);
  if (straight) band(z1, s.length, s.radius_end, s.radius_end);
  Frame first{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  Frame last{{0, 0, s.length}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  b.disc(circle(first, s.radius_start, n), {0, 0, -1});
  b.disc(circle(last, s.radius_end, n), {0, 0, 1});
  return b.finish();
}

Primitive makeFlange(const FlangeShape& s, const ShapeOptions& o) {
  Primitive flange = makePipe({s.outer_radius, s.thickness, s.inner_radius}, withAlong(o, 1));
  ShapeOptions hex = withAlong(withAround(o, 6), 1);
  Primitive bolt = makePipe({s.bolt_radius, s.thickness + 2 * s.bolt_protrusion, 0}, hex);
  for (int k = 0; k < s.bolt_count; ++k) {
    // Bolts sit between the flange's facet corners (half a step off), as drilled flanges do.
    double a = 2.0 * kPi * (double(k) + 0.5) / double(s.bolt_count);
    appendPrimitive(flange, bolt,
                    translation(s.bolt_circle_radius * std::cos(a), s.bolt_circle_radius * std::sin(a), -s.bolt_protrusion));
  }
  return flange;
}

Primitive makeValve(const ValveShape& s, const ShapeOptions& o) {
  double r = s.pipe_radius, L = s.face_to_face;
  int small = smallSegments(around(o));
  ShapeOptions one = withAlong(o, 1);
  ShapeOptions thin = withAround(one, small);
  double flange_t = std::max(0.1 * L, 0.01);
  // Body: a waist between two end flanges, and a bulb at the middle.
  Primitive valve;
  appendPrimitive(valve, makePipe({1.15 * r, L - 2 * flange_t + 0.002, 0}, one), translation(0, 0, flange_t - 0.001));
  Primitive end = makePipe({1.8 * r, flange_t, 0}, one);
  appendPrimitive(valve, end);
  appendPrimitive(valve, end, translation(0, 0, L - flange_t));
  appendPrimitive(valve, makeSphere({1.6 * r}, o), translation(0, 0, L / 2));
  double bonnet_top = std::max(1.6 * r + 0.02, 0.55 * s.stem_height);
  if (s.kind == ValveKind::Gate) {
    // Bonnet up +Y, stem, handwheel rim + two crossed spokes + hub.
    appendPrimitive(valve, makePipe({0.9 * r, bonnet_top, 0}, one), placed(kZToY, 0, 0, L / 2));
    appendPrimitive(valve, makePipe({std::max(0.12 * r, 0.004), s.stem_height - bonnet_top + 0.01, 0}, thin),
                    placed(kZToY, 0, bonnet_top - 0.005, L / 2));
    double hw = s.handwheel_radius, rim = std::max(0.07 * hw, 0.004);
    appendPrimitive(valve, makeTorus({hw, rim, around(o), small}, o), placed(kZToY, 0, s.stem_height, L / 2));
    appendPrimitive(valve, makeBox({2 * hw, rim, rim}, o), translation(0, s.stem_height, L / 2));
    appendPrimitive(valve, makeBox({rim, rim, 2 * hw}, o), translation(0, s.stem_height, L / 2));
    appendPrimitive(valve, makePipe({2.5 * rim, 3 * rim, 0}, thin), placed(kZToY, 0, s.stem_height - 1.5 * rim, L / 2));
  } else {
    // Ball valve: short neck, stem, lever along +X.
    appendPrimitive(valve, makePipe({0.6 * r, bonnet_top, 0}, one), placed(kZToY, 0, 0, L / 2));
    appendPrimitive(valve, makePipe({std::max(0.12 * r, 0.004), s.stem_height - bonnet_top + 0.01, 0}, thin),
                    placed(kZToY, 0, bonnet_top - 0.005, L / 2));
    double lever = s.handwheel_radius, t = std::max(0.1 * r, 0.005);
    appendPrimitive(valve, makeBox({lever, t, 3 * t}, o), translation(lever / 2 - 2 * t, s.stem_height, L / 2));
  }
  return valve;
}

Primitive makePump(const PumpShape& s, const ShapeOptions& o) {
  ShapeOptions one = withAlong(o, 1);
  double axis_y = s.base_thickness + std::max(s.motor_radius, s.volute_radius) * 1.1;
  double x_motor0 = -(s.motor_length + s.volute_width) / 2;
  double x_volute0 = x_motor0 + s.motor_length - 0.005;
  double base_x = s.motor_length + s.volute_width + 0.1;
  double base_z = 2.2 * std::max(s.motor_radius, s.volute_radius);
  Primitive pump = makeBox({base_x, s.base_thickness, base_z}, o);
  for (size_t v = 0; v < pump.vertexCount(); ++v) pump.positions[v * 3 + 1] += float(s.base_thickness / 2);
  // Pedestal between base and the rotating parts.
  appendPrimitive(pump, makeBox({s.motor_length * 0.8, axis_y - s.base_thickness, s.motor_radius}, o),
                  translation(x_motor0 + s.motor_length / 2, s.base_thickness + (axis_y - s.base_thickness) / 2 - 0.001, 0));
  appendPrimitive(pump, makePipe({s.motor_radius, s.motor_length, 0}, one), placed(kZToX, x_motor0, axis_y, 0));
  appendPrimitive(pump, makePipe({s.volute_radius, s.volute_width, 0}, one), placed(kZToX, x_volute0, axis_y, 0));
  double x_volute1 = x_volute0 + s.volute_width;
  double nozzle = 1.5 * s.nozzle_radius;
  // Suction along +X, discharge up +Y from the top of the volute; each ends in a flange.
  appendPrimitive(pump, makePipe({s.nozzle_radius, nozzle, 0}, one), placed(kZToX, x_volute1 - 0.005, axis_y, 0));
  appendPrimitive(pump, makePipe({1.7 * s.nozzle_radius, 0.2 * nozzle, 0}, one),
                  placed(kZToX, x_volute1 + nozzle - 0.2 * nozzle, axis_y, 0));
  double xd = x_volute0 + s.volute_width / 2;
  appendPrimitive(pump, makePipe({0.8 * s.nozzle_radius, s.volute_radius + nozzle, 0}, one), placed(kZToY, xd, axis_y, 0));
  appendPrimitive(pump, makePipe({1.4 * s.nozzle_radius, 0.2 * nozzle, 0}, one),
                  placed(kZToY, xd, axis_y + s.volute_radius + 0.8 * nozzle, 0));
  return pump;
}

Primitive makeDuct(const DuctShape& s, const ShapeOptions& o) {
  Builder b(o);
  sweptRectangle(b, straightFrames(s.length, along(o)), s.width, s.height, s.wall);
  return b.finish();
}

Primitive makeDuctBend(const DuctBendShape& s, const ShapeOptions& o) {
  Builder b(o);
  sweptRectangle(b, arcFrames(s.bend_radius, s.angle_degrees, bend(o)), s.width, s.height, s.wall);
  return b.finish();
}

Primitive makeCableTray(const CableTrayShape& s, const ShapeOptions& o) {
  Builder b(o);
  double w = s.width / 2, h = s.height, t = std::min(s.thickness, std::min(w, h) / 2);
  // The U section counter-clockwise seen from +Z: outer bottom, up the right side, down into
  // the channel, across the floor, up the left inner wall and back down the left side.
  const double xs[8] = {-w, w, w, w - t, w - t, -w + t, -w + t, -w};
  const double ys[8] = {0, 0, h, h, t, t, h, h};
  std::vector<Frame> frames = straightFrames(s.length, along(o));
  for (int side = 0; side < 8; ++side) {
    int next = (side + 1) % 8;
    Vec3 d = {xs[next] - xs[side], ys[next] - ys[side], 0};
    Vec3 out = normalized({d[1], -d[0], 0});  // right of the direction of travel: outside for a CCW outline
    std::vector<Vec3> p, n;
    for (const Frame& f : frames) {
      p.push_back({xs[side], ys[side], f.centre[2]});
      p.push_back({xs[next], ys[next], f.centre[2]});
      n.push_back(out);
      n.push_back(out);
    }
    b.grid(p, n, int(frames.size()), 2, false);
  }
  // End caps: the U as six triangles (bottom slab and two walls).
  const std::vector<uint32_t> u_tris = {0, 1, 4, 0, 4, 5, 1, 2, 3, 1, 3, 4, 0, 5, 6, 0, 6, 7};
  for (int end = 0; end < 2; ++end) {
    double z = end == 0 ? 0 : frames.back().centre[2];
    std::vector<Vec3> p;
    for (int k = 0; k < 8; ++k) p.push_back({xs[k], ys[k], z});
    b.polygon(p, {0, 0, end == 0 ? -1.0 : 1.0}, u_tris);
  }
  return b.finish();
}

Primitive makeLightFixture(const LightFixtureShape& s, const ShapeOptions& o) {
  Primitive fixture = makeBox({s.width, s.depth, s.length}, o);
  for (size_t v = 0; v < fixture.vertexCount(); ++v) fixture.positions[v * 3 + 1] += float(s.depth / 2);
  double dh = s.diffuser_depth + s.depth / 2;
  appendPrimitive(fixture, makeBox({s.width - 2 * s.rim, dh, s.length - 2 * s.rim}, o),
                  translation(0, -s.diffuser_depth + dh / 2, 0));
  return fixture;
}

Primitive makeHanger(const HangerShape& s, const ShapeOptions& o) {
  int n = around(o), small = smallSegments(n);
  double minor = s.ring_thickness / 2;
  Primitive hanger = makeTorus({s.pipe_radius + minor, minor, n, small}, o);
  double rod_start = s.pipe_radius + minor;  // inside the ring's tube, so the two parts overlap
  appendPrimitive(hanger, makePipe({s.rod_radius, s.rod_length + minor, 0}, withAround(o, small)),
                  placed(kZToY, 0, rod_start, 0));
  return hanger;
}

}  // namespace mepack
