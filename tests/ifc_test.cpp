// IFC import: fixtures with known units and geometry, the shared real models, malformed input.
#include "formats/ifc_reader.h"

#include "assets/generator/mep_generator.h"
#include "formats/ifc_writer.h"
#include "formats/model_io.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <unordered_map>

#include <gtest/gtest.h>

#include "tests/test_support.h"

using namespace mepack;

namespace {

std::string fixture(const std::string& name) { return test::sourceDir() + "/assets/fixtures/" + name; }

using test::readText;

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

const Component* findComponent(const Model& model, const std::string& id) {
  for (const auto& c : model.components)
    if (c.id == id) return &c;
  return nullptr;
}

const Property* findProperty(const Component& c, const std::string& set, const std::string& name) {
  for (const auto& p : c.properties)
    if (p.set == set && p.name == name) return &p;
  return nullptr;
}

// World-space bounds of a component: its mesh through its transform.
Bounds worldBounds(const Model& model, const Component& c) {
  Bounds b;
  if (c.mesh < 0) return b;
  for (const auto& prim : model.meshes[c.mesh].primitives) {
    for (size_t v = 0; v < prim.vertexCount(); ++v) {
      auto p = transformPoint(c.transform, {prim.positions[3 * v], prim.positions[3 * v + 1], prim.positions[3 * v + 2]});
      for (int k = 0; k < 3; ++k) {
        float x = static_cast<float>(p[k]);
        if (b.empty || x < b.min[k]) b.min[k] = x;
        if (b.empty || x > b.max[k]) b.max[k] = x;
      }
      b.empty = false;
    }
  }
  return b;
}

// World-space triangle corners of a component (a triangle soup).
std::vector<std::array<double, 3>> worldCorners(const Model& model, const Component& c) {
  std::vector<std::array<double, 3>> out;
  if (c.mesh < 0) return out;
  for (const auto& prim : model.meshes[c.mesh].primitives)
    for (uint32_t i : prim.indices)
      out.push_back(transformPoint(c.transform, {prim.positions[3 * i], prim.positions[3 * i + 1], prim.positions[3 * i + 2]}));
  return out;
}

double soupArea(const std::vector<std::array<double, 3>>& corners) {
  double area = 0;
  for (size_t t = 0; t + 2 < corners.size(); t += 3) {
    const auto &a = corners[t], &b = corners[t + 1], &c = corners[t + 2];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  return area;
}

// Largest distance from a point of `a` to the nearest point of `b` (grid of tolerance-sized cells).
double maxNearestDistance(const std::vector<std::array<double, 3>>& a, const std::vector<std::array<double, 3>>& b,
                          double cell) {
  auto key = [cell](const std::array<double, 3>& p, int dx, int dy, int dz) {
    int64_t x = static_cast<int64_t>(std::floor(p[0] / cell)) + dx;
    int64_t y = static_cast<int64_t>(std::floor(p[1] / cell)) + dy;
    int64_t z = static_cast<int64_t>(std::floor(p[2] / cell)) + dz;
    return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791);
  };
  std::unordered_multimap<int64_t, size_t> grid;
  for (size_t i = 0; i < b.size(); ++i) grid.emplace(key(b[i], 0, 0, 0), i);
  double worst = 0;
  for (const auto& p : a) {
    double best = cell * 10;  // "far": no point in the neighbouring cells
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto range = grid.equal_range(key(p, dx, dy, dz));
          for (auto it = range.first; it != range.second; ++it) {
            const auto& q = b[it->second];
            double d = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
            best = std::min(best, d);
          }
        }
    worst = std::max(worst, best);
  }
  return worst;
}

// --- A minimal reading of the STEP text itself, to check property values against the file ---

