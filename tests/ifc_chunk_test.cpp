// The STEP scanner (formats/step_scanner.h) and the chunked IFC import (formats/ifc_chunk.h):
// the chunked import must give the single-pass import's model, and hostile STEP text a one-line
// error.
#include "formats/ifc_chunk.h"
#include "formats/ifc_reader.h"
#include "formats/step_scanner.h"

#include "assets/generator/mep_generator.h"
#include "formats/ifc_writer.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/test_support.h"

using namespace mepack;

namespace {

using test::readText;

const char* kHeader =
    "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('x'),'2;1');\nFILE_NAME('a.ifc','',(''),(''),'','','');\n"
    "FILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n";
const char* kFooter = "ENDSEC;\nEND-ISO-10303-21;\n";

std::string stepFile(const std::string& records) { return kHeader + records + kFooter; }

IfcReadOptions singlePass() {
  IfcReadOptions options;
  options.chunk_above_bytes = 0;
  return options;
}

IfcReadOptions tinyChunks(uint64_t chunk_bytes, int threads = 1) {
  IfcReadOptions options;
  options.chunk_above_bytes = 1;
  options.chunk_bytes = chunk_bytes;
  options.threads = threads;
  return options;
}

// Same components (order, ids, metadata, mesh sharing, transforms), materials and model
// properties; geometry exactly equal when `exact_geometry` (Carve's booleans for openings are not
// repeatable, so models with openings compare world bounds instead).
void expectSameImport(const Model& a, const Model& b, bool exact_geometry) {
  ASSERT_EQ(a.components.size(), b.components.size());
  EXPECT_EQ(a.properties, b.properties);
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t m = 0; m < a.materials.size(); ++m) {
    EXPECT_EQ(a.materials[m].name, b.materials[m].name);
    EXPECT_EQ(a.materials[m].base_color, b.materials[m].base_color);
  }
  for (size_t i = 0; i < a.components.size(); ++i) {
    const Component& x = a.components[i];
    const Component& y = b.components[i];
    SCOPED_TRACE(x.id + " " + x.ifc_class);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.ifc_class, y.ifc_class);
    EXPECT_EQ(x.predefined_type, y.predefined_type);
    EXPECT_EQ(x.object_type, y.object_type);
    EXPECT_EQ(x.type_name, y.type_name);
    EXPECT_EQ(x.storey, y.storey);
    EXPECT_EQ(x.systems, y.systems);
    EXPECT_EQ(x.properties, y.properties);
    EXPECT_EQ(x.transform, y.transform);
    EXPECT_EQ(x.mesh, y.mesh);
  }
  for (size_t m = 0; m < a.meshes.size(); ++m) {
    const Mesh& x = a.meshes[m];
    const Mesh& y = b.meshes[m];
    EXPECT_EQ(x.name, y.name);
    if (!exact_geometry) continue;
    ASSERT_EQ(x.primitives.size(), y.primitives.size()) << x.name;
    for (size_t p = 0; p < x.primitives.size(); ++p) {
      EXPECT_EQ(x.primitives[p].material, y.primitives[p].material);
      EXPECT_EQ(x.primitives[p].positions, y.primitives[p].positions) << x.name;
      EXPECT_EQ(x.primitives[p].indices, y.primitives[p].indices) << x.name;
    }
  }
}

TEST(StepScanner, IndexesRecordsTypesAndReferences) {
  std::string text = stepFile(
      "#3=IFCCARTESIANPOINT((0.,0.,0.));\n"
      "#1 = IfcDirection ((1.,0.,0.)) ;\n"
      "/* a comment with #99 and ; */\n"
      "#7=IFCAXIS2PLACEMENT3D(#3,#1,$);\n"
      "#8=IFCLABEL('it''s #3; not a reference');\n"
      "#9=(IFCA(#7)IFCB(#42));\n");
  Result<StepIndex> scanned = scanStep(text, "t.ifc");
  ASSERT_TRUE(scanned.ok()) << scanned.error();
  const StepIndex& index = scanned.value();
  ASSERT_EQ(index.records.size(), 5u);
  std::vector<uint32_t> ids;
  for (const auto& r : index.records) ids.push_back(r.id);
  EXPECT_EQ(ids, (std::vector<uint32_t>{1, 3, 7, 8, 9}));  // sorted by id
  EXPECT_EQ(index.type_names[index.records[0].type], "IFCDIRECTION");  // upper case
  EXPECT_EQ(index.type_names[index.records[4].type], "");              // complex instance
  const StepRecord& placement = index.records[2];
  ASSERT_EQ(placement.ref_count, 2u);
  EXPECT_EQ(index.records[index.refs[placement.first_ref]].id, 3u);
  EXPECT_EQ(index.records[index.refs[placement.first_ref + 1]].id, 1u);
  EXPECT_EQ(index.records[3].ref_count, 0u);  // '#3' inside a string is text
  EXPECT_EQ(index.records[4].ref_count, 1u);  // #42 does not exist
  EXPECT_EQ(index.dangling_refs, 1u);
  EXPECT_EQ(index.text(text, 3), "#8=IFCLABEL('it''s #3; not a reference');");
  EXPECT_EQ(index.find(7), 2);
  EXPECT_EQ(index.find(5), -1);
  EXPECT_EQ(text.substr(index.data_begin - 5, 5), "DATA;");
}

