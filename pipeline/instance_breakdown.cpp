#include "pipeline/instance_breakdown.h"

#include <algorithm>
#include <array>
#include <map>
#include <set>
#include <string>
#include <tuple>

#include "pipeline/instance_geometry.h"

namespace mepack {

namespace {

struct Row {
  int32_t mesh = -1;  // first mesh of the geometry
  std::string name, ifc_class, type_name;
  size_t meshes = 0, components = 0, triangles = 0;
  size_t stored = 0;  // triangles of primitives no earlier row stores (primitives shared between meshes count once)
  long long triangles_before = -1;
  double instance_deviation = -1, share = -1, simplify_deviation = -1;
};

template <class T>
bool has(const std::vector<T>& v, size_t i) {
  return i < v.size();
}

nlohmann::json valueOrNull(double v) { return v < 0 ? nlohmann::json(nullptr) : nlohmann::json(v); }

}  // namespace

nlohmann::json storedGeometryBreakdown(const Model& model, const StoredGeometryInputs& in, size_t max_rows) {
  // Meshes drawn by components, with the first component (in model order) drawing each.
  std::vector<int64_t> first_component(model.meshes.size(), -1);
  std::vector<size_t> users(model.meshes.size(), 0);
  for (size_t c = 0; c < model.components.size(); ++c) {
    const int32_t m = model.components[c].mesh;
    if (m < 0 || size_t(m) >= model.meshes.size()) continue;
    if (first_component[size_t(m)] < 0) first_component[size_t(m)] = int64_t(c);
    ++users[size_t(m)];
  }
  // A geometry: the list of distinct primitive geometries of a mesh (materials aside).
  GeometryIndex primitives;
  int64_t next_id = 0;
  std::map<std::vector<int64_t>, size_t> row_of;
  std::set<int64_t> claimed;  // primitive geometries stored by a row so far
  std::vector<Row> rows;
  for (size_t m = 0; m < model.meshes.size(); ++m) {
    if (first_component[m] < 0) continue;
    const Mesh& mesh = model.meshes[m];
    std::vector<int64_t> key;
    for (const Primitive& p : mesh.primitives) {
      int64_t id = primitives.find(p);
      if (id < 0) primitives.add(p, id = next_id++);
      key.push_back(id);
    }
    auto [it, fresh] = row_of.emplace(key, rows.size());
    if (fresh) {
      size_t stored_here = 0;
      for (size_t k = 0; k < key.size(); ++k)
        if (claimed.insert(key[k]).second) stored_here += mesh.primitives[k].triangleCount();
      Row r;
      r.mesh = int32_t(m);
      r.name = mesh.name;
      const Component& c = model.components[size_t(first_component[m])];
      r.ifc_class = c.ifc_class;
      r.type_name = c.type_name;
      r.triangles = mesh.triangleCount();
      r.stored = stored_here;
      if (has(in.triangles_before_simplify, m)) r.triangles_before = (long long)in.triangles_before_simplify[m];
      rows.push_back(r);
    }
    Row& r = rows[it->second];
    ++r.meshes;
    r.components += users[m];
    if (has(in.instance_deviation, m)) r.instance_deviation = std::max(r.instance_deviation, in.instance_deviation[m]);
    if (has(in.simplify_share, m))
      r.share = r.share < 0 ? in.simplify_share[m] : std::min(r.share, in.simplify_share[m]);
    if (has(in.simplify_deviation, m)) r.simplify_deviation = std::max(r.simplify_deviation, in.simplify_deviation[m]);
  }

  size_t total = 0;
  long long total_before = 0;
  bool before_known = true;
  std::map<std::pair<std::string, std::string>, std::tuple<size_t, size_t, long long, size_t>> by_type;
  for (const Row& r : rows) {
    total += r.stored;
    before_known = before_known && r.triangles_before >= 0;
    total_before += std::max(0LL, r.triangles_before);
    auto& [geometries, components, before, after] = by_type[{r.ifc_class, r.type_name}];
    ++geometries;
    components += r.components;
    before += std::max(0LL, r.triangles_before);
    after += r.stored;
  }

  // By the simplification share each geometry got (what instancing left of the budget).
  const double kShareEdges[] = {0.0, 1e-4, 2e-4, 4e-4, 6e-4, 8e-4};
  constexpr size_t kBands = sizeof(kShareEdges) / sizeof(kShareEdges[0]);
  std::array<std::tuple<size_t, long long, size_t>, kBands + 1> bands{};  // geometries, before, stored; last: unknown
  for (const Row& r : rows) {
    size_t b = kBands;
    if (r.share >= 0) {
      b = 0;
      while (b + 1 < kBands && r.share >= kShareEdges[b + 1]) ++b;
    }
    ++std::get<0>(bands[b]);
    std::get<1>(bands[b]) += std::max(0LL, r.triangles_before);
    std::get<2>(bands[b]) += r.stored;
  }
  nlohmann::json out_bands = nlohmann::json::array();
  for (size_t b = 0; b <= kBands; ++b) {
    if (std::get<0>(bands[b]) == 0) continue;
    nlohmann::json band = {{"geometries", std::get<0>(bands[b])},
                           {"triangles_before_simplify", std::get<1>(bands[b])},
                           {"stored_triangles", std::get<2>(bands[b])}};
    if (b < kBands) band["share_from_m"] = kShareEdges[b];
    out_bands.push_back(band);
  }

  std::vector<size_t> order(rows.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (rows[a].stored != rows[b].stored) return rows[a].stored > rows[b].stored;
    return rows[a].mesh < rows[b].mesh;
  });
  nlohmann::json out_rows = nlohmann::json::array();
  for (size_t i = 0; i < order.size() && i < max_rows; ++i) {
    const Row& r = rows[order[i]];
    out_rows.push_back({{"mesh", r.mesh},
                        {"name", r.name},
                        {"ifc_class", r.ifc_class},
                        {"type_name", r.type_name},
                        {"meshes", r.meshes},
                        {"components", r.components},
                        {"triangles_before_simplify", r.triangles_before < 0 ? nlohmann::json(nullptr) : nlohmann::json(r.triangles_before)},
                        {"triangles", r.triangles},
                        {"stored_triangles", r.stored},
                        {"instance_deviation_m", valueOrNull(r.instance_deviation)},
                        {"simplify_share_m", valueOrNull(r.share)},
                        {"simplify_deviation_m", valueOrNull(r.simplify_deviation)}});
  }
  std::vector<std::pair<std::pair<std::string, std::string>, std::tuple<size_t, size_t, long long, size_t>>> types(
      by_type.begin(), by_type.end());
  std::stable_sort(types.begin(), types.end(),
                   [](const auto& a, const auto& b) { return std::get<3>(a.second) > std::get<3>(b.second); });
  nlohmann::json out_types = nlohmann::json::array();
  for (const auto& [key, v] : types)
    out_types.push_back({{"ifc_class", key.first},
                         {"type_name", key.second},
                         {"geometries", std::get<0>(v)},
                         {"components", std::get<1>(v)},
                         {"triangles_before_simplify", before_known ? nlohmann::json(std::get<2>(v)) : nlohmann::json(nullptr)},
                         {"triangles", std::get<3>(v)}});
  return {{"geometries", rows.size()},
          {"triangles", total},
          {"triangles_before_simplify", before_known ? nlohmann::json(total_before) : nlohmann::json(nullptr)},
          {"by_share", std::move(out_bands)},
          {"rows", std::move(out_rows)},
          {"by_type", std::move(out_types)}};
}

}  // namespace mepack
