#include "pipeline/instance.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include <Eigen/Dense>

#include "pipeline/instance_geometry.h"
#include "pipeline/instance_parts.h"
#include "pipeline/instance_stretch.h"
#include "pipeline/kdtree.h"
#include "pipeline/parallel.h"

namespace mepack {

const char* instanceModeName(InstanceMode mode) { return mode == InstanceMode::Paper ? "paper" : "full"; }

bool parseInstanceMode(const std::string& text, InstanceMode* mode) {
  if (text == "paper") *mode = InstanceMode::Paper;
  else if (text == "full") *mode = InstanceMode::Full;
  else return false;
  return true;
}

nlohmann::json instanceStatsJson(const InstanceStats& s) {
  nlohmann::json classes = nlohmann::json::array();
  for (const InstanceClass& c : s.classes)
    classes.push_back({{"name", c.name},
                       {"mesh", c.mesh},
                       {"meshes", c.meshes},
                       {"components", c.components},
                       {"triangles", c.triangles},
                       {"triangles_saved", c.triangles_saved},
                       {"exact", c.exact},
                       {"similar", c.similar},
                       {"rotated", c.rotated},
                       {"material_variants", c.material_variants},
                       {"stretched", c.stretched},
                       {"min_similarity", c.min_similarity},
                       {"max_deviation_m", c.max_deviation}});
  auto ratio = [](size_t after, size_t before) { return before ? double(after) / double(before) : 1.0; };
  return {{"components", s.components},
          {"components_with_geometry", s.components_with_geometry},
          {"unique_meshes", {{"before", s.unique_meshes_before}, {"after", s.unique_meshes_after},
                             {"ratio", ratio(s.unique_meshes_after, s.unique_meshes_before)}}},
          {"unique_geometries", {{"before", s.unique_geometries_before}, {"after", s.unique_geometries_after},
                                 {"ratio", ratio(s.unique_geometries_after, s.unique_geometries_before)},
                                 {"per_component", ratio(s.unique_geometries_after, s.components_with_geometry)}}},
          {"material_variants", s.material_variants},
          {"stored_triangles", {{"before", s.stored_triangles_before}, {"after", s.stored_triangles_after},
                                {"ratio", ratio(s.stored_triangles_after, s.stored_triangles_before)}}},
          {"stored_vertices", {{"before", s.stored_vertices_before}, {"after", s.stored_vertices_after}}},
          {"geometry_bytes", {{"before", s.bytes_before}, {"after", s.bytes_after},
                              {"ratio", ratio(s.bytes_after, s.bytes_before)}}},
          {"source_shared_components", s.source_shared_components},
          {"exact_matches", s.exact_matches},
          {"similar_matches", s.similar_matches},
          {"rotated_matches", s.rotated_matches},
          {"stretched_matches", s.stretched_matches},
          {"shared_parts", {{"meshes_split", s.part_meshes_split}, {"parts", s.shared_parts}, {"copies", s.part_copies},
                            {"triangles_shared", s.part_triangles_shared}}},
          {"rejected_by_similarity", s.rejected_by_similarity},
          {"rejected_by_verification", s.rejected_by_verification},
          {"rejected_by_orientation", s.rejected_by_orientation},
          {"buckets", s.buckets},
          {"comparisons", s.comparisons},
          {"max_deviation_m", s.max_deviation},
          {"seconds", s.seconds},
          {"classes_total", s.classes_total},
          {"classes", std::move(classes)}};
}

double maxStretch(const Transform& t) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = t[c * 4 + r];
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m);
  return svd.singularValues()(0);
}

namespace {

std::vector<Vec3> primitivePoints(const Primitive& p, const Transform& t) {
  std::vector<Vec3> points(p.vertexCount());
  for (size_t v = 0; v < points.size(); ++v) points[v] = transformPoint(t, vertexPosition(p, v));
  return points;
}

// Largest distance from the vertices and triangle centres of `from` to the surface `to`.
double oneWayDeviation(const std::vector<Vec3>& from, const std::vector<uint32_t>& indices, const TriangleTree& to,
                       double stop_above) {
  double worst = 0;
  auto probe = [&](const Vec3& q) {
    // Only whether q is farther than the current worst matters, so the search may stop there.
    double d = to.distance(q, worst);
    if (d > worst) worst = d;
    return worst <= stop_above;
  };
  for (const Vec3& q : from)
    if (!probe(q)) return worst;
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    if (indices[t] >= from.size() || indices[t + 1] >= from.size() || indices[t + 2] >= from.size()) continue;
    Vec3 c = scale(add(add(from[indices[t]], from[indices[t + 1]]), from[indices[t + 2]]), 1.0 / 3.0);
    if (!probe(c)) return worst;
  }
  return worst;
}

bool isRotation(const Transform& t) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (std::fabs(t[c * 4 + r] - (r == c ? 1.0 : 0.0)) > 1e-9) return true;
  return false;
}

// The linear part with each column normalized: a rotation times a scale along the columns loses
// the scale (the stretched matches of stretch_segments).
Transform withoutScale(Transform t) {
  for (int c = 0; c < 3; ++c) {
    double n = std::sqrt(t[c * 4] * t[c * 4] + t[c * 4 + 1] * t[c * 4 + 1] + t[c * 4 + 2] * t[c * 4 + 2]);
    if (n > 0)
      for (int r = 0; r < 3; ++r) t[c * 4 + r] /= n;
  }
  return t;
}

Transform inverseOf(const Transform& t) {
  Transform out;
  invert(t, out);
  return out;
}

// The bottom row of a composed rigid placement exactly (0, 0, 0, 1): the cofactor inverse of the
// re-centring leaves 1.0000000000000002 there, which glTF writes as it is and readers (ours:
// check_model.h transformProblem) reject as not affine, dropping the component.
Transform affinePart(Transform t) {
  t[3] = t[7] = t[11] = 0;
  t[15] = 1;
  return t;
}

}  // namespace