TEST(StepScanner, HostileTextGetsAOneLineError) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"truncated record", std::string(kHeader) + "#1=IFCDIRECTION((1.,0."},
      {"unterminated string", std::string(kHeader) + "#1=IFCLABEL('abc);\n" + kFooter},
      {"unterminated comment", std::string(kHeader) + "/* #1=IFCLABEL('abc');\n" + kFooter},
      {"huge id", stepFile("#99999999999999999999999=IFCLABEL('a');\n")},
      {"id above int", stepFile("#2147483648=IFCLABEL('a');\n")},
      {"duplicate id", stepFile("#1=IFCLABEL('a');\n#1=IFCLABEL('b');\n")},
      {"no ENDSEC", std::string(kHeader) + "#1=IFCLABEL('a');\n"},
      {"no DATA", "ISO-10303-21;\nHEADER;\nENDSEC;\nEND-ISO-10303-21;\n"},
      {"garbage", stepFile("hello world\n")},
      {"semicolon inside", stepFile("#1=IFCLABEL(('a';\n#2=IFCLABEL('b');\n")},
      {"no equals", stepFile("#1 IFCLABEL('a');\n")},
      {"no id", stepFile("#=IFCLABEL('a');\n")},
      {"binary", std::string(kHeader) + std::string("\x00\xff\x01#", 4) + kFooter},
  };
  for (const auto& [what, text] : cases) {
    Result<StepIndex> scanned = scanStep(text, "bad.ifc");
    EXPECT_FALSE(scanned.ok()) << what;
    if (scanned.ok()) continue;
    EXPECT_EQ(scanned.error().find('\n'), std::string::npos) << what;
    EXPECT_EQ(scanned.error().rfind("bad.ifc: ", 0), 0u) << what << ": " << scanned.error();
    // The chunked reader reports the same error instead of crashing.
    Result<Model> read = readIfcFromMemory(text, "bad.ifc", tinyChunks(64));
    EXPECT_FALSE(read.ok()) << what;
  }
}

