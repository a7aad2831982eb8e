#include "formats/obj_reader.h"

#include <sys/stat.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <unordered_map>

#include "pipeline/check_model.h"

namespace mepack {

namespace {

// Largest OBJ/MTL accepted, in bytes.
constexpr uint64_t kMaxObjFileBytes = uint64_t(2) << 30;
constexpr size_t kMaxFaceCorners = 1 << 16;

struct Line {
  const char* p;
  const char* end;

  void skipSpace() {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
  }
  bool atEnd() {
    skipSpace();
    return p >= end;
  }
  std::string word() {
    skipSpace();
    const char* start = p;
    while (p < end && *p != ' ' && *p != '\t' && *p != '\r') ++p;
    return std::string(start, p);
  }
  // The rest of the line, trimmed (names may contain spaces).
  std::string rest() {
    skipSpace();
    const char* e = end;
    while (e > p && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) --e;
    return std::string(p, e);
  }
  bool number(double* out) {
    skipSpace();
    if (p < end && *p == '+') ++p;  // from_chars does not take a leading '+'
    auto result = std::from_chars(p, end, *out);
    if (result.ec != std::errc()) return false;
    p = result.ptr;
    return p >= end || *p == ' ' || *p == '\t' || *p == '\r';
  }
  // An OBJ index ("12", "-3"); 0 and overflow are errors. Stops at '/' or space.
  bool index(long long* out) {
    auto result = std::from_chars(p, end, *out);
    if (result.ec != std::errc() || *out == 0) return false;
    p = result.ptr;
    return true;
  }
};

Status readFileBytes(const std::string& path, std::string& out) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return Status::error("cannot open (" + std::string(std::strerror(errno)) + ")");
  if (!S_ISREG(st.st_mode)) return Status::error("not a regular file");
  if (uint64_t(st.st_size) > kMaxObjFileBytes) return Status::error("file too large (over 2 GiB)");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Status::error("cannot open (" + std::string(std::strerror(errno)) + ")");
  out.resize(size_t(st.st_size));
  size_t got = out.empty() ? 0 : std::fread(out.data(), 1, out.size(), f);
  std::fclose(f);
  if (got != out.size()) return Status::error("short read");
  return Status();
}

// Materials of one .mtl text, appended to model.materials; name -> index in `by_name`.
void parseMtl(const std::string& text, const std::string& file, Model& model, std::map<std::string, int>& by_name) {
  const char* p = text.data();
  const char* end = p + text.size();
  int current = -1;
  size_t line_number = 0;
  while (p < end) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
    if (!eol) eol = end;
    Line line{p, eol};
    p = eol < end ? eol + 1 : end;
    ++line_number;
    std::string keyword = line.word();
    if (keyword == "newmtl") {
      Material m;
      m.name = line.rest();
      current = int(model.materials.size());
      by_name[m.name] = current;
      model.materials.push_back(std::move(m));
      continue;
    }
    if (current < 0) continue;
    Material& m = model.materials[size_t(current)];
    double v[3];
    if (keyword == "Kd") {
      if (line.number(&v[0]) && line.number(&v[1]) && line.number(&v[2]) && std::isfinite(v[0] + v[1] + v[2]))
        for (int k = 0; k < 3; ++k) m.base_color[k] = float(std::min(1.0, std::max(0.0, v[k])));
      else
        model.warnings.push_back(file + " line " + std::to_string(line_number) + ": malformed Kd ignored");
    } else if (keyword == "d" || keyword == "Tr") {
      if (line.number(&v[0]) && std::isfinite(v[0])) {
        double alpha = keyword == "d" ? v[0] : 1.0 - v[0];
        m.base_color[3] = float(std::min(1.0, std::max(0.0, alpha)));
      }
    } else if (keyword == "Pm") {  // PBR extension of MTL
      if (line.number(&v[0]) && std::isfinite(v[0])) m.metallic = float(std::min(1.0, std::max(0.0, v[0])));
    } else if (keyword == "Pr") {
      if (line.number(&v[0]) && std::isfinite(v[0])) m.roughness = float(std::min(1.0, std::max(0.0, v[0])));
    }
  }
}

// Builds one primitive of the current component: OBJ's separate v/vt/vn index spaces become
// one vertex per distinct (v, vt, vn) corner.
struct Corner {
  long long v, vt, vn;  // 0-based; -1 when absent
  bool operator==(const Corner& o) const { return v == o.v && vt == o.vt && vn == o.vn; }
};
struct CornerHash {
  size_t operator()(const Corner& c) const {
    return size_t(uint64_t(c.v) * 0x9E3779B97F4A7C15ull ^ uint64_t(c.vt + 1) * 0xC2B2AE3D27D4EB4Full ^
                  uint64_t(c.vn + 1) * 0x165667B19E3779F9ull);
  }
};

struct PrimitiveBuilder {
  Primitive primitive;
  std::unordered_map<Corner, uint32_t, CornerHash> corner_to_vertex;
  bool all_normals = true;
  bool all_uvs = true;