double symmetricDeviation(const Mesh& representative, const Transform& alignment, const Mesh& member, double stop_above) {
  if (representative.primitives.size() != member.primitives.size()) return std::numeric_limits<double>::infinity();
  double worst = 0;
  for (size_t i = 0; i < member.primitives.size(); ++i) {
    const Primitive& rp = representative.primitives[i];
    const Primitive& mp = member.primitives[i];
    std::vector<Vec3> rebuilt = primitivePoints(rp, alignment);
    std::vector<Vec3> original = primitivePoints(mp, kIdentityTransform);
    if (rebuilt.empty() != original.empty()) return std::numeric_limits<double>::infinity();
    // Same triangles: the largest displacement of corresponding vertices bounds the surface
    // distance from above. A symmetric shape may be aligned with its vertices permuted, so a
    // large bound falls through to the surface measurement (and so does an open threshold).
    if (std::isfinite(stop_above) && rp.indices == mp.indices && rebuilt.size() == original.size()) {
      double bound = 0;
      for (size_t v = 0; v < rebuilt.size() && bound <= stop_above; ++v)
        bound = std::max(bound, length(sub(rebuilt[v], original[v])));
      if (bound <= stop_above) {
        worst = std::max(worst, bound);
        continue;
      }
    }
    TriangleTree original_tree(original, mp.indices);
    TriangleTree rebuilt_tree(rebuilt, rp.indices);
    if (original_tree.empty() || rebuilt_tree.empty()) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, oneWayDeviation(rebuilt, rp.indices, original_tree, stop_above));
    if (worst > stop_above) return worst;
    worst = std::max(worst, oneWayDeviation(original, mp.indices, rebuilt_tree, stop_above));
    if (worst > stop_above) return worst;
  }
  return worst;
}

double flippedAreaFraction(const Mesh& representative, const Transform& alignment, const Mesh& member, double slack) {
  if (representative.primitives.size() != member.primitives.size()) return 1.0;
  double flipped = 0, total = 0;
  for (size_t i = 0; i < member.primitives.size(); ++i) {
    const Primitive& rp = representative.primitives[i];
    const Primitive& mp = member.primitives[i];
    TriangleTree rebuilt(primitivePoints(rp, alignment), rp.indices);
    if (rebuilt.empty()) return 1.0;
    std::vector<Vec3> original = primitivePoints(mp, kIdentityTransform);
    for (size_t t = 0; t + 2 < mp.indices.size(); t += 3) {
      uint32_t a = mp.indices[t], b = mp.indices[t + 1], c = mp.indices[t + 2];
      if (a >= original.size() || b >= original.size() || c >= original.size()) continue;
      Vec3 n = cross(sub(original[b], original[a]), sub(original[c], original[a]));
      double area = length(n);
      if (!(area > 0)) continue;
      Vec3 centre = scale(add(add(original[a], original[b]), original[c]), 1.0 / 3.0);
      Vec3 point;
      uint32_t nearest = 0;
      double d = rebuilt.closest(centre, &point, &nearest);
      std::array<uint32_t, 3> r = rebuilt.triangle(nearest);
      Vec3 m = cross(sub(rebuilt.position(r[1]), rebuilt.position(r[0])), sub(rebuilt.position(r[2]), rebuilt.position(r[0])));
      total += area;
      if (dot(n, m) > 0) continue;
      // The nearest face points the other way: is there one facing this way about as near?
      // (Rounding: coincident faces are never exactly at the same distance.)
      const double allowed = d + slack + 1e-6 * std::sqrt(area);
      if (rebuilt.distanceFacing(centre, n, allowed) > allowed) flipped += area;
    }
  }
  return total > 0 ? flipped / total : 0.0;
}

namespace {

// True when the pair's faces point the same way (InstanceOptions::orientation_tolerance). Two
// primitives with the same triangle list placed by a proper rigid motion keep their winding,
// so they are not measured.
bool orientationAgrees(const Mesh& representative, const Transform& alignment, const Mesh& member,
                       const InstanceOptions& options, double slack, double* fraction = nullptr) {
  if (fraction) *fraction = 0;
  if (!(options.orientation_tolerance < 1.0)) return true;
  bool same_triangles = representative.primitives.size() == member.primitives.size();
  for (size_t i = 0; same_triangles && i < member.primitives.size(); ++i)
    same_triangles = representative.primitives[i].indices == member.primitives[i].indices;
  const double det = alignment[0] * (alignment[5] * alignment[10] - alignment[9] * alignment[6]) -
                     alignment[4] * (alignment[1] * alignment[10] - alignment[9] * alignment[2]) +
                     alignment[8] * (alignment[1] * alignment[6] - alignment[5] * alignment[2]);
  if (same_triangles && det > 0) return true;
  double f = flippedAreaFraction(representative, alignment, member, slack);
  if (fraction) *fraction = f;
  return f <= options.orientation_tolerance;
}

// A mesh referenced by components: the unit that is matched (source sharing is kept).
struct Unit {
  int32_t mesh = -1;
  std::vector<uint32_t> components;
  std::string group;     // component type and materials: only units of one group may map
  double stretch = 1.0;  // largest world stretch of the components' transforms
  uint64_t hash = 0;
  size_t weight = 0;     // components using this geometry: its own and its exact duplicates'