// A small project: two storeys, walls with psets, a type, a system, a shared map, a cycle
// between two unrelated records and a dangling reference.
std::string handWrittenProject() {
  return stepFile(
      "#1=IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);\n"
      "#2=IFCUNITASSIGNMENT((#1));\n"
      "#3=IFCCARTESIANPOINT((0.,0.,0.));\n"
      "#4=IFCAXIS2PLACEMENT3D(#3,$,$);\n"
      "#5=IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-05,#4,$);\n"
      "#6=IFCPROJECT('0YvctVUKr0kugbFTf53O9L',$,'p',$,$,$,$,(#5),#2);\n"
      "#7=IFCLOCALPLACEMENT($,#4);\n"
      "#8=IFCBUILDING('2FCZDorxHDT8NI01kdXi8P',$,'b',$,$,#7,$,$,.ELEMENT.,$,$,$);\n"
      "#9=IFCBUILDINGSTOREY('0C87kaqBXF$xpGmTZ7zxN$',$,'Level 1',$,$,#7,$,$,.ELEMENT.,0.);\n"
      "#10=IFCBUILDINGSTOREY('1C87kaqBXF$xpGmTZ7zxN$',$,'Level 2',$,$,#7,$,$,.ELEMENT.,3000.);\n"
      "#11=IFCRELAGGREGATES('3C87kaqBXF$xpGmTZ7zxN$',$,$,$,#6,(#8));\n"
      "#12=IFCRELAGGREGATES('4C87kaqBXF$xpGmTZ7zxN$',$,$,$,#8,(#9,#10));\n"
      "#20=IFCCARTESIANPOINTLIST3D(((0.,0.,0.),(1000.,0.,0.),(0.,1000.,0.),(0.,0.,1000.)));\n"
      "#21=IFCTRIANGULATEDFACESET(#20,$,$,((1,2,3),(1,2,4),(1,3,4),(2,3,4)),$);\n"
      "#22=IFCSHAPEREPRESENTATION(#5,'Body','Tessellation',(#21));\n"
      "#23=IFCREPRESENTATIONMAP(#4,#22);\n"
      "#24=IFCCOLOURRGB($,1.,0.,0.);\n"
      "#25=IFCSURFACESTYLERENDERING(#24,0.,$,$,$,$,$,$,.NOTDEFINED.);\n"
      "#26=IFCSURFACESTYLE('red',.BOTH.,(#25));\n"
      "#27=IFCSTYLEDITEM(#21,(#26),$);\n"
      "#28=IFCWALLTYPE('5C87kaqBXF$xpGmTZ7zxN$',$,'Wall type A',$,$,$,(#23),$,$,.STANDARD.);\n"
      "#30=IFCCARTESIANTRANSFORMATIONOPERATOR3D($,$,#3,$,$);\n"
      "#40=IFCMAPPEDITEM(#23,#30);\n#41=IFCSHAPEREPRESENTATION(#5,'Body','MappedRepresentation',(#40));\n"
      "#42=IFCPRODUCTDEFINITIONSHAPE($,$,(#41));\n#43=IFCLOCALPLACEMENT(#7,#4);\n"
      "#44=IFCWALL('6C87kaqBXF$xpGmTZ7zxN$',$,'wall 1',$,$,#43,#42,$,$);\n"
      "#50=IFCMAPPEDITEM(#23,#30);\n#51=IFCSHAPEREPRESENTATION(#5,'Body','MappedRepresentation',(#50));\n"
      "#52=IFCPRODUCTDEFINITIONSHAPE($,$,(#51));\n#53=IFCCARTESIANPOINT((5000.,0.,0.));\n"
      "#54=IFCAXIS2PLACEMENT3D(#53,$,$);\n#55=IFCLOCALPLACEMENT(#7,#54);\n"
      "#56=IFCWALL('7C87kaqBXF$xpGmTZ7zxN$',$,'wall 2',$,'custom',#55,#52,$,.SOLIDWALL.);\n"
      "#60=IFCCARTESIANPOINTLIST3D(((0.,0.,0.),(500.,0.,0.),(0.,500.,0.)));\n"
      "#61=IFCTRIANGULATEDFACESET(#60,$,$,((1,2,3)),$);\n"
      "#62=IFCSHAPEREPRESENTATION(#5,'Body','Tessellation',(#61));\n"
      "#63=IFCPRODUCTDEFINITIONSHAPE($,$,(#62));\n"
      "#64=IFCPIPESEGMENT('8C87kaqBXF$xpGmTZ7zxN$',$,'pipe',$,$,#43,#63,$,.RIGIDSEGMENT.);\n"
      "#70=IFCRELDEFINESBYTYPE('9C87kaqBXF$xpGmTZ7zxN$',$,$,$,(#44,#56),#28);\n"
      "#71=IFCRELCONTAINEDINSPATIALSTRUCTURE('AC87kaqBXF$xpGmTZ7zxN$',$,$,$,(#44,#64),#9);\n"
      "#72=IFCRELCONTAINEDINSPATIALSTRUCTURE('BC87kaqBXF$xpGmTZ7zxN$',$,$,$,(#56),#10);\n"
      "#73=IFCPROPERTYSINGLEVALUE('FireRating',$,IFCLABEL('F90'),$);\n"
      "#74=IFCPROPERTYSINGLEVALUE('Width',$,IFCLENGTHMEASURE(200.),$);\n"
      "#75=IFCPROPERTYSET('CC87kaqBXF$xpGmTZ7zxN$',$,'Pset_WallCommon',$,(#73,#74));\n"
      "#76=IFCRELDEFINESBYPROPERTIES('DC87kaqBXF$xpGmTZ7zxN$',$,$,$,(#44,#56,#64),#75);\n"
      "#77=IFCDISTRIBUTIONSYSTEM('EC87kaqBXF$xpGmTZ7zxN$',$,'Heating',$,$,$,.HEATING.);\n"
      "#78=IFCRELASSIGNSTOGROUP('FC87kaqBXF$xpGmTZ7zxN$',$,$,$,(#64,#56),$,#77);\n"
      "#80=IFCLABEL('unrelated');\n"
      // A cycle the chunker walks (#81 -> #82 -> #81) and a dangling reference (#999).
      "#81=IFCRELNESTS('GC87kaqBXF$xpGmTZ7zxN$',$,$,$,#82,(#64,#999));\n"
      "#82=IFCRELNESTS('HC87kaqBXF$xpGmTZ7zxN$',$,$,$,#81,(#81));\n");
}

