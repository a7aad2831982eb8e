// Classic Garland-Heckbert QEM ("Surface Simplification Using Quadric Error Metrics",
// SIGGRAPH 1997) as a collapse policy: the paper's "original algorithm", kept as an ablation
// baseline. Each vertex starts with the sum of the area-weighted plane quadrics of its triangles
// plus, for every boundary edge, a plane through the edge perpendicular to its triangle
// (weighted strongly, GH section 5); a collapse adds the two quadrics and places the vertex at
// their minimiser. It works on the index mesh as given: vertices split at normal or uv seams are
// separate and can move apart (the holes and overhangs of the paper's Figure 3).
#include <algorithm>

#include "pipeline/simplify_policies.h"
#include "pipeline/volume_quadric.h"

namespace mepack {
namespace {

constexpr double kBoundaryWeight = 10.0;

class ClassicPolicy : public CollapsePolicy {
 public:
  void initialize(CollapseMesh& mesh) override {
    const uint32_t n = mesh.positionCount();
    quadric_.assign(n, Quadric{});
    const size_t triangle_count = mesh.division().triangle_surface.size();
    std::vector<std::pair<uint64_t, uint32_t>> edges;
    for (uint32_t t = 0; t < triangle_count; ++t) {
      if (!mesh.triangleAlive(t)) continue;
      uint32_t p[3] = {mesh.trianglePosition(t, 0), mesh.trianglePosition(t, 1), mesh.trianglePosition(t, 2)};
      Quadric q = areaPlaneQuadric(mesh.position(p[0]), mesh.position(p[1]), mesh.position(p[2]));
      for (uint32_t v : p) quadric_[v] += q;
      for (int k = 0; k < 3; ++k) {
        uint32_t a = std::min(p[k], p[(k + 1) % 3]), b = std::max(p[k], p[(k + 1) % 3]);
        edges.push_back({(uint64_t(a) << 32) | b, t});
      }
    }
    std::sort(edges.begin(), edges.end());
    for (size_t i = 0; i < edges.size();) {
      size_t j = i;
      while (j < edges.size() && edges[j].first == edges[i].first) ++j;
      if (j - i == 1) {  // boundary edge: penalty plane perpendicular to the triangle
        uint32_t t = edges[i].second;
        uint32_t a = uint32_t(edges[i].first >> 32), b = uint32_t(edges[i].first & 0xffffffffu);
        Vec3 pa = mesh.position(a), pb = mesh.position(b);
        Vec3 n = normalized(cross(sub(mesh.position(mesh.trianglePosition(t, 1)), mesh.position(mesh.trianglePosition(t, 0))),
                                  sub(mesh.position(mesh.trianglePosition(t, 2)), mesh.position(mesh.trianglePosition(t, 0)))));
        Vec3 e = sub(pb, pa);
        Vec3 side = normalized(cross(e, n));
        if (dot(side, side) > 0) {
          Quadric q = planeQuadric(side, pa, kBoundaryWeight * dot(e, e));
          quadric_[a] += q;
          quadric_[b] += q;
        }
      }
      i = j;
    }
  }

  bool evaluate(CollapseMesh& mesh, uint32_t a, uint32_t b, CollapseCandidate& out) override {
    Quadric q = quadric_[a];
    q += quadric_[b];
    OptimalPosition o = optimalPosition(q, mesh.position(a), mesh.position(b));
    out.from = b;
    out.to = a;
    out.position = o.position;
    out.delta = o.error;
    out.cost = o.error;
    return true;
  }

  bool admit(CollapseMesh&, const CollapseCandidate&) override { return true; }

  void committed(CollapseMesh&, const CollapseCandidate& c, const std::vector<uint32_t>&) override {
    quadric_[c.to] += quadric_[c.from];
  }

  bool refreshNeighbourhood() const override { return false; }

 private:
  std::vector<Quadric> quadric_;
};

}  // namespace

std::unique_ptr<CollapsePolicy> makeClassicPolicy() { return std::make_unique<ClassicPolicy>(); }

}  // namespace mepack