  uint32_t vertex(long long v, long long vt, long long vn, const std::vector<float>& positions,
                  const std::vector<float>& colors, const std::vector<float>& uvs, const std::vector<float>& normals) {
    auto [it, inserted] = corner_to_vertex.emplace(Corner{v, vt, vn}, uint32_t(primitive.vertexCount()));
    if (!inserted) return it->second;
    uint32_t index = it->second;
    primitive.positions.insert(primitive.positions.end(), positions.begin() + v * 3, positions.begin() + v * 3 + 3);
    if (!colors.empty()) primitive.colors.insert(primitive.colors.end(), colors.begin() + v * 4, colors.begin() + v * 4 + 4);
    if (vt >= 0) primitive.uvs.insert(primitive.uvs.end(), uvs.begin() + vt * 2, uvs.begin() + vt * 2 + 2);
    else primitive.uvs.insert(primitive.uvs.end(), {0.f, 0.f}), all_uvs = false;
    if (vn >= 0) primitive.normals.insert(primitive.normals.end(), normals.begin() + vn * 3, normals.begin() + vn * 3 + 3);
    else primitive.normals.insert(primitive.normals.end(), {0.f, 0.f, 0.f}), all_normals = false;
    return index;
  }

  Primitive finish() {
    if (!all_normals) primitive.normals.clear();
    if (!all_uvs) primitive.uvs.clear();
    return std::move(primitive);
  }
};

}  // namespace