TEST(IfcChunker, EveryChunkIsValidStepAndHoldsWhatItsProductsNeed) {
  std::string text = handWrittenProject();
  IfcChunkOptions options;
  options.chunk_bytes = 1;  // one product per chunk
  Result<IfcChunker> planned = IfcChunker::plan(text, "p.ifc", options);
  ASSERT_TRUE(planned.ok()) << planned.error();
  const IfcChunker& chunker = planned.value();
  // Products: #8, #9, #10 (spatial, in the base: no text of their own, so they share the first
  // chunk with #44), #56, #64.
  EXPECT_EQ(chunker.stats().products, 6u);
  ASSERT_EQ(chunker.chunkCount(), 3u);
  EXPECT_EQ(chunker.firstProductId(0), 0u);
  for (size_t i = 1; i < chunker.chunkCount(); ++i)
    EXPECT_EQ(chunker.firstProductId(i), chunker.lastProductId(i - 1) + 1);
  // The chunk of wall 2 (#56): its type, map, style, pset, system; the lists cut to it.
  std::string wall2;
  for (size_t i = 0; i < chunker.chunkCount(); ++i)
    if (chunker.firstProductId(i) <= 56 && 56 <= chunker.lastProductId(i)) wall2 = chunker.chunkText(i);
  ASSERT_FALSE(wall2.empty());
  Result<StepIndex> rescanned = scanStep(wall2, "chunk");
  ASSERT_TRUE(rescanned.ok()) << rescanned.error();
  EXPECT_EQ(rescanned.value().dangling_refs, 0u) << wall2;
  for (const char* needed : {"#6=IFCPROJECT", "#12=IFCRELAGGREGATES", "#28=IFCWALLTYPE", "#27=IFCSTYLEDITEM",
                             "#77=IFCDISTRIBUTIONSYSTEM", "#75=IFCPROPERTYSET"})
    EXPECT_NE(wall2.find(needed), std::string::npos) << needed;
  EXPECT_NE(wall2.find("#70=IFCRELDEFINESBYTYPE('9C87kaqBXF$xpGmTZ7zxN$',$,$,$,(#56),#28);"), std::string::npos);
  EXPECT_NE(wall2.find("#76=IFCRELDEFINESBYPROPERTIES('DC87kaqBXF$xpGmTZ7zxN$',$,$,$,(#56),#75);"),
            std::string::npos);
  EXPECT_NE(wall2.find("#72=IFCRELCONTAINEDINSPATIALSTRUCTURE"), std::string::npos);
  EXPECT_EQ(wall2.find("#71="), std::string::npos);  // its list would be empty
  EXPECT_EQ(wall2.find("#44="), std::string::npos);  // the other wall
  EXPECT_EQ(wall2.find("#64="), std::string::npos);
  EXPECT_EQ(wall2.find("#61="), std::string::npos);  // the pipe's geometry
  EXPECT_EQ(wall2.find("#80="), std::string::npos);  // unrelated
}

TEST(IfcChunker, ChunkedImportOfAHandWrittenProjectEqualsTheSinglePass) {
  std::string text = handWrittenProject();
  Result<Model> single = readIfcFromMemory(text, "p.ifc", singlePass());
  ASSERT_TRUE(single.ok()) << single.error();
  ASSERT_EQ(single.value().components.size(), 3u);
  EXPECT_EQ(single.value().meshes.size(), 2u);  // the walls share the map's mesh
  for (int threads : {1, 2}) {
    Result<Model> chunked = readIfcFromMemory(text, "p.ifc", tinyChunks(1, threads));
    ASSERT_TRUE(chunked.ok()) << chunked.error();
    expectSameImport(single.value(), chunked.value(), true);
  }
  const Component& pipe = single.value().components[2];
  EXPECT_EQ(pipe.storey, "Level 1");
  EXPECT_EQ(pipe.systems, std::vector<std::string>{"Heating"});
  EXPECT_FALSE(pipe.properties.empty());
}