// Decodes STEP string escapes used by the exporters: '' and \X2\hhhh...\X0\ (UTF-16 code units).
std::string decodeStepString(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 4, "\\X2\\") == 0) {
      i += 4;
      while (i + 4 <= s.size() && s.compare(i, 4, "\\X0\\") != 0) {
        unsigned c = std::stoul(s.substr(i, 4), nullptr, 16);
        if (c < 0x80) out += static_cast<char>(c);
        else if (c < 0x800) { out += static_cast<char>(0xC0 | (c >> 6)); out += static_cast<char>(0x80 | (c & 0x3F)); }
        else { out += static_cast<char>(0xE0 | (c >> 12)); out += static_cast<char>(0x80 | ((c >> 6) & 0x3F)); out += static_cast<char>(0x80 | (c & 0x3F)); }
        i += 4;
      }
      i += 3;
    } else if (s[i] == '\'' && i + 1 < s.size() && s[i + 1] == '\'') {
      out += '\'';
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

struct StepProperty {
  std::string set, name, value_type, value;
};

// The single-value properties of the product with `global_id`, as written in the file.
std::vector<StepProperty> propertiesInText(const std::string& text, const std::string& global_id) {
  std::map<int, std::string> lines;
  std::istringstream in(text);
  std::string line;
  std::regex entity(R"(^#(\d+)\s*=\s*(.*);\s*$)");
  std::smatch m;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (std::regex_match(line, m, entity)) lines[std::stoi(m[1])] = m[2];
  }
  int product = -1;
  for (const auto& [id, body] : lines)
    if (body.find("('" + global_id + "'") != std::string::npos) { product = id; break; }
  std::vector<StepProperty> out;
  if (product < 0) return out;
  std::regex rel(R"(^IFCRELDEFINESBYPROPERTIES\('[^']*',[^,]*,[^,]*,[^,]*,\(([^)]*)\),#(\d+)\)$)");
  std::regex pset(R"(^IFCPROPERTYSET\('[^']*',[^,]*,'((?:[^']|'')*)',[^,]*,\(([^)]*)\)\)$)");
  std::regex single(R"(^IFCPROPERTYSINGLEVALUE\('((?:[^']|'')*)',[^,]*,(\w+)\((.*)\),[^,]*\)$)");
  for (const auto& [id, body] : lines) {
    if (!std::regex_match(body, m, rel)) continue;
    std::string related = m[1];
    int pset_id = std::stoi(m[2]);
    std::set<int> related_ids;
    std::regex ref(R"(#(\d+))");
    for (auto it = std::sregex_iterator(related.begin(), related.end(), ref); it != std::sregex_iterator(); ++it)
      related_ids.insert(std::stoi((*it)[1]));
    if (!related_ids.count(product)) continue;
    std::smatch ps;
    const std::string& pset_body = lines[pset_id];
    if (!std::regex_match(pset_body, ps, pset)) continue;
    std::string set_name = decodeStepString(ps[1]);
    std::string refs = ps[2];
    for (auto it = std::sregex_iterator(refs.begin(), refs.end(), ref); it != std::sregex_iterator(); ++it) {
      std::smatch pv;
      const std::string& prop_body = lines[std::stoi((*it)[1])];
      if (!std::regex_match(prop_body, pv, single)) continue;
      std::string value = pv[3];
      if (value.size() >= 2 && value.front() == '\'') value = decodeStepString(value.substr(1, value.size() - 2));
      out.push_back({set_name, decodeStepString(pv[1]), pv[2], value});
    }
  }
  return out;
}

