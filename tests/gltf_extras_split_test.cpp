// Node extras cut out of glTF JSON before tinygltf parses it (formats/gltf_extras_split.h).
#include "formats/gltf_extras_split.h"

#include <random>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/gltf_reader.h"
#include "formats/gltf_writer.h"
#include "formats/model_io.h"

using nlohmann::json;

namespace mepack {
namespace {

SplitNodeExtras split(const std::string& text) { return splitNodeExtras(text.data(), text.size()); }

// What a correct split must give: the document without nodes[i].extras, and each extras value.
void expectFaithful(const std::string& text) {
  SplitNodeExtras s = split(text);
  ASSERT_TRUE(s.ok) << text;
  json original = json::parse(text);
  json expected = original;
  ASSERT_EQ(s.node_extras.size(), expected["nodes"].size());
  for (size_t n = 0; n < expected["nodes"].size(); ++n) {
    json& node = expected["nodes"][n];
    const auto& range = s.node_extras[n];
    if (node.contains("extras")) {
      EXPECT_EQ(json::parse(text.substr(range.first, range.second - range.first)), node["extras"]) << n;
      node.erase("extras");
    } else {
      EXPECT_EQ(range.first, range.second) << n;
    }
  }
  json remainder = json::parse(s.json, nullptr, false);
  ASSERT_FALSE(remainder.is_discarded()) << s.json;
  EXPECT_EQ(remainder, expected);
}

TEST(GltfExtrasSplit, ExtrasAreCutWhereverTheyStandInTheNode) {
  expectFaithful(R"({"asset":{"version":"2.0"},"nodes":[
    {"extras":{"a":1},"name":"first"},
    {"name":"middle","extras":[1,2,{"x":"}"}],"mesh":0},
    {"name":"last","extras":"text with \" quote, comma and ] bracket"},
    {"extras":null},
    {"name":"none"},
    {}
  ],"extras":{"top":"level extras stay"}})");
}

TEST(GltfExtrasSplit, WhitespaceAndNumbersAreFollowed) {
  expectFaithful(" {\n \"nodes\" : [ { \"extras\" : { \"v\" : -1.5e+3 , \"t\" : true } , \"matrix\" : [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1] } ] }\n ");
}

TEST(GltfExtrasSplit, TextsItDoesNotFullyUnderstandAreLeftAlone) {
  const char* cases[] = {
      R"({"nodes":[{"extr\u0061s":{"a":1}}]})",                 // escaped key
      R"({"nodes":[{"extras":1,"extras":2}]})",                  // duplicate extras
      R"({"nodes":[{"extras":1}],"nodes":[{"extras":2}]})",      // duplicate nodes
      R"({"nodes":[{"extras":1}]} trailing)",                    // bytes after the document
      R"({"nodes":[{"extras":{"a":[1,2}}]})",                    // mismatched brackets
      R"({"nodes":[{"extras":"unterminated}]})",                 // open string
      R"({"nodes":[{"extras":)",                                 // truncated
      R"([{"nodes":[]}])",                                       // not an object
      "",
  };
  for (const char* text : cases) EXPECT_FALSE(split(text).ok) << text;
  // Nesting beyond the limit is not followed either.
  std::string deep = R"({"nodes":[{"extras":)" + std::string(70, '[') + std::string(70, ']') + "}]}";
  EXPECT_FALSE(split(deep).ok);
}

TEST(GltfExtrasSplit, EveryPrefixOfARealDocumentIsHandledWithoutSurprises) {
  // The JSON of a written model, cut at every length: each prefix is either refused or (for the
  // full text only) split faithfully. Under the sanitizer build this also checks bounds.
  Model model;
  for (int i = 0; i < 3; ++i) {
    Component c;
    c.name = "c" + std::to_string(i);
    c.id = "id-" + std::to_string(i);
    c.ifc_class = "IfcPipeSegment";
    c.properties.push_back({"Pset_X", "NominalDiameter", "0.05", "m", PropertyType::Real});
    model.components.push_back(c);
  }
  Result<GltfOutput> built = buildGltf(model, WriteOptions{}, GltfWriteHooks{}, "", false);
  ASSERT_TRUE(built.ok());
  const std::string text = built.value().json;
  for (size_t n = 0; n < text.size(); ++n) EXPECT_FALSE(split(text.substr(0, n)).ok) << n;
  expectFaithful(text);
}

