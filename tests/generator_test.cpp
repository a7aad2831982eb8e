#include "assets/generator/mep_generator.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "formats/model_io.h"
#include "pipeline/check_model.h"
#include "tests/test_support.h"

using namespace mepack;

namespace {

GeneratorOptions tinyOptions(uint64_t seed = 1) {
  GeneratorOptions o;
  o.preset = GeneratorPreset::Tiny;
  o.seed = seed;
  return o;
}

std::map<std::string, size_t> countByClass(const Model& model) {
  std::map<std::string, size_t> counts;
  for (const Component& c : model.components) ++counts[c.ifc_class];
  return counts;
}

bool sameModel(const Model& a, const Model& b) {
  if (a.components.size() != b.components.size() || a.meshes.size() != b.meshes.size()) return false;
  for (size_t i = 0; i < a.components.size(); ++i) {
    const Component &x = a.components[i], &y = b.components[i];
    if (x.name != y.name || x.id != y.id || x.ifc_class != y.ifc_class || x.transform != y.transform || x.mesh != y.mesh ||
        !(x.properties == y.properties) || x.systems != y.systems || x.storey != y.storey)
      return false;
  }
  for (size_t m = 0; m < a.meshes.size(); ++m) {
    if (a.meshes[m].primitives.size() != b.meshes[m].primitives.size()) return false;
    for (size_t p = 0; p < a.meshes[m].primitives.size(); ++p) {
      const Primitive &x = a.meshes[m].primitives[p], &y = b.meshes[m].primitives[p];
      if (x.positions != y.positions || x.indices != y.indices || x.normals != y.normals || x.material != y.material)
        return false;
    }
  }
  return a.properties == b.properties;
}

const Property* findProperty(const Component& c, const std::string& set, const std::string& name) {
  for (const Property& p : c.properties)
    if (p.set == set && p.name == name) return &p;
  return nullptr;
}

}  // namespace

TEST(Generator, SameSeedGivesAnIdenticalModelForAnyThreadCount) {
  GeneratorOptions one = tinyOptions(7), two = tinyOptions(7);
  one.threads = 1;
  two.threads = 2;
  EXPECT_TRUE(sameModel(generateMepModel(one), generateMepModel(two)));
}

TEST(Generator, DifferentSeedGivesADifferentModel) {
  Model a = generateMepModel(tinyOptions(1));
  Model b = generateMepModel(tinyOptions(2));
  EXPECT_FALSE(sameModel(a, b));
  EXPECT_NE(a.components[0].id, b.components[0].id);
}

TEST(Generator, TinyPresetHasEveryKindOfComponentAndPassesTheModelCheck) {
  GeneratorTruth truth;
  Model model = generateMepModel(tinyOptions(), &truth);
  EXPECT_EQ(checkModel(model), "");
  std::map<std::string, size_t> counts = countByClass(model);
  for (const char* cls : {"IfcPipeSegment", "IfcPipeFitting", "IfcValve", "IfcPump", "IfcDuctSegment", "IfcDuctFitting",
                          "IfcCableCarrierSegment", "IfcLightFixture", "IfcDiscreteAccessory", "IfcMechanicalFastener",
                          "IfcAirTerminal", "IfcFireSuppressionTerminal", "IfcUnitaryEquipment"})
    EXPECT_GT(counts[cls], 0u) << cls;
  EXPECT_EQ(counts["IfcPump"], 1u);
  EXPECT_GE(model.components.size(), 30u);
  EXPECT_LE(model.components.size(), 200u);
  EXPECT_EQ(truth.components, model.components.size());
  EXPECT_LT(truth.part_designs, truth.components);
  EXPECT_LE(truth.part_designs, truth.design_materials);
  EXPECT_LE(truth.design_materials, truth.components);
}

TEST(Generator, EveryComponentHasClassIdPropertiesMeshAndMaterial) {
  Model model = generateMepModel(tinyOptions());
  std::set<std::string> ids;
  const std::string alphabet = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$";
  for (const Component& c : model.components) {
    SCOPED_TRACE(c.name);
    EXPECT_FALSE(c.ifc_class.empty());
    EXPECT_FALSE(c.predefined_type.empty());
    EXPECT_FALSE(c.storey.empty());
    ASSERT_EQ(c.id.size(), 22u);
    EXPECT_EQ(c.id.find_first_not_of(alphabet), std::string::npos);
    EXPECT_TRUE(c.id[0] >= '0' && c.id[0] <= '3');  // the first character holds two bits
    EXPECT_TRUE(ids.insert(c.id).second) << "duplicate id " << c.id;
    EXPECT_NE(findProperty(c, "Pset_ManufacturerTypeInformation", "Manufacturer"), nullptr);
    ASSERT_GE(c.mesh, 0);
    ASSERT_LT(size_t(c.mesh), model.meshes.size());
    for (const Primitive& p : model.meshes[c.mesh].primitives) EXPECT_GE(p.material, 0);
  }
}