  ShapeSignature signature;
};

// How a unit maps onto another one (its representative).
struct Match {
  int32_t target = -1;  // unit index; -1: the unit keeps its own mesh
  Transform alignment = kIdentityTransform;  // target coordinates -> this unit's coordinates
  double deviation = 0;   // metres, world
  double similarity = 1.0;
  bool exact = false;
  bool stretched = false;  // the alignment scales along a segment axis (InstanceOptions::stretch_segments)
};

struct Comparison {
  bool accepted = false;
  bool rejected_by_verification = false;
  bool flipped = false;
  Match match;
};

// The representative of a round, prepared once for all comparisons against it.
struct Representative {
  uint32_t unit = 0;
  SimilarityShape similarity;  // paper mode
  AlignmentShape alignment;    // full mode
};

struct BucketCounters {
  size_t comparisons = 0;
  size_t rejected_by_similarity = 0;
  size_t rejected_by_verification = 0;
  size_t rejected_by_orientation = 0;
};

Representative prepareRepresentative(const Mesh& mesh, const InstanceOptions& options) {
  Representative rep;
  SurfaceSample s = sampleMeshSurface(mesh, kIdentityTransform, options.similarity.weld_epsilon);
  if (options.mode == InstanceMode::Paper)
    rep.similarity = prepareSimilarityShape(std::move(s), options.similarity.surface_correspondence);
  else
    rep.alignment = prepareAlignmentShape(std::move(s), options.alignment.sample_count);
  return rep;
}

// One comparison of the stage: alignment (full mode), discovery judgement, Eq. 1-3 >= delta,
// verification. `diagnose` carries on past a failed gate and measures the deviation unbounded.
PairComparison comparePrepared(const Representative& rep, const Mesh& rep_mesh, const Mesh& member, double stretch,
                               const InstanceOptions& options, bool diagnose) {
  PairComparison out;
  SurfaceSample s = sampleMeshSurface(member, kIdentityTransform, options.similarity.weld_epsilon);
  if (options.mode == InstanceMode::Paper) {
    // The paper's Figure 2: coordinate initialization, discovery judgement, core calculation.
    SimilarityShape b = prepareSimilarityShape(std::move(s), options.similarity.surface_correspondence);
    out.aligned = true;
    Vec3 t = sub(b.centre, rep.similarity.centre);
    out.alignment = translation(t[0], t[1], t[2]);
    out.judged = passesDiscoveryJudgement(rep.similarity, b, options.similarity);
    if (!out.judged && !diagnose) return out;
    out.similarity = coreSimilarity(rep.similarity, b, options.similarity).similarity;
  } else {
    AlignmentShape b = prepareAlignmentShape(s, options.alignment.sample_count);
    // A candidate within half the tolerance (RMS) is good enough to stop searching: the
    // verification below decides anyway.
    RigidAlignmentOptions ao = options.alignment;
    ao.good_enough_rms = std::max(ao.good_enough_rms, 0.5 * options.tolerance / stretch);
    // An axis-aligned fit within the tolerance (RMS) is a re-tessellated or perturbed copy:
    // refine it, do not search arbitrary angles.
    ao.axis_accept_rms = std::max(ao.axis_accept_rms, options.tolerance / stretch);
    // With verification, an alignment above the tolerance in RMS can never verify: such
    // candidates are dropped early (not when diagnosing, which wants the best one regardless).
    if (options.verify && !diagnose) ao.max_rms = std::min(ao.max_rms, options.tolerance / stretch);
    RigidAlignment ra = alignRigid(rep.alignment, b, ao);
    if (!ra.found) {
      // With a finite max_rms, no alignment within the tolerance: the tolerance rejects the pair.
      out.beyond_tolerance = std::isfinite(ao.max_rms);
      return out;
    }
    out.aligned = true;
    out.alignment = ra.transform;
    // The paper's judgement and Eq. 1-3 on the aligned pair: the representative moved onto the unit.
    SurfaceSample moved = rep.alignment.surface;
    for (Vec3& p : moved.points) p = transformPoint(out.alignment, p);
    for (Vec3& n : moved.normals) n = transformDirection(out.alignment, n);
    SimilarityOptions so = options.similarity;
    so.surface_correspondence = so.surface_correspondence || options.surface_similarity;
    SimilarityShape a = prepareSimilarityShape(std::move(moved), so.surface_correspondence);
    SimilarityShape bs = prepareSimilarityShape(std::move(s), so.surface_correspondence);
    out.judged = passesDiscoveryJudgement(a, bs, so);
    if (!out.judged && !diagnose) return out;
    out.similarity = coreSimilarity(a, bs, so).similarity;
  }
  out.similar = out.judged && out.similarity >= options.similarity_threshold;
  if (!out.similar && !diagnose) return out;
  out.deviation = 0;
  if (options.verify || diagnose) {
    double stop = diagnose ? std::numeric_limits<double>::infinity() : options.tolerance / stretch;
    out.deviation = symmetricDeviation(rep_mesh, out.alignment, member, stop) * stretch;
  }
  out.accepted = out.similar && (!options.verify || out.deviation <= options.tolerance);
  if ((out.accepted && options.verify) || (diagnose && out.deviation <= options.tolerance)) {
    out.flipped = !orientationAgrees(rep_mesh, out.alignment, member, options, options.tolerance / stretch, &out.flipped_area);
    if (out.flipped) out.accepted = false;
  }
  return out;
}

class Instancer {
 public:
  Instancer(const Model& model, const InstanceOptions& options, std::vector<Unit>& units, std::vector<Match>& matches)
      : model_(model), options_(options), units_(units), matches_(matches) {}

  Representative prepare(uint32_t unit) const {
    Representative rep = prepareRepresentative(mesh(unit), options_);
    rep.unit = unit;
    return rep;
  }

  // Compares a unit against a representative: similarity gate, then verification.
  Comparison compare(const Representative& rep, uint32_t unit) const {
    Comparison out;
    PairComparison pc = comparePrepared(rep, mesh(rep.unit), mesh(unit), units_[unit].stretch, options_, false);
    if (!pc.accepted) {
      out.rejected_by_verification = pc.similar || pc.beyond_tolerance;
      out.flipped = pc.flipped;
      return out;
    }
    out.accepted = true;
    out.match.target = int32_t(rep.unit);
    out.match.alignment = pc.alignment;
    out.match.deviation = pc.deviation;
    out.match.similarity = pc.similarity;
    return out;
  }