TEST(GltfExtrasSplit, RandomlyDamagedDocumentsEndInAModelOrAnError) {
  // Single-byte damage anywhere in a glTF with extras: every read ends in a model or an error
  // (never a crash; the sanitizer build checks memory too).
  Model model;
  for (int i = 0; i < 4; ++i) {
    Component c;
    c.name = "n" + std::to_string(i);
    c.id = "g" + std::to_string(i);
    c.properties.push_back({"S", "P", std::to_string(i), "", PropertyType::Integer});
    model.components.push_back(c);
  }
  Result<GltfOutput> built = buildGltf(model, WriteOptions{}, GltfWriteHooks{}, "", false);
  ASSERT_TRUE(built.ok());
  const std::string text = built.value().json;
  std::mt19937 random(11);
  const char alphabet[] = "{}[]\",:\\ 0a";
  size_t read_ok = 0;
  for (int round = 0; round < 400; ++round) {
    std::string damaged = text;
    std::uniform_int_distribution<size_t> at(0, damaged.size() - 1);
    damaged[at(random)] = alphabet[random() % (sizeof(alphabet) - 1)];
    Result<Model> read = readGltfFromMemory(reinterpret_cast<const uint8_t*>(damaged.data()), damaged.size(), "", {});
    if (read.ok()) ++read_ok;
  }
  EXPECT_GT(read_ok, 0u);  // many single-byte changes land in strings and still read
}

TEST(GltfExtrasSplit, ReaderGivesTheSameComponentsWithAndWithoutTheSplit) {
  // The same document twice: once as written (split path), once with an escaped "extras" key in
  // every node (the scanner refuses it, so tinygltf parses the extras as before).
  Model model;
  for (int i = 0; i < 5; ++i) {
    Component c;
    c.name = "pipe " + std::to_string(i);
    c.id = "guid-" + std::to_string(i);
    c.ifc_class = "IfcPipeSegment";
    c.storey = "Level 1";
    c.systems = {"CHW"};
    c.properties.push_back({"Pset_PipeSegmentTypeCommon", "NominalDiameter", "0.0" + std::to_string(i + 1), "m",
                            PropertyType::Real});
    c.properties.push_back({"Pset_Manufacturer", "Name", "ACME \"quoted\" \u00e9", "", PropertyType::String});
    model.components.push_back(c);
  }
  Result<GltfOutput> built = buildGltf(model, WriteOptions{}, GltfWriteHooks{}, "", false);
  ASSERT_TRUE(built.ok());
  const std::string text = built.value().json;
  std::string escaped = text;
  for (size_t at = escaped.find("\"extras\""); at != std::string::npos; at = escaped.find("\"extras\"", at + 1))
    escaped.replace(at, 8, "\"extr\\u0061s\"");
  ASSERT_TRUE(split(text).ok);
  ASSERT_FALSE(split(escaped).ok);
  Result<Model> a = readGltfFromMemory(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "", {});
  Result<Model> b = readGltfFromMemory(reinterpret_cast<const uint8_t*>(escaped.data()), escaped.size(), "", {});
  ASSERT_TRUE(a.ok()) << a.error();
  ASSERT_TRUE(b.ok()) << b.error();
  ASSERT_EQ(a.value().components.size(), model.components.size());
  ASSERT_EQ(b.value().components.size(), model.components.size());
  for (size_t i = 0; i < model.components.size(); ++i) {
    const Component& x = a.value().components[i];
    const Component& y = b.value().components[i];
    EXPECT_EQ(x.id, model.components[i].id);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.ifc_class, y.ifc_class);
    EXPECT_EQ(x.storey, y.storey);
    EXPECT_EQ(x.systems, y.systems);
    EXPECT_EQ(x.properties, y.properties);
    EXPECT_EQ(x.properties, model.components[i].properties);
  }
}

TEST(GltfExtrasSplit, InvalidExtrasAloneStillFailTheRead) {
  const std::string text =
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"name":"a","extras":{"mepack":tru}}]})";
  ASSERT_TRUE(split(text).ok);  // the scanner does not validate scalars...
  Result<Model> read = readGltfFromMemory(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "", {});
  EXPECT_FALSE(read.ok());  // ...the parser of the extras does
}

}  // namespace
}  // namespace mepack