TEST(Generator, PropertiesCarryUnitsAndMatchTheGeometry) {
  Model model = generateMepModel(tinyOptions());
  size_t pipes = 0;
  for (const Component& c : model.components) {
    if (c.ifc_class != "IfcPipeSegment") continue;
    ++pipes;
    const Property* length = findProperty(c, "Qto_PipeSegmentBaseQuantities", "Length");
    const Property* diameter = findProperty(c, "Pset_PipeSegmentTypeCommon", "NominalDiameter");
    ASSERT_NE(length, nullptr);
    ASSERT_NE(diameter, nullptr);
    EXPECT_EQ(length->unit, "m");
    EXPECT_EQ(length->type, PropertyType::Real);
    // The mesh is in the component's local frame with the pipe along +Z, unless a rotation is baked.
    Bounds b = computeBounds(model.meshes[c.mesh]);
    double extent = 0;
    for (int k = 0; k < 3; ++k) extent = std::max(extent, double(b.max[k] - b.min[k]));
    EXPECT_NEAR(extent, std::stod(length->value), 0.002) << c.name;
  }
  EXPECT_GT(pipes, 5u);
}

TEST(Generator, EveryComponentOwnsItsMeshUnlessExactRepeatsAreShared) {
  GeneratorOptions o = tinyOptions();
  o.perturbed_fraction = 0;
  GeneratorTruth truth;
  Model naive = generateMepModel(o, &truth);
  EXPECT_EQ(naive.meshes.size(), naive.components.size());
  o.share_exact_repeats = true;
  Model shared = generateMepModel(o);
  EXPECT_EQ(shared.components.size(), naive.components.size());
  EXPECT_LT(shared.meshes.size(), naive.meshes.size());
  EXPECT_GE(shared.meshes.size(), truth.exact_geometries);  // one per geometry and material
  EXPECT_EQ(checkModel(shared), "");
  EXPECT_EQ(shared.instancedTriangleCount(), naive.instancedTriangleCount());
}

TEST(Generator, VariationsAreCountedAndCanBeSwitchedOff) {
  GeneratorOptions o = tinyOptions();
  o.retessellated_fraction = 0;
  o.perturbed_fraction = 0;
  o.baked_rotation_fraction = 0;
  GeneratorTruth plain;
  generateMepModel(o, &plain);
  EXPECT_EQ(plain.retessellated + plain.perturbed + plain.baked_rotations, 0u);
  o.retessellated_fraction = o.perturbed_fraction = o.baked_rotation_fraction = 1;
  GeneratorTruth all;
  generateMepModel(o, &all);
  EXPECT_EQ(all.retessellated, all.components);
  EXPECT_EQ(all.perturbed, all.components);
  EXPECT_GT(all.baked_rotations, 0u);
  EXPECT_EQ(all.part_designs, plain.part_designs);  // variations never change what the parts are
  EXPECT_GT(all.exact_geometries, plain.exact_geometries);
}

TEST(Generator, GroundTruthDesignIdsGroupComponentsOfOneDesign) {
  GeneratorOptions o = tinyOptions();
  o.ground_truth_properties = true;
  GeneratorTruth truth;
  Model model = generateMepModel(o, &truth);
  std::set<std::string> design_ids;
  std::map<std::string, std::string> class_of_design;
  for (const Component& c : model.components) {
    const Property* id = findProperty(c, "MepackGroundTruth", "DesignId");
    ASSERT_NE(id, nullptr);
    design_ids.insert(id->value);
    auto [it, inserted] = class_of_design.emplace(id->value, c.type_name);
    EXPECT_EQ(it->second, c.type_name);  // one design, one type
  }
  EXPECT_EQ(design_ids.size(), truth.part_designs);
}

TEST(Generator, PerturbedComponentsMoveByAtMostHalfAMillimetre) {
  GeneratorOptions exact = tinyOptions(), noisy = tinyOptions();
  exact.perturbed_fraction = 0;
  noisy.perturbed_fraction = 1;
  exact.baked_rotation_fraction = noisy.baked_rotation_fraction = 0;
  exact.retessellated_fraction = noisy.retessellated_fraction = 0;
  Model a = generateMepModel(exact), b = generateMepModel(noisy);
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  double largest = 0;
  for (size_t m = 0; m < a.meshes.size(); ++m) {
    const auto &p = a.meshes[m].primitives[0].positions, &q = b.meshes[m].primitives[0].positions;
    ASSERT_EQ(p.size(), q.size());
    for (size_t k = 0; k < p.size(); ++k) largest = std::max(largest, double(std::fabs(p[k] - q[k])));
  }
  EXPECT_GT(largest, 0.00005);
  EXPECT_LE(largest, 0.0005 + 1e-6);
}