Result<Model> readObjFromMemory(const char* text, size_t size, const std::string& mtl_dir,
                                const std::string& default_name, const ReadOptions& options) {
  (void)options;
  Model model;
  std::map<std::string, int> materials;
  std::vector<float> positions, colors, uvs, normals;

  // The component being filled: its name, and one builder per material used in it.
  std::string name = default_name;
  std::vector<std::pair<int, PrimitiveBuilder>> builders;  // (material, builder), in first-use order
  int material = -1;
  size_t unknown = 0;
  std::string first_unknown;
  size_t skipped_faces = 0;

  auto flush = [&]() {
    Mesh mesh;
    mesh.name = name;
    for (auto& [mat, builder] : builders) {
      if (builder.primitive.indices.empty()) continue;
      Primitive p = builder.finish();
      p.material = mat;
      mesh.primitives.push_back(std::move(p));
    }
    builders.clear();
    if (mesh.primitives.empty()) return;
    Component c;
    c.name = name;
    c.id = "obj-" + std::to_string(model.components.size());
    c.mesh = int32_t(model.meshes.size());
    model.meshes.push_back(std::move(mesh));
    model.components.push_back(std::move(c));
  };
  auto hasFaces = [&]() {
    for (auto& b : builders)
      if (!b.second.primitive.indices.empty()) return true;
    return false;
  };

  const char* p = text;
  const char* end = text + size;
  size_t line_number = 0;
  std::vector<std::array<long long, 3>> face;
  while (p < end) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
    if (!eol) eol = end;
    Line line{p, eol};
    p = eol < end ? eol + 1 : end;
    ++line_number;
    auto where = [&]() { return "line " + std::to_string(line_number); };
    line.skipSpace();
    if (line.p >= line.end || *line.p == '#') continue;
    std::string keyword = line.word();
    if (keyword == "v") {
      double x, y, z;
      if (!line.number(&x) || !line.number(&y) || !line.number(&z)) return Status::error(where() + ": malformed vertex");
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return Status::error(where() + ": non-finite (NaN or infinite) vertex");
      positions.insert(positions.end(), {float(x), float(y), float(z)});
      // Optional "w" or "r g b": three more numbers are a colour (a common extension).
      double extra[3];
      int count = 0;
      while (count < 3 && !line.atEnd() && line.number(&extra[count])) ++count;
      if (count == 3) {
        if (colors.empty() && positions.size() > 3) colors.assign((positions.size() / 3 - 1) * 4, 1.f);
        for (int k = 0; k < 3; ++k) colors.push_back(std::isfinite(extra[k]) ? float(std::min(1.0, std::max(0.0, extra[k]))) : 1.f);
        colors.push_back(1.f);
      } else if (!colors.empty()) {
        colors.insert(colors.end(), {1.f, 1.f, 1.f, 1.f});
      }
    } else if (keyword == "vn") {
      double x, y, z;
      if (!line.number(&x) || !line.number(&y) || !line.number(&z)) return Status::error(where() + ": malformed normal");
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return Status::error(where() + ": non-finite normal");
      normals.insert(normals.end(), {float(x), float(y), float(z)});
    } else if (keyword == "vt") {
      double u, v = 0;
      if (!line.number(&u)) return Status::error(where() + ": malformed texture coordinate");
      if (!line.atEnd() && !line.number(&v)) return Status::error(where() + ": malformed texture coordinate");
      if (!std::isfinite(u) || !std::isfinite(v)) return Status::error(where() + ": non-finite texture coordinate");
      uvs.insert(uvs.end(), {float(u), float(v)});
    } else if (keyword == "f") {
      face.clear();
      const long long nv = (long long)(positions.size() / 3), nt = (long long)(uvs.size() / 2), nn = (long long)(normals.size() / 3);
      while (!line.atEnd()) {
        if (face.size() >= kMaxFaceCorners) return Status::error(where() + ": face with too many corners");
        long long idx[3] = {0, 0, 0};
        long long limits[3] = {nv, nt, nn};
        const char* names[3] = {"vertex", "texture coordinate", "normal"};
        for (int k = 0; k < 3; ++k) {
          if (k > 0) {
            if (line.p >= line.end || *line.p != '/') break;
            ++line.p;
            if (line.p < line.end && *line.p == '/') continue;  // v//vn: no texture coordinate
          }
          if (line.p < line.end && (*line.p == ' ' || *line.p == '\t' || *line.p == '\r')) break;
          long long value;
          if (!line.index(&value)) return Status::error(where() + ": malformed face index");
          long long resolved = value > 0 ? value - 1 : limits[k] + value;
          if (resolved < 0 || resolved >= limits[k])
            return Status::error(where() + ": " + names[k] + " index " + std::to_string(value) + " out of range (" +
                                 std::to_string(limits[k]) + " defined)");
          idx[k] = resolved + 1;  // keep 0 for "absent"
        }
        if (line.p < line.end && *line.p != ' ' && *line.p != '\t' && *line.p != '\r')
          return Status::error(where() + ": malformed face");
        face.push_back({idx[0] - 1, idx[1] - 1, idx[2] - 1});
      }
      if (face.size() < 3) {
        ++skipped_faces;
        continue;
      }
      PrimitiveBuilder* builder = nullptr;
      for (auto& b : builders)
        if (b.first == material) builder = &b.second;
      if (!builder) builder = &builders.emplace_back(material, PrimitiveBuilder{}).second;
      uint32_t corner[3];
      uint32_t first = builder->vertex(face[0][0], face[0][1], face[0][2], positions, colors, uvs, normals);
      uint32_t previous = builder->vertex(face[1][0], face[1][1], face[1][2], positions, colors, uvs, normals);
      for (size_t k = 2; k < face.size(); ++k) {
        uint32_t current = builder->vertex(face[k][0], face[k][1], face[k][2], positions, colors, uvs, normals);
        corner[0] = first, corner[1] = previous, corner[2] = current;
        builder->primitive.indices.insert(builder->primitive.indices.end(), corner, corner + 3);
        previous = current;
      }
    } else if (keyword == "o" || keyword == "g") {
      std::string next = line.rest();
      if (next.empty()) next = default_name;
      if (hasFaces()) {
        flush();
        name = next;
      } else if (keyword == "o" || next != "default") {
        name = next;  // an o/g pair with no faces between names one component
      }
    } else if (keyword == "usemtl") {
      std::string m = line.rest();
      auto it = materials.find(m);
      if (it == materials.end()) {
        // Unknown material: keep the name so the component still shows it apart.
        Material fallback;
        fallback.name = m;
        materials[m] = int(model.materials.size());
        model.materials.push_back(fallback);
        model.warnings.push_back(where() + ": material '" + m + "' not defined in any mtllib; using white");
        it = materials.find(m);
      }
      material = it->second;
    } else if (keyword == "mtllib") {
      std::string file = line.rest();
      if (mtl_dir.empty()) {
        model.warnings.push_back(where() + ": mtllib '" + file + "' not read (no folder)");
        continue;
      }
      std::string mtl_text;
      std::string mtl_path = (std::filesystem::path(mtl_dir) / file).string();
      Status status = readFileBytes(mtl_path, mtl_text);
      if (!status.ok()) {
        model.warnings.push_back(where() + ": mtllib '" + file + "': " + status.message());
        continue;
      }
      parseMtl(mtl_text, file, model, materials);
    } else if (keyword == "s" || keyword == "l" || keyword == "p" || keyword == "vp" || keyword == "usemap" ||
               keyword == "maplib" || keyword == "shadow_obj" || keyword == "trace_obj") {
      // smoothing groups, lines, points, free-form data: nothing for a triangle mesh
    } else {
      if (unknown++ == 0) first_unknown = keyword.substr(0, 32) + "' at " + where();
    }
  }
  flush();
  if (skipped_faces) model.warnings.push_back(std::to_string(skipped_faces) + " faces with fewer than 3 vertices skipped");
  if (unknown) model.warnings.push_back(std::to_string(unknown) + " unknown statements ignored (first: '" + first_unknown + ")");
  if (unknown > 0 && positions.empty() && model.components.empty())
    return Status::error("not an OBJ file (no vertices; first unknown statement '" + first_unknown + ")");
  std::string problem = checkModel(model);
  if (!problem.empty()) return Status::error(problem);
  return model;
}

Result<Model> readObj(const std::string& path, const ReadOptions& options) {
  std::string text;
  MEPACK_RETURN_IF_ERROR(readFileBytes(path, text));
  if (text.empty()) return Status::error("empty file");
  if (std::memchr(text.data(), '\0', std::min<size_t>(text.size(), 4096)))
    return Status::error("not an OBJ file (binary data)");
  std::filesystem::path p(path);
  std::string dir = p.parent_path().string();
  if (dir.empty()) dir = ".";
  return readObjFromMemory(text.data(), text.size(), dir, p.stem().string(), options);
}

}  // namespace mepack
