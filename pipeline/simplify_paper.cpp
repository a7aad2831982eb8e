// The paper's improved QEM simplification as a collapse policy (section 4.2, Figure 5):
//   a), b) surfaces and associated vertices come from pipeline/surface_division.cpp; the engine
//          (pipeline/edge_collapse.cpp) collapses associated edges together;
//   c)     vertex classes from pipeline/vertex_classification.cpp exclude irreducible edges;
//   d)     h(v) = 0 at every vertex;
//   e), i) Delta, position and cost C of an edge (Eq. 4-8), recomputed around a collapse;
//   f)     the engine pops the cheapest edge;
//   g)     admit(): a surface whose accumulated error E would exceed its budget leaves the list;
//   h)     committed(): h(v) per Eq. 9, E += Delta, feature lines re-linked;
//   k)     the driver's target ratio, the similarity checkpoints (Eq. 3), or all budgets spent.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "pipeline/simplify_policies.h"
#include "pipeline/vertex_classification.h"
#include "pipeline/volume_quadric.h"

namespace mepack {
namespace {

class PaperPolicy : public CollapsePolicy {
 public:
  PaperPolicy(const PaperPolicyOptions& options, PaperPolicyReport* report) : options_(options), report_(report) {}

  void initialize(CollapseMesh& mesh) override {
    const SurfaceDivision& d = mesh.division();
    std::vector<Vec3> points(d.vertex_position.size());
    for (size_t v = 0; v < points.size(); ++v) points[v] = mesh.position(d.vertex_position[v]);
    // Classify on the triangles the engine kept (degenerate and duplicate ones are gone).
    SurfaceDivision alive;
    alive.surface_count = d.surface_count;
    alive.vertex_position = d.vertex_position;
    alive.position_count = d.position_count;
    for (uint32_t t = 0; t < d.triangle_surface.size(); ++t) {
      if (!mesh.triangleAlive(t)) continue;
      alive.triangles.insert(alive.triangles.end(), d.triangles.begin() + t * 3, d.triangles.begin() + t * 3 + 3);
      alive.triangle_surface.push_back(d.triangle_surface[t]);
      alive.triangle_primitive.push_back(d.triangle_primitive[t]);
    }
    VertexClassification c = classifyVertices(alive, points, options_.feature_angle_degrees);
    kind_ = std::move(c.position_kind);
    lines_ = std::move(c.lines);
    feature_neighbours_ = std::move(c.feature_neighbours);
    const uint32_t n = mesh.positionCount();
    history_.assign(n, 0.0);  // step d)
    quadric_.assign(n, Quadric{});
    quadric_valid_.assign(n, 0);

    // Budgets: the volume error of displacing each surface by the tolerance.
    budget_.assign(d.surface_count, 0.0);
    spent_.assign(d.surface_count, 0.0);
    surface_alive_.assign(d.surface_count, 1);
    alive_surfaces_ = d.surface_count;
    const double t = options_.tolerance;
    for (uint32_t tri = 0; tri < d.triangle_surface.size(); ++tri) {
      if (!mesh.triangleAlive(tri)) continue;
      const Vec3 &a = mesh.position(mesh.trianglePosition(tri, 0)), &b = mesh.position(mesh.trianglePosition(tri, 1)),
                 &c3 = mesh.position(mesh.trianglePosition(tri, 2));
      double area = 0.5 * length(cross(sub(b, a), sub(c3, a)));
      budget_[d.triangle_surface[tri]] += (area * t / 3) * (area * t / 3);
    }
    for (double& b : budget_) b *= options_.budget_scale;
    if (report_) {
      report_->surfaces = d.surface_count;
      for (uint32_t p = 0; p < n; ++p) {
        if (!mesh.positionAlive(p)) continue;
        if (kind_[p] == Reducibility::Reducible) ++report_->reducible;
        else if (kind_[p] == Reducibility::LaggingReducible) ++report_->lagging;
        else ++report_->irreducible;
      }
    }
  }

  bool evaluate(CollapseMesh& mesh, uint32_t a, uint32_t b, CollapseCandidate& out) override {
    if (!candidates(mesh, a, b, alternatives_)) return false;
    out = alternatives_[0];
    for (size_t i = 0; i < std::min(primary_, alternatives_.size()); ++i)
      if (alternatives_[i].cost < out.cost) out = alternatives_[i];
    return true;
  }