// Compares what readIfc returned for a product with the property text of the file.
void expectPropertiesMatchText(const Model& model, const std::string& text, const std::string& global_id,
                               size_t min_properties) {
  const Component* c = findComponent(model, global_id);
  ASSERT_NE(c, nullptr) << global_id;
  std::vector<StepProperty> expected = propertiesInText(text, global_id);
  ASSERT_GE(expected.size(), min_properties) << global_id;
  for (const auto& e : expected) {
    const Property* p = findProperty(*c, e.set, e.name);
    ASSERT_NE(p, nullptr) << global_id << " " << e.set << "." << e.name;
    if (e.value_type == "IFCBOOLEAN") {
      EXPECT_EQ(p->value, e.value == ".T." ? "TRUE" : "FALSE") << e.name;
      EXPECT_EQ(p->type, PropertyType::Boolean);
    } else if (p->type == PropertyType::Real || p->type == PropertyType::Integer) {
      EXPECT_NEAR(std::stod(p->value), std::stod(e.value), 1e-9 * std::max(1.0, std::fabs(std::stod(e.value))))
          << e.set << "." << e.name;
    } else {
      EXPECT_EQ(p->value, e.value) << e.set << "." << e.name;
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Hand-written fixtures

TEST(IfcReader, MillimetreFixtureComesOutInMetresWithYUp) {
  auto r = readIfc(fixture("tiny_mm.ifc"));
  ASSERT_TRUE(r.ok()) << r.error();
  const Model& model = r.value();
  ASSERT_EQ(model.components.size(), 3u);  // the opening element is not output
  const Component* pipe = findComponent(model, "0PipeSegment1000000000");
  ASSERT_NE(pipe, nullptr);
  // Box 100 x 200 x 1000 mm at (1000, 2000, 500) mm, IFC Z up -> glTF (x, z, -y).
  Bounds b = worldBounds(model, *pipe);
  EXPECT_NEAR(b.min[0], 0.95, 1e-6);
  EXPECT_NEAR(b.max[0], 1.05, 1e-6);
  EXPECT_NEAR(b.min[1], 0.5, 1e-6);
  EXPECT_NEAR(b.max[1], 1.5, 1e-6);
  EXPECT_NEAR(b.min[2], -2.1, 1e-6);
  EXPECT_NEAR(b.max[2], -1.9, 1e-6);
  // Geometry stays in the product frame: the mesh is centred on the origin in x and y.
  Bounds local = computeBounds(model.meshes[pipe->mesh]);
  EXPECT_NEAR(local.min[0], -0.05, 1e-6);
  EXPECT_NEAR(local.max[2], 1.0, 1e-6);
}

TEST(IfcReader, FeetFixtureComesOutInMetres) {
  auto r = readIfc(fixture("tiny_ft.ifc"));
  ASSERT_TRUE(r.ok()) << r.error();
  const Component* pipe = findComponent(r.value(), "0PipeSegment1000000000");
  ASSERT_NE(pipe, nullptr);
  // Box 0.5 x 1 x 5 ft at (3, 6, 2) ft.
  Bounds b = worldBounds(r.value(), *pipe);
  const double ft = 0.3048;
  EXPECT_NEAR(b.min[0], 2.75 * ft, 1e-6);
  EXPECT_NEAR(b.max[0], 3.25 * ft, 1e-6);
  EXPECT_NEAR(b.min[1], 2 * ft, 1e-6);
  EXPECT_NEAR(b.max[1], 7 * ft, 1e-6);
  EXPECT_NEAR(b.min[2], -6.5 * ft, 1e-6);
  EXPECT_NEAR(b.max[2], -5.5 * ft, 1e-6);
  const Property* d = findProperty(*pipe, "Pset_PipeSegmentTypeCommon", "NominalDiameter");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->value, "0.5");
  EXPECT_EQ(d->unit, "ft");
}

TEST(IfcReader, FixtureMetadataIsComplete) {
  auto r = readIfc(fixture("tiny_mm.ifc"));
  ASSERT_TRUE(r.ok()) << r.error();
  const Model& model = r.value();
  const Component* pipe = findComponent(model, "0PipeSegment1000000000");
  ASSERT_NE(pipe, nullptr);
  EXPECT_EQ(pipe->ifc_class, "IfcPipeSegment");
  EXPECT_EQ(pipe->name, "Pipe 1");
  EXPECT_EQ(pipe->predefined_type, "RIGIDSEGMENT");
  EXPECT_EQ(pipe->storey, "Level 1");
  EXPECT_EQ(pipe->systems, std::vector<std::string>{"Heating supply"});
  ASSERT_EQ(pipe->properties.size(), 3u);
  EXPECT_EQ(pipe->properties[0], (Property{"Pset_PipeSegmentTypeCommon", "NominalDiameter", "100", "mm", PropertyType::Real}));
  EXPECT_EQ(pipe->properties[1], (Property{"Pset_PipeSegmentTypeCommon", "WorkingPressure", "600000", "Pa", PropertyType::Real}));
  EXPECT_EQ(pipe->properties[2], (Property{"Pset_PipeSegmentTypeCommon", "Reference", "DN50", "", PropertyType::String}));
  // Colour from the IfcStyledItem: blue, 50 % transparent.
  ASSERT_EQ(model.meshes[pipe->mesh].primitives.size(), 1u);
  int32_t material = model.meshes[pipe->mesh].primitives[0].material;
  ASSERT_GE(material, 0);
  EXPECT_EQ(model.materials[material].name, "Blue steel");
  EXPECT_FLOAT_EQ(model.materials[material].base_color[2], 1.f);
  EXPECT_FLOAT_EQ(model.materials[material].base_color[0], 0.f);
  EXPECT_FLOAT_EQ(model.materials[material].base_color[3], 0.5f);
  // Type object: name and property sets.
  const Component* valve = findComponent(model, "0Valve1000000000000000");
  ASSERT_NE(valve, nullptr);
  EXPECT_EQ(valve->type_name, "Ball valve DN50");
  EXPECT_EQ(valve->predefined_type, "ISOLATING");
  ASSERT_NE(findProperty(*valve, "Pset_ValveTypeCommon", "Size"), nullptr);
}

TEST(IfcReader, MappedItemsShareOneMeshWithTheirOwnTransforms) {
  auto r = readIfc(fixture("tiny_mm.ifc"));
  ASSERT_TRUE(r.ok()) << r.error();
  const Model& model = r.value();
  const Component* v1 = findComponent(model, "0Valve1000000000000000");
  const Component* v2 = findComponent(model, "0Valve2000000000000000");
  ASSERT_NE(v1, nullptr);
  ASSERT_NE(v2, nullptr);
  EXPECT_GE(v1->mesh, 0);
  EXPECT_EQ(v1->mesh, v2->mesh);
  EXPECT_EQ(model.meshes.size(), 2u);
  // Valve 2 is turned 90 degrees about IFC's Z (glTF's Y) and placed at (0, 3, 0) m in IFC.
  Bounds b2 = worldBounds(model, *v2);
  EXPECT_NEAR(b2.min[0], -0.075, 1e-6);
  EXPECT_NEAR(b2.max[1], 0.3, 1e-6);
  EXPECT_NEAR(b2.min[2], -3.075, 1e-6);
  IfcReadOptions unshared;
  unshared.share_mapped_items = false;
  auto r2 = readIfc(fixture("tiny_mm.ifc"), unshared);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2.value().meshes.size(), 3u);
}

// ---------------------------------------------------------------------------------------------
// Malformed input

TEST(IfcReader, NonIfcFileGetsAOneLineError) {
  test::TempDir dir;
  writeText(dir.file("model.ifc"), "solid cube\nfacet normal 0 0 1\n");
  auto r = readIfc(dir.file("model.ifc"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("not an IFC file"), std::string::npos) << r.error();
  EXPECT_EQ(r.error().find('\n'), std::string::npos);
  auto missing = readIfc(dir.file("absent.ifc"));
  EXPECT_FALSE(missing.ok());
}

TEST(IfcReader, TruncatedFilesFailCleanly) {
  std::string text = readText(fixture("tiny_mm.ifc"));
  ASSERT_GT(text.size(), 1000u);
  test::TempDir dir;
  for (size_t cut : {size_t(20), text.size() / 3, text.size() / 2, text.size() - 30}) {
    writeText(dir.file("cut.ifc"), text.substr(0, cut));
    auto r = readIfc(dir.file("cut.ifc"));
    EXPECT_FALSE(r.ok()) << "cut at " << cut;
    if (!r.ok()) {
      EXPECT_EQ(r.error().find('\n'), std::string::npos);
    }
  }
}

TEST(IfcReader, UnknownEntitiesAndBrokenReferencesNeverCrash) {
  std::string text = readText(fixture("tiny_mm.ifc"));
  test::TempDir dir;
  // An unknown entity, a reference to nothing, and a representation map that maps itself.
  std::string broken = text;
  broken.replace(broken.find("#250="), 0, "#900=IFCNOTANENTITY('x',#1);\n#901=IFCVALVE('0Broken000000000000001',$,'B',$,$,#999,#214,$,.ISOLATING.);\n");
  broken.replace(broken.find("#202=IFCSHAPEREPRESENTATION(#23,'Body','SweptSolid',(#203));"),
                 std::string("#202=IFCSHAPEREPRESENTATION(#23,'Body','SweptSolid',(#203));").size(),
                 "#202=IFCSHAPEREPRESENTATION(#23,'Body','MappedRepresentation',(#216));");
  writeText(dir.file("broken.ifc"), broken);
  auto r = readIfc(dir.file("broken.ifc"));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_FALSE(r.value().warnings.empty());
  // The pipe, whose geometry is intact, is still imported.
  const Component* pipe = findComponent(r.value(), "0PipeSegment1000000000");
  ASSERT_NE(pipe, nullptr);
  EXPECT_GE(pipe->mesh, 0);
  // Byte flips all over the fixture: any result is fine as long as nothing crashes.
  for (size_t step = 0; step < 24; ++step) {
    std::string mutated = text;
    for (size_t i = 200 + step * 37; i < mutated.size(); i += 211) mutated[i] = "()#,'.$9"[(i + step) % 8];
    writeText(dir.file("mutated.ifc"), mutated);
    auto m = readIfc(dir.file("mutated.ifc"));
    if (!m.ok()) {
      EXPECT_EQ(m.error().find('\n'), std::string::npos);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Shared real models

TEST(IfcReaderSharedModels, EveryIfcModelImportsWithGeometryAndWritesValidGltf) {
  const std::vector<std::string> models = {
      "eneff-bim/1.2_BoilerGasRadiatorDomesticHotWater.ifc", "eneff-bim/2.2_HeatPumpFloorHeating.ifc",
      "eneff-bim/4.1_AHUheating_VDI6020.ifc",                 "eneff-bim/UseCase1_1_BoilerGasRadiator_IFC2x3.ifc",
      "bim2sim/hvac_heating.ifc",                             "bim2sim/Elektro_080729.ifc",
      "buildingsmart-duplex/Duplex_Electrical_20121207.ifc",  "bimserver-testfiles/PART02_Wilfer_200302_20070209_IFC.ifc",
      "bimserver-testfiles/AC11-Institute-Var-2-IFC.ifc",     "web-ifc/AC20-FZK-Haus.ifc"};
  size_t found = 0;
  test::TempDir dir;
  for (const auto& relative : models) {
    std::string path = test::sharedModel(relative);
    if (path.empty()) continue;
    ++found;
    auto r = readIfc(path);
    ASSERT_TRUE(r.ok()) << relative << ": " << r.error();
    const Model& model = r.value();
    size_t with_mesh = 0;
    for (const auto& c : model.components) {
      if (c.mesh >= 0) ++with_mesh;
      EXPECT_FALSE(c.id.empty());
      EXPECT_EQ(c.ifc_class.rfind("Ifc", 0), 0u) << c.ifc_class;
      EXPECT_NE(c.ifc_class, "IfcOpeningElement");
      EXPECT_NE(c.ifc_class, "IfcSpace");
    }
    EXPECT_GT(with_mesh, 0u) << relative;
    EXPECT_GE(with_mesh * 10, model.components.size() * 9) << relative << ": more than 10 % of products without geometry";
    for (const auto& mesh : model.meshes)
      for (const auto& prim : mesh.primitives)
        for (uint32_t i : prim.indices) ASSERT_LT(i, prim.vertexCount()) << relative;
    for (const auto& w : model.warnings) EXPECT_EQ(w.find('\n'), std::string::npos) << w;
    // The glTF written from it passes the Khronos validator.
    std::string glb = dir.file("model.glb");
    Status written = writeModel(model, glb);
    ASSERT_TRUE(written.ok()) << relative << ": " << written.message();
    std::string report;
    EXPECT_EQ(test::validateGltf(glb, &report), 0) << relative << ": " << report.substr(0, 2000);
  }
  if (found == 0) GTEST_SKIP() << "no shared IFC models under " << test::modelsDir();
}

TEST(IfcReaderSharedModels, EnEffPipeAndValvePropertySetsMatchTheFileText) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "eneff-bim/1.2_BoilerGasRadiatorDomesticHotWater.ifc");
  auto r = readIfc(path);
  ASSERT_TRUE(r.ok()) << r.error();
  std::string text = readText(path);
  const std::string pipe_id = "1UKRUSuCz9RQNG51B2B1uB";   // #162 IFCPIPESEGMENT
  const std::string valve_id = "1UKRUSuCz9RQNG51B2B1u7";  // #7646 IFCVALVE
  expectPropertiesMatchText(r.value(), text, pipe_id, 20);
  expectPropertiesMatchText(r.value(), text, valve_id, 20);
  // A few values spelled out, as in the file.
  const Component* pipe = findComponent(r.value(), pipe_id);
  ASSERT_NE(pipe, nullptr);
  EXPECT_EQ(pipe->ifc_class, "IfcPipeSegment");
  const Property* family = findProperty(*pipe, "Other", "Family");
  ASSERT_NE(family, nullptr);
  EXPECT_EQ(family->value, "Pipe Types: Kupfer - Hartgel\xC3\xB6tet");
  const Component* valve = findComponent(r.value(), valve_id);
  ASSERT_NE(valve, nullptr);
  EXPECT_EQ(valve->ifc_class, "IfcValve");
  const Property* poles = findProperty(*valve, "Pset_ElectricalDeviceCommon", "NumberOfPoles");
  ASSERT_NE(poles, nullptr);
  EXPECT_EQ(poles->value, "0");
  EXPECT_EQ(poles->type, PropertyType::Integer);
  const Property* earth = findProperty(*valve, "Pset_ElectricalDeviceCommon", "HasProtectiveEarth");
  ASSERT_NE(earth, nullptr);
  EXPECT_EQ(earth->value, "TRUE");
  EXPECT_FALSE(valve->systems.empty());
  EXPECT_FALSE(valve->storey.empty());
}

TEST(IfcReaderSharedModels, HeatPumpMappedItemsStaySharedAndMatchIfcppWorldGeometry) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "eneff-bim/2.2_HeatPumpFloorHeating.ifc");
  auto r = readIfc(path);
  ASSERT_TRUE(r.ok()) << r.error();
  const Model& model = r.value();
  size_t with_mesh = 0;
  std::set<int32_t> distinct;
  for (const auto& c : model.components)
    if (c.mesh >= 0) { ++with_mesh; distinct.insert(c.mesh); }
  // 89 IfcMappedItem over 14 representation maps: those 89 products need only 14 meshes.
  EXPECT_GE(with_mesh, 120u);
  EXPECT_LE(distinct.size() + 60, with_mesh) << distinct.size() << " meshes for " << with_mesh << " products";

  auto baked = bakeIfcWorldGeometry(path);
  ASSERT_TRUE(baked.ok()) << baked.error();
  std::map<std::string, const IfcBakedProduct*> baked_by_id;
  for (const auto& b : baked.value()) baked_by_id[b.id] = &b;
  size_t compared = 0;
  for (const auto& c : model.components) {
    if (c.mesh < 0) continue;
    auto it = baked_by_id.find(c.id);
    ASSERT_NE(it, baked_by_id.end()) << c.id;
    std::vector<std::array<double, 3>> ours = worldCorners(model, c), theirs;
    for (size_t i = 0; i + 2 < it->second->positions.size(); i += 3)
      theirs.push_back({it->second->positions[i], it->second->positions[i + 1], it->second->positions[i + 2]});
    ASSERT_FALSE(theirs.empty()) << c.id;
    EXPECT_LT(maxNearestDistance(ours, theirs, 1e-3), 1e-4) << c.id << " " << c.ifc_class;
    EXPECT_LT(maxNearestDistance(theirs, ours, 1e-3), 1e-4) << c.id << " " << c.ifc_class;
    double a = soupArea(ours), b = soupArea(theirs);
    EXPECT_NEAR(a, b, 1e-4 * std::max(1.0, b)) << c.id;
    ++compared;
  }
  EXPECT_EQ(compared, with_mesh);
}

// ---------------------------------------------------------------------------------------------
// IFC4 writer: round trips through readIfc

namespace {

Primitive boxPrimitive(float sx, float sy, float sz, int32_t material) {
  Primitive p;
  for (int i = 0; i < 8; ++i) {
    p.positions.push_back((i & 1) ? sx : 0.f);
    p.positions.push_back((i & 2) ? sy : 0.f);
    p.positions.push_back((i & 4) ? sz : 0.f);
  }
  // Outward-facing quads of the unit-cube corner numbering, two triangles each.
  const uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    p.indices.insert(p.indices.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  }
  p.material = material;
  return p;
}

Model handBuiltModel() {
  Model model;
  model.materials.push_back({"Steel", {0.2f, 0.4f, 0.6f, 1.f}, 0.f, 1.f, false});
  model.materials.push_back({"Glass", {0.8f, 0.9f, 1.f, 0.5f}, 0.f, 1.f, false});
  Mesh pipe;
  pipe.name = "pipe";
  pipe.primitives.push_back(boxPrimitive(0.1f, 0.1f, 2.f, 0));
  Mesh valve;
  valve.name = "valve";
  valve.primitives.push_back(boxPrimitive(0.2f, 0.3f, 0.2f, 0));
  valve.primitives.push_back(boxPrimitive(0.05f, 0.05f, 0.5f, 1));
  model.meshes = {pipe, valve};
  for (int i = 0; i < 4; ++i) {
    Component c;
    c.id = ifcGlobalIdFor("pipe-" + std::to_string(i));
    c.name = "Pipe " + std::to_string(i);
    c.ifc_class = "IfcPipeSegment";
    c.predefined_type = "RIGIDSEGMENT";
    c.type_name = "Steel pipe DN100";
    c.storey = i < 2 ? "Level 0" : "Level 1";
    c.systems = {"Heating supply"};
    c.mesh = 0;
    // Turned about Y by i * 30 degrees, then moved.
    double a = i * 3.14159265358979 / 6;
    c.transform = {std::cos(a), 0, -std::sin(a), 0, 0, 1, 0, 0, std::sin(a), 0, std::cos(a), 0, 1.5 * i, 2.8, -4.0, 1};
    c.properties = {{"Pset_PipeSegmentTypeCommon", "NominalDiameter", "0.1", "m", PropertyType::Real},
                    {"Pset_PipeSegmentTypeCommon", "Reference", "DN100 'heavy' \xC3\xBC back\\slash", "", PropertyType::String},
                    {"Flow", "Volume flow", "0.0012", "m3/s", PropertyType::Real},
                    {"Flow", "Segments", "12", "", PropertyType::Integer},
                    {"Flow", "Insulated", "TRUE", "", PropertyType::Boolean}};
    model.components.push_back(c);
  }
  Component v;
  v.id = "not-a-guid-valve";
  v.name = "Valve";
  v.ifc_class = "IfcValve";
  v.predefined_type = "ISOLATING";
  v.object_type = "Ball valve";
  v.mesh = 1;
  v.transform = translation(0, 1, 0);
  model.components.push_back(v);
  Component scaled = v;  // a non-rigid transform: its geometry is baked, the result must match
  scaled.id = ifcGlobalIdFor("scaled");
  scaled.ifc_class = "NotAnIfcClass";
  scaled.transform = {2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0.5, 0, 3, 0, 0, 1};
  model.components.push_back(scaled);
  return model;
}

// Checks that `back` (read from what was written from `original`) has the same components with the
// same world geometry, and that components sharing a mesh still share one.
void expectSameModel(const Model& original, const Model& back, bool check_classes = true) {
  ASSERT_EQ(back.components.size(), original.components.size());
  std::map<std::string, const Component*> by_id;
  for (const auto& c : back.components) by_id[c.id] = &c;
  std::map<int32_t, int32_t> mesh_map;
  for (const auto& o : original.components) {
    auto it = by_id.find(ifcGlobalIdFor(o.id));
    ASSERT_NE(it, by_id.end()) << o.id;
    const Component& b = *it->second;
    if (check_classes) {
      EXPECT_EQ(b.ifc_class, o.ifc_class) << o.id;
    }
    EXPECT_EQ(b.name, o.name);
    EXPECT_EQ(b.object_type, o.object_type);
    EXPECT_EQ(b.predefined_type, o.predefined_type) << o.id;
    EXPECT_EQ(b.type_name, o.type_name);
    EXPECT_EQ(b.systems, o.systems);
    if (!o.storey.empty()) {
      EXPECT_EQ(b.storey, o.storey);
    }
    ASSERT_EQ(b.properties.size(), o.properties.size()) << o.id;
    for (size_t i = 0; i < o.properties.size(); ++i) {
      const Property &p = o.properties[i], &q = b.properties[i];
      EXPECT_EQ(q.set, p.set);
      EXPECT_EQ(q.name, p.name);
      EXPECT_EQ(q.type, p.type) << p.name;
      if (p.type != PropertyType::String) {
        EXPECT_EQ(q.unit, p.unit) << p.name;
      }
      if (p.type == PropertyType::Real) {
        EXPECT_DOUBLE_EQ(std::stod(q.value), std::stod(p.value)) << p.name;
      } else {
        EXPECT_EQ(q.value, p.value) << p.name;
      }
    }
    ASSERT_EQ(b.mesh >= 0, o.mesh >= 0) << o.id;
    if (o.mesh < 0) continue;
    auto ours = worldCorners(original, o), theirs = worldCorners(back, b);
    EXPECT_LT(maxNearestDistance(ours, theirs, 1e-3), 1e-5) << o.id;
    EXPECT_LT(maxNearestDistance(theirs, ours, 1e-3), 1e-5) << o.id;
    EXPECT_NEAR(soupArea(ours), soupArea(theirs), 1e-5 * std::max(1.0, soupArea(ours))) << o.id;
    // Sharing preserved: one original mesh -> one mesh read back (for rigid placements).
    if (isIdentity(o.transform) || std::fabs(o.transform[0] * o.transform[0] + o.transform[1] * o.transform[1] +
                                             o.transform[2] * o.transform[2] - 1) < 1e-9) {
      auto [m, inserted] = mesh_map.emplace(o.mesh, b.mesh);
      if (!inserted) {
        EXPECT_EQ(m->second, b.mesh) << o.id;
      }
    }
  }
}

}  // namespace

TEST(IfcWriter, HandBuiltModelRoundTripsThroughIfc4) {
  Model model = handBuiltModel();
  test::TempDir dir;
  std::string path = dir.file("hand.ifc");
  IfcWriteStats stats;
  Status s = writeIfc(model, path, {}, &stats);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(stats.products, 6u);
  EXPECT_EQ(stats.representation_maps, 2u);  // the pipe mesh, and the valve mesh for the rigid valve
  auto r = readIfc(path);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(r.value().warnings.empty()) << r.value().warnings.front();
  // The unknown class becomes a proxy; everything else comes back as written.
  const Component* scaled = findComponent(r.value(), ifcGlobalIdFor("scaled"));
  ASSERT_NE(scaled, nullptr);
  EXPECT_EQ(scaled->ifc_class, "IfcBuildingElementProxy");
  Model expected = model;
  expected.components.back().ifc_class = "IfcBuildingElementProxy";
  expected.components.back().predefined_type = "";  // ISOLATING is no proxy type
  expectSameModel(expected, r.value());
  // Colours survive (sRGB in the file, linear in the model).
  std::set<std::string> names;
  for (const auto& m : r.value().materials) {
    names.insert(m.name);
    if (m.name == "Glass") {
      EXPECT_NEAR(m.base_color[3], 0.5f, 1e-6);
    }
    if (m.name == "Steel") {
      EXPECT_NEAR(m.base_color[1], 0.4f, 1e-5);
    }
  }
  EXPECT_EQ(names, (std::set<std::string>{"Steel", "Glass"}));
  // The same model written twice gives the same bytes.
  ASSERT_TRUE(writeIfc(model, dir.file("again.ifc")).ok());
  std::string first = readText(path), second = readText(dir.file("again.ifc"));
  first.erase(0, first.find("DATA;"));
  second.erase(0, second.find("DATA;"));
  EXPECT_EQ(first, second);
}

TEST(IfcWriter, WriteModelDispatchesIfcAndFailsCleanlyOnABadPath) {
  Model model = handBuiltModel();
  test::TempDir dir;
  ASSERT_TRUE(writeModel(model, dir.file("dispatch.ifc")).ok());
  auto r = readModel(dir.file("dispatch.ifc"));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r.value().components.size(), model.components.size());
  Status bad = writeIfc(model, dir.file("no/such/folder/x.ifc"));
  EXPECT_FALSE(bad.ok());
}