// The chunked import with a small chunk size against the single pass, on real models.
void expectChunkedEqualsSinglePass(const std::string& path, uint64_t chunk_bytes) {
  SCOPED_TRACE(path);
  std::string text = readText(path);
  Result<Model> single = readIfcFromMemory(text, path, singlePass());
  ASSERT_TRUE(single.ok()) << single.error();
  Result<Model> chunked = readIfcFromMemory(text, path, tinyChunks(chunk_bytes, 2));
  ASSERT_TRUE(chunked.ok()) << chunked.error();
  bool openings = text.find("IFCOPENINGELEMENT") != std::string::npos;
  expectSameImport(single.value(), chunked.value(), !openings);
  IfcChunkOptions options;
  options.chunk_bytes = chunk_bytes;
  Result<IfcChunker> planned = IfcChunker::plan(text, path, options);
  ASSERT_TRUE(planned.ok());
  EXPECT_GT(planned.value().chunkCount(), 3u);  // the test really cut the file
}

TEST(IfcChunkerSharedModels, ChunkedImportEqualsTheSinglePass) {
  size_t found = 0;
  for (const char* model : {"bim2sim/Elektro_080729.ifc", "eneff-bim/2.2_HeatPumpFloorHeating.ifc",
                            "eneff-bim/UseCase1_1_BoilerGasRadiator_IFC2x3.ifc",
                            "buildingsmart-duplex/Duplex_Electrical_20121207.ifc", "web-ifc/AC20-FZK-Haus.ifc",
                            "bim2sim/hvac_heating.ifc"}) {
    std::string path = test::sharedModel(model);
    if (path.empty()) continue;
    ++found;
    expectChunkedEqualsSinglePass(path, 200 << 10);
  }
  if (found == 0) GTEST_SKIP() << "no shared IFC models under " << test::modelsDir();
}

TEST(IfcChunker, ChunkedImportOfAGeneratedModelEqualsTheSinglePass) {
  GeneratorOptions options;
  options.preset = GeneratorPreset::Tiny;
  options.share_exact_repeats = true;
  Model model = generateMepModel(options);
  test::TempDir dir;
  std::string path = dir.file("tiny.ifc");
  ASSERT_TRUE(writeIfc(model, path).ok());
  expectChunkedEqualsSinglePass(path, 16 << 10);
}

// A minimal IFC4 project in millimetres with a site and a storey, then `body`.
std::string projectWith(const std::string& body) {
  return stepFile(
      "#1=IFCPROJECT('0Project00000000000000',$,'P',$,$,$,$,(#20),#10);\n"
      "#10=IFCUNITASSIGNMENT((#11));\n#11=IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);\n"
      "#20=IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-05,#21,$);\n#21=IFCAXIS2PLACEMENT3D(#22,$,$);\n"
      "#22=IFCCARTESIANPOINT((0.,0.,0.));\n"
      "#30=IFCSITE('0Site00000000000000000',$,'Site',$,$,#31,$,$,.ELEMENT.,$,$,$,$,$);\n#31=IFCLOCALPLACEMENT($,#21);\n"
      "#34=IFCBUILDINGSTOREY('0Storey000000000000000',$,'Level 1',$,$,#35,$,$,.ELEMENT.,0.);\n"
      "#35=IFCLOCALPLACEMENT(#31,#21);\n#36=IFCRELAGGREGATES('0RelAggProject00000000',$,$,$,#1,(#30));\n"
      "#37=IFCRELAGGREGATES('0RelAggSite00000000000',$,$,$,#30,(#34));\n" +
      body);
}

std::string pipe(int id, const std::string& placement) {
  std::string n = std::to_string(id);
  return "#" + n + "=IFCPIPESEGMENT('0Pipe" + std::string(17 - n.size(), '0') + n + "',$,'Pipe',$,$," + placement +
         ",#410,$,.RIGIDSEGMENT.);\n";
}

const char* kPipeBody =
    "#300=IFCCARTESIANPOINTLIST3D(((0.,0.,0.),(1000.,0.,0.),(1000.,1000.,0.)));\n"
    "#301=IFCTRIANGULATEDFACESET(#300,$,$,((1,2,3)),$);\n#410=IFCPRODUCTDEFINITIONSHAPE($,$,(#411));\n"
    "#411=IFCSHAPEREPRESENTATION($,'Body','Tessellation',(#301));\n";

