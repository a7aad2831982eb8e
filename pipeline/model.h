// mepack data model: a model is a list of components over shared meshes and materials.
//
// Plain structs, flat arrays and references by index, as glTF itself does. Sharing a mesh
// index between components *is* instancing: every stage that merges geometry does it by
// pointing components at one mesh and adjusting their transforms.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mepack {

// Column-major 4x4 matrix (glTF node.matrix convention): element (row r, column c) is m[c * 4 + r].
// Maps a component's local coordinates (metres) to world coordinates (metres, Y up as in glTF).
using Transform = std::array<double, 16>;

constexpr Transform kIdentityTransform = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

enum class PropertyType : uint8_t { String, Real, Integer, Boolean };

// One property of a component: IFC property sets and quantity sets, glTF extras.
struct Property {
  std::string set;    // property set name, e.g. "Pset_PipeSegmentTypeCommon"; "" for loose extras
  std::string name;   // e.g. "NominalDiameter"
  std::string value;  // canonical text of the value ("0.05", "TRUE", "Steel")
  std::string unit;   // e.g. "m", "kg", "" when unitless or unknown
  PropertyType type = PropertyType::String;

  bool operator==(const Property& other) const {
    return set == other.set && name == other.name && value == other.value && unit == other.unit &&
           type == other.type;
  }
};

struct Material {
  std::string name;
  std::array<float, 4> base_color = {1.f, 1.f, 1.f, 1.f};  // linear RGBA, 0..1; alpha < 1 means blended
  float metallic = 0.f;                                    // 0..1
  float roughness = 1.f;                                   // 0..1
  bool double_sided = false;
};

// An indexed triangle list with one material. Attributes are per vertex and either empty or full.
struct Primitive {
  std::vector<float> positions;   // x, y, z per vertex, metres, local frame
  std::vector<float> normals;     // x, y, z per vertex, unit length; empty when absent
  std::vector<float> uvs;         // u, v per vertex; empty when absent
  std::vector<float> colors;      // r, g, b, a per vertex, 0..1; empty when absent
  std::vector<uint32_t> indices;  // three per triangle, each < vertexCount()
  int32_t material = -1;          // index into Model::materials, -1 for the default material

  size_t vertexCount() const { return positions.size() / 3; }
  size_t triangleCount() const { return indices.size() / 3; }
};

// A geometry that components reference. Usually one primitive; several when a product has
// parts of different materials.
struct Mesh {
  std::string name;
  std::vector<Primitive> primitives;

  size_t vertexCount() const;
  size_t triangleCount() const;
};

// One building-services product (pipe segment, fitting, valve, ...): a glTF node on output.
struct Component {
  std::string name;             // human-readable name ("Pipe Types:Standard:1234")
  std::string id;               // stable id: IFC GlobalId where there is one, else a generated one
  std::string ifc_class;        // e.g. "IfcPipeSegment"; "" when unknown
  std::string predefined_type;  // IFC PredefinedType, e.g. "RIGIDSEGMENT"
  std::string object_type;      // IFC ObjectType (user-defined type)
  std::string type_name;        // name of the IFC type object, e.g. "Standard"
  std::string storey;           // name of the containing storey
  std::vector<std::string> systems;   // names of the systems the product is assigned to
  std::vector<Property> properties;   // in a stable order: set by set, as read
  Transform transform = kIdentityTransform;  // local to world
  int32_t mesh = -1;                  // index into Model::meshes, -1 when the component has no geometry
  std::vector<int32_t> lod_meshes;    // coarser levels of detail, finest first (written as MSFT_lod)
};

struct Model {
  std::vector<Component> components;
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Property> properties;  // model-level metadata (project, schema, authoring tool)
  std::vector<std::string> warnings; // survivable problems met while reading, one line each

  size_t triangleCount() const;          // stored triangles: each mesh once
  size_t instancedTriangleCount() const; // drawn triangles: each component's mesh
  size_t vertexCount() const;            // stored vertices
};

// Transform helpers (double precision; positions are converted at the boundary).
Transform multiply(const Transform& a, const Transform& b);  // a * b: apply b first
Transform translation(double x, double y, double z);
// Inverse of a rigid or affine transform; returns false (and identity) when singular.
bool invert(const Transform& t, Transform& out);
std::array<double, 3> transformPoint(const Transform& t, const std::array<double, 3>& p);
std::array<double, 3> transformDirection(const Transform& t, const std::array<double, 3>& d);
bool isIdentity(const Transform& t, double tolerance = 1e-12);

struct Bounds {
  std::array<float, 3> min = {0, 0, 0};
  std::array<float, 3> max = {0, 0, 0};
  bool empty = true;
};
Bounds computeBounds(const Primitive& primitive);
Bounds computeBounds(const Mesh& mesh);

// Bytes that a model's stored geometry takes as raw float/uint32 arrays, by kind.
struct ByteBreakdown {
  size_t positions = 0;
  size_t normals = 0;
  size_t uvs = 0;
  size_t colors = 0;
  size_t indices = 0;
  size_t properties = 0;  // UTF-8 bytes of all property sets, names and values
  size_t total() const { return positions + normals + uvs + colors + indices + properties; }
};
ByteBreakdown byteBreakdown(const Model& model);

}  // namespace mepack