  void fallbacks(CollapseMesh& mesh, uint32_t a, uint32_t b, const CollapseCandidate& chosen, std::vector<CollapseCandidate>& out) override {
    out.clear();
    if (!options_.feature_slides && !options_.endpoint_lines) return;  // the paper: one choice per edge
    if (!candidates(mesh, a, b, alternatives_)) return;
    // The other primary choices by cost, then the last resorts in their order.
    const size_t primary = std::min(primary_, alternatives_.size());
    for (size_t i = 0; i < primary; ++i) {
      const CollapseCandidate& c = alternatives_[i];
      if (!(c.from == chosen.from && c.to == chosen.to && c.position == chosen.position)) out.push_back(c);
    }
    std::stable_sort(out.begin(), out.end(), [](const CollapseCandidate& x, const CollapseCandidate& y) { return x.cost < y.cost; });
    out.insert(out.end(), alternatives_.begin() + long(primary), alternatives_.end());
  }

  void alternatives(CollapseMesh& mesh, uint32_t a, uint32_t b, std::vector<CollapseCandidate>& out) override {
    out.clear();
    if (measured()) candidates(mesh, a, b, out);
  }

  bool measuresError() const override { return measured(); }
  double measuredCost(const CollapseCandidate& c) const override {
    return c.error + (options_.history_in_cost ? history_[c.from] + history_[c.to] : 0.0);  // Eq. 8 in metres
  }

  bool admit(CollapseMesh& mesh, const CollapseCandidate& c) override {
    if (options_.tolerance <= 0) return true;
    // Step g): each surface of the edge accumulates its own part of Delta (the edge collapses in
    // that surface and, associated, in the others); a surface over budget leaves the list.
    surfaceDeltas(mesh, c);
    for (const auto& [s, delta] : deltas_) {
      if (surface_alive_[s] && spent_[s] + delta > budget_[s]) {
        surface_alive_[s] = 0;
        --alive_surfaces_;
        if (report_) ++report_->surfaces_exhausted;
      }
      if (!surface_alive_[s]) return false;
    }
    return true;
  }

  void committed(CollapseMesh& mesh, const CollapseCandidate& c, const std::vector<uint32_t>& edge_surfaces) override {
    (void)edge_surfaces;  // deltas_ holds them with their shares, from admit()
    if (options_.tolerance > 0)
      for (const auto& [s, delta] : deltas_) spent_[s] += delta;
    // Eq. 9: the history of the new vertex is the largest collapse error it has been through.
    history_[c.to] = std::max({measured() ? c.error : c.delta, history_[c.from], history_[c.to]});
    if (options_.feature_slides) {
      // A corner that slid onto a neighbour makes that neighbour the corner; feature edges of
      // the vanished end now end at the survivor.
      if (kind_[c.from] == Reducibility::Irreducible && kind_[c.to] != Reducibility::Irreducible) {
        kind_[c.to] = Reducibility::Irreducible;
        for (uint32_t q : lines_[c.to]) addUnique(feature_neighbours_[c.to], q);
        lines_[c.to].clear();
      }
      for (uint32_t q : feature_neighbours_[c.from]) {
        if (q == c.to) continue;
        std::replace(feature_neighbours_[q].begin(), feature_neighbours_[q].end(), c.from, c.to);
        std::replace(lines_[q].begin(), lines_[q].end(), c.from, c.to);
        addUnique(feature_neighbours_[c.to], q);
      }
      std::vector<uint32_t>& f = feature_neighbours_[c.to];
      f.erase(std::remove(f.begin(), f.end(), c.from), f.end());
      std::sort(f.begin(), f.end());
      for (uint32_t q : f) {  // no duplicates after the replace
        std::vector<uint32_t>& g = feature_neighbours_[q];
        std::sort(g.begin(), g.end());
        g.erase(std::unique(g.begin(), g.end()), g.end());
      }
      feature_neighbours_[c.from].clear();
    }
    // A lagging vertex slid along its line: its line neighbours now continue through the survivor.
    for (uint32_t q : lines_[c.from]) {
      if (q == c.to) continue;
      std::replace(lines_[q].begin(), lines_[q].end(), c.from, c.to);
      if (kind_[c.to] == Reducibility::LaggingReducible &&
          std::find(lines_[c.to].begin(), lines_[c.to].end(), q) == lines_[c.to].end())
        lines_[c.to].push_back(q);
    }
    lines_[c.to].erase(std::remove(lines_[c.to].begin(), lines_[c.to].end(), c.from), lines_[c.to].end());
    lines_[c.from].clear();
    // Quadrics come from the current triangles (Eq. 4 over T(v)): the survivor's and its
    // neighbours' fans changed.
    quadric_valid_[c.to] = 0;
    mesh.neighbours(c.to, scratch_);
    for (uint32_t q : scratch_) quadric_valid_[q] = 0;
  }

  bool refreshNeighbourhood() const override { return true; }
  bool exhausted() const override { return options_.tolerance > 0 && alive_surfaces_ == 0; }