TEST(IfcWriterSharedModels, HeatPumpModelRoundTripsWithItsSharing) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "eneff-bim/2.2_HeatPumpFloorHeating.ifc");
  auto first = readIfc(path);
  ASSERT_TRUE(first.ok()) << first.error();
  test::TempDir dir;
  ASSERT_TRUE(writeIfc(first.value(), dir.file("heatpump.ifc")).ok());
  auto back = readIfc(dir.file("heatpump.ifc"));
  ASSERT_TRUE(back.ok()) << back.error();
  expectSameModel(first.value(), back.value());
  EXPECT_EQ(back.value().meshes.size(), first.value().meshes.size());
}

TEST(IfcWriter, GeneratedTinyModelRoundTripsWithSharingPreserved) {
  GeneratorOptions options;
  options.preset = GeneratorPreset::Tiny;
  options.share_exact_repeats = true;
  Model model = generateMepModel(options);
  ASSERT_GT(model.components.size(), 20u);
  ASSERT_LT(model.meshes.size(), model.components.size());  // the generator shares exact repeats
  test::TempDir dir;
  std::string path = dir.file("tiny.ifc");
  IfcWriteStats stats;
  Status s = writeIfc(model, path, {}, &stats);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_GT(stats.mapped_items, 0u);
  auto back = readIfc(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_TRUE(back.value().warnings.empty()) << back.value().warnings.front();
  expectSameModel(model, back.value());
  EXPECT_EQ(back.value().meshes.size(), model.meshes.size());
  EXPECT_EQ(back.value().instancedTriangleCount(), model.instancedTriangleCount());
}