// Hostile structure through the chunked import: the closure walk is iterative and marks what it
// entered, so deep chains and cycles end; the outcome is a model or a one-line error.
TEST(IfcChunker, DeepChainsCyclesAndCutFilesEndCleanly) {
  std::vector<std::pair<std::string, std::string>> cases;
  const int depth = 100000;
  std::string chain = "#1000=IFCLOCALPLACEMENT(#35,#21);\n";
  for (int i = 1; i < depth; ++i)
    chain += "#" + std::to_string(1000 + i) + "=IFCLOCALPLACEMENT(#" + std::to_string(999 + i) + ",#21);\n";
  cases.emplace_back("deep placement chain", projectWith(chain + kPipeBody + pipe(400, "#" + std::to_string(999 + depth)) +
                                                         pipe(401, "#35")));
  std::string aggregation;
  for (int i = 0; i < depth; ++i) {
    std::string id = std::to_string(1000000 + 2 * i);
    aggregation += "#" + id + "=IFCBUILDINGELEMENTPROXY('" + std::string(22 - id.size(), '0') + id + "',$,'x',$,$,#35,$,$,$);\n";
    if (i > 0)
      aggregation += "#" + std::to_string(1000001 + 2 * i) + "=IFCRELAGGREGATES('" + std::string(15, '1') +
                     id.substr(0, 7) + "',$,$,$,#" + std::to_string(1000000 + 2 * (i - 1)) + ",(#" + id + "));\n";
  }
  cases.emplace_back("deep aggregation", projectWith(aggregation + kPipeBody + pipe(400, "#35")));
  {
    // Each level would pull the whole chain above it into its chunk: the plan gives up.
    std::string text = projectWith(aggregation + kPipeBody + pipe(400, "#35"));
    IfcChunkOptions options;
    options.chunk_bytes = 2 << 20;
    Result<IfcChunker> planned = IfcChunker::plan(text, "deep.ifc", options);
    ASSERT_TRUE(planned.ok()) << planned.error();
    EXPECT_TRUE(planned.value().stats().too_interlinked);
    EXPECT_EQ(planned.value().chunkCount(), 1u);
  }
  cases.emplace_back("placement cycle", projectWith(std::string(kPipeBody) + "#500=IFCLOCALPLACEMENT(#501,#21);\n"
                                                    "#501=IFCLOCALPLACEMENT(#500,#21);\n" + pipe(400, "#500") +
                                                    pipe(401, "#35")));
  cases.emplace_back("relationship cycle",
                     projectWith(std::string(kPipeBody) + pipe(400, "#35") + pipe(401, "#35") +
                                 "#600=IFCRELAGGREGATES('0RelA00000000000000000',$,$,$,#400,(#401));\n"
                                 "#601=IFCRELAGGREGATES('0RelB00000000000000000',$,$,$,#401,(#400));\n"));
  cases.emplace_back("dangling and unknown",
                     projectWith(std::string(kPipeBody) + pipe(400, "#35") + pipe(401, "#777") +
                                 "#602=IFCNOTANENTITY(#400);\n"
                                 "#603=IFCRELCONTAINEDINSPATIALSTRUCTURE('0RelC00000000000000000',$,$,$,(#400,#602,#401,#888),#34);\n"));
  std::string whole = projectWith(std::string(kPipeBody) + pipe(400, "#35") + pipe(401, "#35"));
  for (size_t cut : {whole.size() / 3, whole.size() / 2, whole.size() - 30, whole.size() - 3})
    cases.emplace_back("cut at " + std::to_string(cut), whole.substr(0, cut));

  size_t loaded = 0;
  for (const auto& [what, text] : cases) {
    SCOPED_TRACE(what);
    Result<Model> read = readIfcFromMemory(text, "hostile.ifc", tinyChunks(what.rfind("deep", 0) == 0 ? 2 << 20 : 200));
    if (read.ok()) {
      ++loaded;
      continue;
    }
    EXPECT_EQ(read.error().find('\n'), std::string::npos) << read.error();
    EXPECT_EQ(read.error().rfind("hostile.ifc", 0), 0u) << read.error();
  }
  EXPECT_GE(loaded, 4u);  // the cases that are valid STEP import
}

}  // namespace