TEST(Generator, GlobalIdUsesTheIfcAlphabetAndAllBits) {
  EXPECT_EQ(ifcGlobalId(0, 0), std::string(22, '0'));
  EXPECT_EQ(ifcGlobalId(~0ull, ~0ull), "3" + std::string(21, '$'));
  EXPECT_NE(ifcGlobalId(0, 1), ifcGlobalId(0, 2));
  EXPECT_NE(ifcGlobalId(1ull << 63, 0), ifcGlobalId(1ull << 62, 0));
  EXPECT_EQ(ifcGlobalId(0, 1).back(), '1');
}

TEST(Generator, PresetNamesParse) {
  GeneratorPreset p;
  ASSERT_TRUE(parseGeneratorPreset("checkin", p));
  EXPECT_EQ(p, GeneratorPreset::Checkin);
  EXPECT_STREQ(generatorPresetName(GeneratorPreset::Station), "station");
  EXPECT_FALSE(parseGeneratorPreset("airport", p));
}

TEST(Generator, CheckinPresetIsTheScaleOfThePapersCheckinIsland) {
  GeneratorOptions o;
  o.preset = GeneratorPreset::Checkin;
  GeneratorTruth truth;
  Model model = generateMepModel(o, &truth);
  EXPECT_EQ(checkModel(model), "");
  // The paper: 1,367 components and 211,000 triangles, mapped to 374 meshes at similarity 0.99.
  EXPECT_GE(model.components.size(), 1250u);
  EXPECT_LE(model.components.size(), 1550u);
  EXPECT_GE(model.triangleCount(), 180000u);
  EXPECT_LE(model.triangleCount(), 240000u);
  double distinct = double(truth.part_designs) / double(truth.components);
  EXPECT_GE(distinct, 0.22);
  EXPECT_LE(distinct, 0.32);
  EXPECT_GT(truth.arbitrary_rotations, 0u);
  EXPECT_GT(truth.baked_rotations, 0u);
}

namespace {
std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
}  // namespace

TEST(Generator, SameSeedWritesIdenticalGlbBytesAndTheValidatorFindsNoErrors) {
  test::TempDir dir;
  GeneratorOptions o = tinyOptions(11);
  ASSERT_TRUE(writeModel(generateMepModel(o), dir.file("a.glb")).ok());
  o.threads = 1;
  ASSERT_TRUE(writeModel(generateMepModel(o), dir.file("b.glb")).ok());
  std::string a = readBytes(dir.file("a.glb")), b = readBytes(dir.file("b.glb"));
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b);
  o.seed = 12;
  ASSERT_TRUE(writeModel(generateMepModel(o), dir.file("c.glb")).ok());
  EXPECT_FALSE(readBytes(dir.file("c.glb")) == a);
  std::string report;
  EXPECT_EQ(test::validateGltf(dir.file("a.glb"), &report), 0) << report;
}

TEST(Generator, GeneratedGlbReadsBackWithClassesPropertiesAndTransforms) {
  test::TempDir dir;
  Model model = generateMepModel(tinyOptions());
  ASSERT_TRUE(writeModel(model, dir.file("tiny.glb")).ok());
  Result<Model> back = readModel(dir.file("tiny.glb"));
  ASSERT_TRUE(back.ok()) << back.error();
  const Model& m = back.value();
  ASSERT_EQ(m.components.size(), model.components.size());
  EXPECT_EQ(m.triangleCount(), model.triangleCount());
  for (size_t i = 0; i < m.components.size(); ++i) {
    EXPECT_EQ(m.components[i].ifc_class, model.components[i].ifc_class);
    EXPECT_EQ(m.components[i].id, model.components[i].id);
    EXPECT_EQ(m.components[i].properties.size(), model.components[i].properties.size());
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(m.components[i].transform[k], model.components[i].transform[k], 1e-9);
  }
}

TEST(Generator, CommandLineWritesTheModelAndRejectsBadArguments) {
  test::TempDir dir;
  std::string cli = test::shellQuote(test::cliPath());
  std::string out = dir.file("cli.glb");
  EXPECT_EQ(test::runCommand(cli + " generate tiny -o " + test::shellQuote(out) + " --seed 5 2>/dev/null"), 0);
  ASSERT_TRUE(std::ifstream(out).good());
  test::TempDir other;
  ASSERT_TRUE(writeModel(generateMepModel(tinyOptions(5)), other.file("lib.glb")).ok());
  EXPECT_TRUE(readBytes(out) == readBytes(other.file("lib.glb")));  // the CLI is the library, byte for byte
  EXPECT_EQ(test::runCommand(cli + " generate airport -o " + test::shellQuote(dir.file("x.glb")) + " 2>/dev/null"), 2);
  EXPECT_EQ(test::runCommand(cli + " generate tiny 2>/dev/null"), 2);
  EXPECT_EQ(test::runCommand(cli + " generate tiny -o " + test::shellQuote(dir.file("y.glb")) + " --seed -3 2>/dev/null"), 2);
  EXPECT_EQ(test::runCommand(cli + " generate --help >/dev/null"), 0);
  EXPECT_FALSE(std::ifstream(dir.file("x.glb")).good());
}