 private:
  // The candidate collapses of edge {a, b}, the paper's choice first (rules a-c, Eq. 5-7).
  // Beyond the paper, when collapses are ordered by measured error, both ends and the midpoint
  // are candidates too wherever the paper's rules let both ends move; the engine measures them
  // all and takes the one with the lowest measured cost.
  bool candidates(CollapseMesh& mesh, uint32_t a, uint32_t b, std::vector<CollapseCandidate>& out) {
    out.clear();
    primary_ = SIZE_MAX;
    const Reducibility ka = kind_[a], kb = kind_[b];
    // Beyond the paper (feature_slides): an irreducible end may still collapse onto a
    // neighbour along one of its feature edges, staying at that neighbour's position.
    const bool slide_a = slides(a, b), slide_b = slides(b, a);
    if (ka == Reducibility::Irreducible && kb == Reducibility::Irreducible && !slide_a && !slide_b) return false;  // rule a)
    const bool move_a = canMove(a, b) || slide_a, move_b = canMove(b, a) || slide_b;
    if (!move_a && !move_b) return false;
    if (options_.tolerance > 0) {
      mesh.edgeTriangles(a, b, scratch_);
      for (uint32_t t : scratch_)
        if (!surface_alive_[mesh.triangleSurface(t)]) return false;  // surface left the SurfaceList
    }
    const Quadric& qa = quadric(mesh, a);
    const Quadric& qb = quadric(mesh, b);
    const Vec3 pa = mesh.position(a);
    const Vec3 pb = mesh.position(b);
    const double wa = weight(ka), wb = weight(kb);
    Quadric q = qa.scaled(wa);
    q += qb.scaled(wb);  // Eq. 6: k1 Q1 + k2 Q2
    auto add = [&](uint32_t from, uint32_t to, const Vec3& position, double delta, double weight_sum) {
      CollapseCandidate c;
      c.from = from;
      c.to = to;
      c.position = position;
      c.delta = std::max(0.0, delta);
      // With measured ordering the cost is an estimate of the measured deviation (the engine
      // re-keys the entry once it has measured it): the root of the volume error per unit of
      // squared area, i.e. the S_p^2-weighted RMS height of the pyramids over T(v1) and T(v2).
      c.cost = measured() ? std::sqrt(weight_sum > 0 ? c.delta / weight_sum : 0.0) : c.delta;
      if (options_.history_in_cost) c.cost += history_[a] + history_[b];  // Eq. 8
      out.push_back(c);
    };
    if (slide_a || slide_b) {
      // A sliding corner stays where its feature neighbour is (no new position on a corner).
      // Ordinary moves first: on a tie (a flat boundary has no volume error either way) the corner stays.
      if (!slide_a && move_a) add(a, b, pb, q.evaluate(pb), q.weight());
      if (!slide_b && move_b) add(b, a, pa, q.evaluate(pa), q.weight());
      if (slide_a) add(a, b, pb, q.evaluate(pb), q.weight());
      if (slide_b) add(b, a, pa, q.evaluate(pa), q.weight());
    } else if (move_a && move_b) {
      // Rule c): both reducible. Ordinary ends take Eq. 7; a lagging end stays on its line, which
      // the edge is part of, so the position is sought along the edge.
      OptimalPosition o = (ka == Reducibility::Reducible && kb == Reducibility::Reducible) ? optimalPosition(q, pa, pb)
                                                                                        : bestOnSegment(q, pa, pb);
      const bool lagging = !(ka == Reducibility::Reducible && kb == Reducibility::Reducible);
      if (!(lagging && endpointLines())) add(b, a, o.position, o.error, q.weight());
      if (lagging && endpointLines()) {
        // Beyond the paper: a lagging end slides to the other end of its line segment, not to a
        // point in between (on a tessellated circle a point inside the chord cuts the rim by
        // more than dropping the vertex does); the cheaper direction wins.
        add(b, a, pa, q.evaluate(pa), q.weight());
        add(a, b, pb, q.evaluate(pb), q.weight());
        // Last resort when both ends fail the checks: the paper's point on the segment.
        if (!(o.position == pa) && !(o.position == pb)) {
          primary_ = out.size();
          add(b, a, o.position, o.error, q.weight());
        }
      }
      if (measured() && !(lagging && endpointLines())) {
        if (!(o.position == pa)) add(b, a, pa, q.evaluate(pa), q.weight());
        if (!(o.position == pb)) add(a, b, pb, q.evaluate(pb), q.weight());
        Vec3 mid = scale(add3(pa, pb), 0.5);
        if (!(o.position == mid)) add(b, a, mid, q.evaluate(mid), q.weight());
      }
    } else {
      // Rule b): the end that cannot move keeps its place (Eq. 5 when it is irreducible).
      const uint32_t from = move_a ? a : b, to = move_a ? b : a;
      const Vec3& p = mesh.position(to);
      if (kind_[to] == Reducibility::Irreducible) add(from, to, p, quadric(mesh, from).evaluate(p), quadric(mesh, from).weight());  // Eq. 5
      else add(from, to, p, q.evaluate(p), q.weight());  // Eq. 6 at v = to
    }
    return true;
  }