  // Greedy classes in rounds. The most used unassigned unit becomes a representative; the
  // unassigned units whose signatures are compatible with it (shape_signature.h) are compared
  // with it in parallel, and the accepted ones join. A unit stops being compared after
  // max_comparisons rejections. Each outcome depends only on the pair, and the order of
  // representatives only on weights and indices, so the classes do not depend on the thread count.
  //
  // Why the most used first: with perturbed or re-tessellated variants of a design about, the
  // clean original is the one repeated most often, and each variant is then measured against it
  // rather than against another variant (which could be twice as far).
  BucketCounters processBucket(const std::vector<uint32_t>& items, unsigned threads) const {
    BucketCounters counters;
    // Items by the first signature feature, for a window search; representatives by weight.
    std::vector<uint32_t> by_feature = items;
    auto feature = [&](uint32_t u) { return signatureFeatures(units_[u].signature, options_.signature)[0]; };
    std::sort(by_feature.begin(), by_feature.end(), [&](uint32_t a, uint32_t b) {
      return std::make_pair(feature(a), a) < std::make_pair(feature(b), b);
    });
    std::vector<double> keys(by_feature.size());
    for (size_t i = 0; i < by_feature.size(); ++i) keys[i] = feature(by_feature[i]);
    std::vector<uint32_t> by_weight = items;
    std::sort(by_weight.begin(), by_weight.end(), [&](uint32_t a, uint32_t b) {
      return units_[a].weight != units_[b].weight ? units_[a].weight > units_[b].weight : a < b;
    });
    std::map<uint32_t, size_t> rejections;
    std::set<uint32_t> done;  // representatives and members
    std::vector<std::pair<uint32_t, std::vector<uint32_t>>> classes;
    double widen = 1.0 + options_.signature.relative_tolerance;
    for (uint32_t r : by_weight) {
      if (done.count(r)) continue;
      done.insert(r);
      std::vector<uint32_t> candidates;
      if (options_.bucket_by_signature) {
        double f = feature(r);
        auto lo = std::lower_bound(keys.begin(), keys.end(), f / widen);
        auto hi = std::upper_bound(keys.begin(), keys.end(), f * widen);
        for (auto it = lo; it != hi; ++it) {
          uint32_t u = by_feature[size_t(it - keys.begin())];
          if (done.count(u) || rejections[u] >= options_.max_comparisons) continue;
          if (signaturesCompatible(units_[r].signature, units_[u].signature, pairSignatureOptions(r, u))) candidates.push_back(u);
        }
        std::sort(candidates.begin(), candidates.end());
      } else {
        for (uint32_t u : items)
          if (!done.count(u) && rejections[u] < options_.max_comparisons) candidates.push_back(u);
      }
      if (candidates.empty()) continue;
      Representative rep = prepare(r);
      std::vector<Comparison> results(candidates.size());
      parallelFor(candidates.size(), threads, [&](size_t i) { results[i] = compare(rep, candidates[i]); });
      std::vector<uint32_t> members;
      for (size_t i = 0; i < candidates.size(); ++i) {
        ++counters.comparisons;
        if (results[i].accepted) {
          matches_[candidates[i]] = results[i].match;
          done.insert(candidates[i]);
          members.push_back(candidates[i]);
        } else {
          ++rejections[candidates[i]];
          if (results[i].flipped) ++counters.rejected_by_orientation;
          if (results[i].rejected_by_verification)
            ++counters.rejected_by_verification;
          else
            ++counters.rejected_by_similarity;
        }
      }
      if (!members.empty()) classes.push_back({r, members});
    }
    for (auto& [r, members] : classes) recentre(r, members, threads);
    return counters;
  }

 private:
  const Mesh& mesh(uint32_t unit) const { return model_.meshes[size_t(units_[unit].mesh)]; }

  // The signature test of a pair: with verification, a major extent further apart than twice the
  // tolerance (local units, at the smaller stretch of the two) can never verify; volumes closer
  // than tolerance x area are equal for the purpose (thin walls under noise).
  ShapeSignatureOptions pairSignatureOptions(uint32_t a, uint32_t b) const {
    ShapeSignatureOptions o = options_.signature;
    double local = options_.tolerance / std::min(units_[a].stretch, units_[b].stretch);
    if (options_.verify && o.major_extent_slack <= 0) o.major_extent_slack = 2 * local;
    // Without verification the tolerance bounds nothing; the volume slack still follows it.
    if (o.volume_slack <= 0) o.volume_slack = local;
    return o;
  }

  // Moves a class onto its most fitting representative: the member most used (shared in the
  // source, or with the most exact duplicates), else the one whose signature is closest to the
  // class mean. The moved transforms are
  // re-verified; when any fails, the class keeps its first representative.
  void recentre(uint32_t first, const std::vector<uint32_t>& members, unsigned threads) const {
    std::vector<uint32_t> all = {first};
    all.insert(all.end(), members.begin(), members.end());
    auto features = [&](uint32_t u) {
      const ShapeSignature& s = units_[u].signature;
      return std::array<double, 5>{std::sqrt(s.area), std::cbrt(s.volume), s.principal[0], s.principal[1], s.principal[2]};
    };
    std::array<double, 5> mean{};
    for (uint32_t u : all) {
      auto f = features(u);
      for (int k = 0; k < 5; ++k) mean[k] += f[k] / double(all.size());
    }
    uint32_t best = first;
    auto better = [&](uint32_t a, uint32_t b) {  // is a a better representative than b?
      size_t sa = units_[a].weight, sb = units_[b].weight;
      if (sa != sb) return sa > sb;
      auto fa = features(a), fb = features(b);
      double da = 0, db = 0;
      for (int k = 0; k < 5; ++k) {
        da += (fa[k] - mean[k]) * (fa[k] - mean[k]);
        db += (fb[k] - mean[k]) * (fb[k] - mean[k]);
      }
      if (da != db) return da < db;
      return a < b;
    };
    for (uint32_t u : all)
      if (better(u, best)) best = u;
    if (best == first) return;
    // T(best -> m) = T(first -> m) * T(first -> best)^-1.
    Transform to_best = inverseOf(matches_[best].alignment);
    std::vector<Match> moved(all.size());
    std::vector<char> ok(all.size(), 1);
    parallelFor(all.size(), threads, [&](size_t i) {
      uint32_t u = all[i];
      if (u == best) return;
      Match m = u == first ? Match{} : matches_[u];
      m.target = int32_t(best);
      m.alignment = multiply(u == first ? kIdentityTransform : matches_[u].alignment, to_best);
      if (u == first) m.similarity = matches_[best].similarity;
      if (options_.verify) {
        double stretch = units_[u].stretch;
        m.deviation = symmetricDeviation(mesh(best), m.alignment, mesh(u), options_.tolerance / stretch) * stretch;
        if (!(m.deviation <= options_.tolerance)) ok[i] = 0;
        else if (!orientationAgrees(mesh(best), m.alignment, mesh(u), options_, options_.tolerance / stretch)) ok[i] = 0;
      }
      moved[i] = m;
    });
    if (std::find(ok.begin(), ok.end(), 0) != ok.end()) return;
    for (size_t i = 0; i < all.size(); ++i) matches_[all[i]] = all[i] == best ? Match{} : moved[i];
  }