  static Vec3 add3(const Vec3& x, const Vec3& y) { return mepack::add(x, y); }

  bool measured() const { return options_.measured_order && options_.tolerance > 0; }
  static double weight(Reducibility k) { return k == Reducibility::LaggingReducible ? 2.0 : 1.0; }  // Eq. 6: k

  bool endpointLines() const { return options_.endpoint_lines; }

  bool slides(uint32_t p, uint32_t toward) const {
    return options_.feature_slides && kind_[p] == Reducibility::Irreducible &&
           std::binary_search(feature_neighbours_[p].begin(), feature_neighbours_[p].end(), toward);
  }
  static void addUnique(std::vector<uint32_t>& v, uint32_t x) {
    if (std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
  }

  bool canMove(uint32_t p, uint32_t toward) const {
    if (kind_[p] == Reducibility::Reducible) return true;
    if (kind_[p] == Reducibility::Irreducible) return false;
    return std::find(lines_[p].begin(), lines_[p].end(), toward) != lines_[p].end();
  }

  // Delta split by surface: each triangle of T(from) (and of T(to) unless `to` is irreducible,
  // Eq. 5) contributes its Eq. 4 term at the new position, weighted by k of its end (Eq. 6).
  // Only surfaces of the edge itself are kept (they are the ones the collapse happens in).
  void surfaceDeltas(CollapseMesh& mesh, const CollapseCandidate& c) {
    deltas_.clear();
    mesh.edgeTriangles(c.from, c.to, scratch_);
    for (uint32_t t : scratch_) {
      uint32_t s = mesh.triangleSurface(t);
      if (std::find_if(deltas_.begin(), deltas_.end(), [s](auto& d) { return d.first == s; }) == deltas_.end()) deltas_.push_back({s, 0.0});
    }
    const bool eq5 = kind_[c.to] == Reducibility::Irreducible;
    for (uint32_t end : {c.from, c.to}) {
      if (end == c.to && eq5) continue;
      const double k = eq5 ? 1.0 : weight(kind_[end]);
      for (uint32_t t : mesh.trianglesAround(end)) {
        uint32_t s = mesh.triangleSurface(t);
        auto it = std::find_if(deltas_.begin(), deltas_.end(), [s](auto& d) { return d.first == s; });
        if (it == deltas_.end()) continue;
        Quadric q = volumeQuadric(mesh.position(mesh.trianglePosition(t, 0)), mesh.position(mesh.trianglePosition(t, 1)),
                                  mesh.position(mesh.trianglePosition(t, 2)));
        it->second += k * std::max(0.0, q.evaluate(c.position));
      }
    }
  }

  const Quadric& quadric(CollapseMesh& mesh, uint32_t p) {
    if (!quadric_valid_[p]) {
      Quadric q;
      for (uint32_t t : mesh.trianglesAround(p))  // Eq. 4: sum over T(v)
        q += volumeQuadric(mesh.position(mesh.trianglePosition(t, 0)), mesh.position(mesh.trianglePosition(t, 1)),
                           mesh.position(mesh.trianglePosition(t, 2)));
      quadric_[p] = q;
      quadric_valid_[p] = 1;
    }
    return quadric_[p];
  }

  PaperPolicyOptions options_;
  PaperPolicyReport* report_;
  std::vector<Reducibility> kind_;
  std::vector<std::vector<uint32_t>> lines_;
  std::vector<std::vector<uint32_t>> feature_neighbours_;
  size_t primary_ = SIZE_MAX;  // candidates() output: the first primary_ are evaluate()'s choices
  std::vector<double> history_;
  std::vector<Quadric> quadric_;
  std::vector<uint8_t> quadric_valid_;
  std::vector<double> budget_, spent_;
  std::vector<uint8_t> surface_alive_;
  size_t alive_surfaces_ = 0;
  std::vector<uint32_t> scratch_;
  std::vector<std::pair<uint32_t, double>> deltas_;
  std::vector<CollapseCandidate> alternatives_;  // (surface, its share of Delta) of the last admit()
};

}  // namespace

std::unique_ptr<CollapsePolicy> makePaperPolicy(const PaperPolicyOptions& options, PaperPolicyReport* report) {
  return std::make_unique<PaperPolicy>(options, report);
}

}  // namespace mepack