  const Model& model_;
  const InstanceOptions& options_;
  std::vector<Unit>& units_;
  std::vector<Match>& matches_;
};

// Straight segments that differ only in length (InstanceOptions::stretch_segments,
// pipeline/instance_stretch.h). Runs on the result of the rigid classes: every unit that kept
// its own mesh (a class representative or a loner) and looks like a prism is a candidate. Within
// a group (type, primitive layout), in rounds: the longest unassigned segment whose axis is a
// coordinate axis of its mesh becomes the representative (so its members shrink along the axis,
// and the glTF node stays translation x rotation x scale); every unassigned segment of a
// compatible section is compared with it stretched to the member's length (rigid alignment,
// discovery judgement, Eq. 3, verification, orientation: comparePrepared), and the final
// transform, rigid x stretch, is measured again against the unstretched representative. A
// representative that joins another brings its rigid members along only when every one of them
// verifies through the composed transform, else it stays. Each outcome depends only on the
// pair, so the result does not depend on the thread count.
size_t stretchSegments(const Model& model, const InstanceOptions& options, const std::vector<Unit>& units,
                       std::vector<Match>& final_matches, unsigned threads) {
  std::vector<uint32_t> heads;
  for (uint32_t u = 0; u < units.size(); ++u)
    if (final_matches[u].target < 0) heads.push_back(u);
  std::vector<SegmentAxis> axis(units.size());
  parallelFor(heads.size(), threads, [&](size_t i) {
    axis[heads[i]] = findSegmentAxis(model.meshes[size_t(units[heads[i]].mesh)], options.similarity.weld_epsilon);
  });
  std::vector<std::vector<uint32_t>> members_of(units.size());
  for (uint32_t u = 0; u < units.size(); ++u)
    if (final_matches[u].target >= 0) members_of[size_t(final_matches[u].target)].push_back(u);
  std::map<std::string, std::vector<uint32_t>> groups;
  for (uint32_t u : heads)
    if (axis[u].found) groups[units[u].group].push_back(u);

  auto mesh = [&](uint32_t u) -> const Mesh& { return model.meshes[size_t(units[u].mesh)]; };
  size_t stretched = 0;
  for (auto& [key, items] : groups) {
    if (items.size() < 2) continue;
    // Representatives: longest first (members then shrink), then the most used, then the index.
    std::vector<uint32_t> order = items;
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
      if (axis[a].length() != axis[b].length()) return axis[a].length() > axis[b].length();
      if (units[a].weight != units[b].weight) return units[a].weight > units[b].weight;
      return a < b;
    });
    std::set<uint32_t> done;
    std::map<uint32_t, size_t> rejections;
    for (uint32_t r : order) {
      if (done.count(r) || axis[r].local_axis < 0) continue;
      done.insert(r);
      const SegmentAxis& ra = axis[r];
      std::vector<uint32_t> candidates;
      for (uint32_t u : order) {
        if (done.count(u) || rejections[u] >= options.max_comparisons) continue;
        // Sections further apart than twice the tolerance (local units) cannot verify.
        const double slack = 2 * options.tolerance / std::min(units[r].stretch, units[u].stretch);
        bool compatible = true;
        for (size_t k = 0; k < 3; ++k) compatible = compatible && std::fabs(ra.section[k] - axis[u].section[k]) <= slack;
        if (compatible) candidates.push_back(u);
      }
      if (candidates.empty()) continue;
      struct Outcome {
        bool accepted = false;
        Match match;
        std::vector<Match> members;
      };
      std::vector<Outcome> outcomes(candidates.size());
      parallelFor(candidates.size(), threads, [&](size_t i) {
        const uint32_t u = candidates[i];
        const double factor = axis[u].length() / ra.length();
        const Transform stretch = stretchAlongAxis(ra.local_axis, ra.start, factor);
        const Mesh stretched_rep = transformedMesh(mesh(r), stretch);
        PairComparison pc = comparePrepared(prepareRepresentative(stretched_rep, options), stretched_rep, mesh(u),
                                            units[u].stretch, options, false);
        if (!pc.accepted) return;
        const double local = options.tolerance / units[u].stretch;
        Match m;
        m.target = int32_t(r);
        m.alignment = multiply(pc.alignment, stretch);
        m.similarity = pc.similarity;
        m.stretched = true;
        m.deviation = options.verify ? symmetricDeviation(mesh(r), m.alignment, mesh(u), local) * units[u].stretch : 0.0;
        if (options.verify && (!(m.deviation <= options.tolerance) || !orientationAgrees(mesh(r), m.alignment, mesh(u), options, local)))
          return;
        // The unit's own rigid members follow through the composed transform.
        Outcome out;
        for (uint32_t member : members_of[u]) {
          Match c = final_matches[member];
          c.target = int32_t(r);
          c.alignment = multiply(c.alignment, m.alignment);
          c.deviation += m.deviation;
          c.similarity = std::min(c.similarity, m.similarity);
          c.exact = false;
          c.stretched = true;
          if (options.verify && c.deviation > options.tolerance) {
            const double member_local = options.tolerance / units[member].stretch;
            c.deviation = symmetricDeviation(mesh(r), c.alignment, mesh(member), member_local) * units[member].stretch;
            if (!(c.deviation <= options.tolerance) ||
                !orientationAgrees(mesh(r), c.alignment, mesh(member), options, member_local))
              return;
          }
          out.members.push_back(c);
        }
        out.accepted = true;
        out.match = m;
        outcomes[i] = std::move(out);
      });
      for (size_t i = 0; i < candidates.size(); ++i) {
        const uint32_t u = candidates[i];
        if (!outcomes[i].accepted) {
          ++rejections[u];
          continue;
        }
        done.insert(u);
        final_matches[u] = outcomes[i].match;
        ++stretched;
        for (size_t k = 0; k < members_of[u].size(); ++k) {
          final_matches[members_of[u][k]] = outcomes[i].members[k];
          ++stretched;
        }
      }
    }
  }
  return stretched;
}

std::string groupKey(const Model& model, const Mesh& mesh, const std::vector<uint32_t>& components,
                     const InstanceOptions& options) {
  std::string key;
  if (options.compare_types) {
    std::set<std::string> types;
    for (uint32_t c : components) types.insert(model.components[c].ifc_class);
    for (const std::string& t : types) key += t + "|";
  }
  key += "#" + std::to_string(mesh.primitives.size());
  for (const Primitive& p : mesh.primitives) {
    key += ":";
    if (!options.merge_materials && !options.share_geometry) key += std::to_string(p.material);
    key += p.normals.empty() ? "" : "n";
    key += p.uvs.empty() ? "" : "t";
    key += p.colors.empty() ? "" : "c";
  }
  return key;
}

size_t geometryBytes(const Model& model) {
  ByteBreakdown b = byteBreakdown(model);
  return b.total() - b.properties;
}

size_t uniqueReferencedMeshes(const Model& model) {
  std::set<int32_t> used;
  for (const Component& c : model.components)
    if (c.mesh >= 0 && size_t(c.mesh) < model.meshes.size()) used.insert(c.mesh);
  return used.size();
}

}  // namespace

InstanceStats instanceComponents(Model& model, const InstanceOptions& options) {
  auto start = std::chrono::steady_clock::now();
  InstanceStats stats;
  unsigned threads = resolveThreadCount(options.threads);
  stats.components = model.components.size();
  stats.component_deviation.assign(model.components.size(), 0.0);
  stats.unique_meshes_before = uniqueReferencedMeshes(model);
  stats.stored_triangles_before = model.triangleCount();
  stats.stored_vertices_before = model.vertexCount();
  stats.bytes_before = geometryBytes(model);
  stats.unique_geometries_before = measureGeometrySharing(model).geometries;

  // Units: meshes referenced by components. A mesh under a component with levels of detail is
  // left alone: its LOD meshes live in its frame and would not follow a new transform.
  std::vector<std::vector<uint32_t>> refs(model.meshes.size());
  std::vector<char> eligible(model.meshes.size(), 1);
  for (size_t c = 0; c < model.components.size(); ++c) {
    const Component& comp = model.components[c];
    if (comp.mesh < 0 || size_t(comp.mesh) >= model.meshes.size()) continue;
    ++stats.components_with_geometry;
    refs[size_t(comp.mesh)].push_back(uint32_t(c));
    if (!comp.lod_meshes.empty()) eligible[size_t(comp.mesh)] = 0;
  }
  std::vector<Unit> units;
  for (size_t m = 0; m < model.meshes.size(); ++m) {
    if (refs[m].empty()) continue;
    if (refs[m].size() > 1) stats.source_shared_components += refs[m].size();
    if (!eligible[m] || model.meshes[m].triangleCount() == 0) continue;
    Unit u;
    u.mesh = int32_t(m);
    u.components = refs[m];
    u.stretch = 0;
    for (uint32_t c : refs[m]) u.stretch = std::max(u.stretch, maxStretch(model.components[c].transform));
    if (!(u.stretch > 0) || !std::isfinite(u.stretch)) continue;
    u.group = groupKey(model, model.meshes[m], refs[m], options);
    units.push_back(std::move(u));
  }
  std::vector<Match> matches(units.size());

  // Exact duplicates: equal canonical hashes are translated copies; verify and merge them.
  std::vector<uint32_t> leaders;
  if (options.exact_duplicates) {
    parallelFor(units.size(), threads, [&](size_t i) {
      units[i].hash = exactGeometryHash(model.meshes[size_t(units[i].mesh)], options.hash_quantum,
                                         !options.merge_materials && !options.share_geometry);
    });
    std::vector<uint32_t> order(units.size());
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
      return std::tie(units[a].group, units[a].hash, units[a].mesh) < std::tie(units[b].group, units[b].hash, units[b].mesh);
    });
    std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (leader, member)
    for (size_t begin = 0; begin < order.size();) {
      size_t end = begin + 1;
      while (end < order.size() && units[order[end]].group == units[order[begin]].group &&
             units[order[end]].hash == units[order[begin]].hash)
        ++end;
      // Leader: the mesh the source shares most, then the lowest index.
      uint32_t leader = order[begin];
      for (size_t k = begin + 1; k < end; ++k)
        if (units[order[k]].components.size() > units[leader].components.size()) leader = order[k];
      for (size_t k = begin; k < end; ++k)
        if (order[k] != leader) pairs.push_back({leader, order[k]});
      begin = end;
    }
    std::vector<char> accepted(pairs.size(), 0);
    parallelFor(pairs.size(), threads, [&](size_t i) {
      auto [leader, member] = pairs[i];
      const Mesh& lm = model.meshes[size_t(units[leader].mesh)];
      const Mesh& mm = model.meshes[size_t(units[member].mesh)];
      Bounds lb = computeBounds(lm), mb = computeBounds(mm);
      Transform t = translation(double(mb.min[0]) - lb.min[0], double(mb.min[1]) - lb.min[1], double(mb.min[2]) - lb.min[2]);
      double deviation = 0;
      if (options.verify) {
        double stretch = units[member].stretch;
        deviation = symmetricDeviation(lm, t, mm, options.tolerance / stretch) * stretch;
        if (!(deviation <= options.tolerance)) return;
      }
      Match m;
      m.target = int32_t(leader);
      m.alignment = t;
      m.deviation = deviation;
      m.exact = true;
      matches[member] = m;
      accepted[i] = 1;
    });
    for (size_t i = 0; i < pairs.size(); ++i)
      if (!accepted[i]) ++stats.rejected_by_verification;
  }
  for (uint32_t u = 0; u < units.size(); ++u) units[u].weight += units[u].components.size();
  for (uint32_t u = 0; u < units.size(); ++u)
    if (matches[u].target >= 0) units[size_t(matches[u].target)].weight += units[u].components.size();
  for (uint32_t u = 0; u < units.size(); ++u)
    if (matches[u].target < 0) leaders.push_back(u);

  auto progress = [&](double f) {
    if (options.progress) options.progress(f);
  };
  progress(0.2);

  // Signatures of the leaders (rotation-invariant; shape_signature.h).
  parallelFor(leaders.size(), threads, [&](size_t i) {
    Unit& u = units[leaders[i]];
    const Mesh& mesh = model.meshes[size_t(u.mesh)];
    u.signature = computeShapeSignature(sampleMeshSurface(mesh, kIdentityTransform, options.similarity.weld_epsilon),
                                        mesh.primitives.size(), options.signature);
  });
  // Buckets: one per group (type, materials, primitive layout); signatures narrow the
  // candidates inside (processBucket).
  std::map<std::string, std::vector<uint32_t>> bucket_map;
  for (uint32_t u : leaders) bucket_map[units[u].group].push_back(u);
  std::vector<std::vector<uint32_t>> buckets;
  for (auto& [key, items] : bucket_map)
    if (items.size() > 1) buckets.push_back(std::move(items));
  stats.buckets = buckets.size();

  // Large buckets one after another with parallel comparisons inside; small ones side by side.
  Instancer instancer(model, options, units, matches);
  std::vector<BucketCounters> counters(buckets.size());
  const size_t kLargeBucket = 4 * size_t(threads);
  std::vector<size_t> small, large;
  for (size_t b = 0; b < buckets.size(); ++b) (buckets[b].size() >= kLargeBucket ? large : small).push_back(b);
  progress(0.3);
  for (size_t i = 0; i < large.size(); ++i) {
    counters[large[i]] = instancer.processBucket(buckets[large[i]], threads);
    progress(0.3 + 0.4 * double(i + 1) / double(large.size()));
  }
  parallelFor(small.size(), threads, [&](size_t i) { counters[small[i]] = instancer.processBucket(buckets[small[i]], 1); });
  for (const BucketCounters& c : counters) {
    stats.comparisons += c.comparisons;
    stats.rejected_by_similarity += c.rejected_by_similarity;
    stats.rejected_by_verification += c.rejected_by_verification;
    stats.rejected_by_orientation += c.rejected_by_orientation;
  }

  progress(0.9);

  // Resolve chains (exact member -> leader -> class representative) into one alignment each.
  // Deviations add up along a chain (the Hausdorff distance is a metric); when the sum exceeds
  // the tolerance the member is measured against the final representative directly.
  std::vector<Match> final_matches(units.size());
  for (uint32_t u = 0; u < units.size(); ++u) {
    Match m = matches[u];
    if (m.target < 0) continue;
    bool exact = m.exact;
    double similarity = m.similarity;
    double deviation = m.deviation;
    Transform alignment = m.alignment;
    int32_t target = m.target;
    while (matches[size_t(target)].target >= 0) {
      const Match& next = matches[size_t(target)];
      alignment = multiply(alignment, next.alignment);
      deviation += next.deviation;
      similarity = std::min(similarity, next.similarity);
      exact = exact && next.exact;
      target = next.target;
    }
    m.target = target;
    m.alignment = alignment;
    m.deviation = deviation;
    m.similarity = similarity;
    m.exact = exact;
    final_matches[u] = m;
  }
  std::vector<char> recheck_ok(units.size(), 1);
  parallelFor(units.size(), threads, [&](size_t u) {
    Match& m = final_matches[u];
    if (m.target < 0 || !options.verify || m.deviation <= options.tolerance) return;
    double stretch = units[u].stretch;
    const Mesh& target = model.meshes[size_t(units[size_t(m.target)].mesh)];
    const Mesh& member = model.meshes[size_t(units[u].mesh)];
    m.deviation = symmetricDeviation(target, m.alignment, member, options.tolerance / stretch) * stretch;
    if (!(m.deviation <= options.tolerance) || !orientationAgrees(target, m.alignment, member, options, options.tolerance / stretch))
      recheck_ok[u] = 0;
  });
  for (uint32_t u = 0; u < units.size(); ++u)
    if (!recheck_ok[u]) {
      final_matches[u] = Match{};
      ++stats.rejected_by_verification;
    }
  if (options.stretch_segments) stats.stretched_matches = stretchSegments(model, options, units, final_matches, threads);

  // Map: components keep their node and metadata; they now reference the representative, or
  // (share_geometry) the material variant of it that carries their own materials. The first
  // member of a material combination, in unit order, lends its mesh to the variant: its
  // geometry becomes the representative's, its name and materials stay.
  const bool share = options.share_geometry && !options.merge_materials;
  auto materialsOf = [&](int32_t mesh) {
    std::vector<int32_t> out;
    for (const Primitive& p : model.meshes[size_t(mesh)].primitives) out.push_back(p.material);
    return out;
  };
  std::map<std::pair<int32_t, std::vector<int32_t>>, int32_t> variants;  // (representative, materials) -> mesh
  std::vector<char> dropped(model.meshes.size(), 0);
  std::map<int32_t, InstanceClass> classes;  // by representative mesh (old index)
  std::map<int32_t, int32_t> variant_of;     // variant mesh -> representative mesh (old indices)
  for (uint32_t u = 0; u < units.size(); ++u) {
    const Match& m = final_matches[u];
    if (m.target < 0) continue;
    const Unit& rep = units[size_t(m.target)];
    int32_t target_mesh = rep.mesh;
    if (share) {
      std::vector<int32_t> materials = materialsOf(units[u].mesh);
      if (materials != materialsOf(rep.mesh)) {
        auto [it, fresh] = variants.emplace(std::make_pair(rep.mesh, materials), units[u].mesh);
        target_mesh = it->second;
        if (fresh) {
          Mesh& variant = model.meshes[size_t(units[u].mesh)];
          const Mesh& source = model.meshes[size_t(rep.mesh)];
          for (size_t i = 0; i < variant.primitives.size(); ++i) {
            int32_t material = variant.primitives[i].material;
            variant.primitives[i] = source.primitives[i];
            variant.primitives[i].material = material;
          }
          variant_of[units[u].mesh] = rep.mesh;
        }
      }
    }
    InstanceClass& cls = classes[rep.mesh];
    if (m.exact)
      ++cls.exact;
    else {
      ++cls.similar;
      cls.min_similarity = std::min(cls.min_similarity, m.similarity);
    }
    bool rotated = isRotation(m.stretched ? withoutScale(m.alignment) : m.alignment);
    if (rotated) ++cls.rotated;
    if (m.stretched) ++cls.stretched;
    cls.max_deviation = std::max(cls.max_deviation, m.deviation);
    cls.triangles_saved += model.meshes[size_t(units[u].mesh)].triangleCount();
    if (!m.exact) ++stats.similar_matches;
    if (rotated) ++stats.rotated_matches;
    stats.max_deviation = std::max(stats.max_deviation, m.deviation);
    for (uint32_t c : units[u].components) {
      Component& comp = model.components[c];
      comp.transform = affinePart(multiply(comp.transform, m.alignment));
      comp.mesh = target_mesh;
      stats.component_deviation[c] = m.deviation;
    }
    if (target_mesh != units[u].mesh) dropped[size_t(units[u].mesh)] = 1;
  }
  stats.material_variants = variant_of.size();
  // Exact matches that a failed chain re-check undid are not matches any more.
  size_t exact_final = 0;
  for (const Match& m : final_matches)
    if (m.target >= 0 && m.exact) ++exact_final;
  stats.exact_matches = exact_final;

  // Drop the merged meshes and renumber the references.
  std::vector<int32_t> remap(model.meshes.size(), -1);
  std::vector<Mesh> kept;
  for (size_t m = 0; m < model.meshes.size(); ++m) {
    if (dropped[m]) continue;
    remap[m] = int32_t(kept.size());
    kept.push_back(std::move(model.meshes[m]));
  }
  model.meshes = std::move(kept);
  for (Component& c : model.components) {
    if (c.mesh >= 0 && size_t(c.mesh) < remap.size()) c.mesh = remap[size_t(c.mesh)];
    for (int32_t& l : c.lod_meshes)
      if (l >= 0 && size_t(l) < remap.size()) l = remap[size_t(l)];
  }

  // The per-class table.
  std::vector<size_t> refs_after(model.meshes.size(), 0);
  for (const Component& c : model.components)
    if (c.mesh >= 0 && size_t(c.mesh) < model.meshes.size()) ++refs_after[size_t(c.mesh)];
  for (const auto& [variant, representative] : variant_of) {
    ++classes[representative].material_variants;
    classes[representative].components += refs_after[size_t(remap[size_t(variant)])];
  }
  for (auto& [old_mesh, cls] : classes) {
    cls.mesh = remap[size_t(old_mesh)];
    const Mesh& mesh = model.meshes[size_t(cls.mesh)];
    cls.name = mesh.name;
    cls.meshes = 1 + cls.exact + cls.similar;
    cls.components += refs_after[size_t(cls.mesh)];
    cls.triangles = mesh.triangleCount();
    if (cls.similar == 0) cls.min_similarity = 1.0;
    stats.classes.push_back(cls);
  }
  std::set<int32_t> in_a_class;  // new indices of representatives and their variants
  for (const auto& [old_mesh, cls] : classes) in_a_class.insert(cls.mesh);
  for (const auto& [variant, representative] : variant_of) in_a_class.insert(remap[size_t(variant)]);
  for (size_t m = 0; m < model.meshes.size(); ++m)
    if (refs_after[m] > 1 && !in_a_class.count(int32_t(m))) {
      // Shared in the source and nothing new joined: still a class of the result.
      InstanceClass cls;
      cls.mesh = int32_t(m);
      cls.name = model.meshes[m].name;
      cls.meshes = 1;
      cls.components = refs_after[m];
      cls.triangles = model.meshes[m].triangleCount();
      stats.classes.push_back(cls);
    }
  stats.classes_total = stats.classes.size();
  std::sort(stats.classes.begin(), stats.classes.end(), [](const InstanceClass& a, const InstanceClass& b) {
    if (a.triangles_saved != b.triangles_saved) return a.triangles_saved > b.triangles_saved;
    if (a.components != b.components) return a.components > b.components;
    return a.mesh < b.mesh;
  });
  if (stats.classes.size() > options.report_classes) stats.classes.resize(options.report_classes);

  // Parts recurring at the same place in several meshes (composite products with one part cut
  // to other lengths): stored once as shared primitives (pipeline/instance_parts.h).
  if (options.share_parts) {
    PartSharingOptions po;
    po.quantum = options.hash_quantum;
    po.tolerance = options.tolerance;
    po.threads = options.threads;
    PartSharingStats ps = shareParts(model, stats.component_deviation, po);
    stats.part_meshes_split = ps.meshes_split;
    stats.shared_parts = ps.shared_parts;
    stats.part_copies = ps.part_copies;
    stats.part_triangles_shared = ps.triangles_shared;
    for (double d : stats.component_deviation) stats.max_deviation = std::max(stats.max_deviation, d);
  }

  stats.unique_meshes_after = uniqueReferencedMeshes(model);
  if (share) {
    GeometrySharing sharing = measureGeometrySharing(model);
    stats.unique_geometries_after = sharing.geometries;
    stats.stored_triangles_after = sharing.triangles;
    stats.stored_vertices_after = sharing.vertices;
    stats.bytes_after = sharing.bytes;
  } else {
    // Without sharing (and `mepack optimize` then writes without it) each mesh is stored.
    stats.unique_geometries_after = stats.unique_meshes_after;
    stats.stored_triangles_after = model.triangleCount();
    stats.stored_vertices_after = model.vertexCount();
    stats.bytes_after = geometryBytes(model);
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

PairComparison compareForInstancing(const Mesh& representative, const Mesh& member, const InstanceOptions& options,
                                    double stretch, bool diagnose) {
  return comparePrepared(prepareRepresentative(representative, options), representative, member, stretch, options,
                         diagnose);
}

}  // namespace mepack
