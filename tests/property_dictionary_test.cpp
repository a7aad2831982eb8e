#include "formats/property_dictionary.h"

#include "formats/byte_io.h"
#include "formats/gltf_writer.h"
#include "formats/lzma_stream.h"
#include "formats/model_io.h"
#include "formats/property_dictionary_columns.h"
#include "formats/zlib_stream.h"
#include "tests/test_support.h"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include <gtest/gtest.h>

using namespace mepack;

namespace {

std::vector<PropertyRecord> sampleRecords() {
  nlohmann::json node = {{"mepack",
                          {{"id", "2O2Fr$t4X7Zf8NOew3FLOH"},
                           {"class", "IfcPipeSegment"},
                           {"systems", {"Heating supply"}},
                           {"properties",
                            {{{"set", "Pset_PipeSegmentTypeCommon"}, {"name", "NominalDiameter"},
                              {"value", "0.05"}, {"unit", "m"}, {"type", "real"}},
                             {{"set", "Custom set \xc3\xa4"}, {"name", "Length"}, {"value", "2.5"}}}}}},
                        {"n", -12}, {"u", 18446744073709551615ull}, {"f", 0.1}, {"b", true}, {"z", nullptr}};
  return {{0, {{"project", "Test"}}}, {1, node}, {5, node}};
}

}  // namespace

TEST(PropertyDictionary, BuiltinDictionaryParsesAndNamesItself) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  EXPECT_EQ(d.id, "mepack-properties-v2");
  EXPECT_GT(d.entries.size(), 100u);
  EXPECT_EQ(d.hash.substr(0, 6), "crc32:");
  EXPECT_TRUE(d.index.count("properties"));
}

TEST(PropertyDictionary, RecordsRoundTripExactly) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<PropertyRecord> records = sampleRecords();
  std::vector<uint8_t> bytes = encodePropertyRecords(records, d);
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bytes.data(), bytes.size(), d);
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back.value().size(), records.size());
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(back.value()[i].target, records[i].target);
    EXPECT_EQ(back.value()[i].value, records[i].value);
  }
}

TEST(PropertyDictionary, DictionaryStringsCostLessThanTheirText) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<PropertyRecord> records = sampleRecords();
  std::vector<uint8_t> bytes = encodePropertyRecords(records, d);
  EXPECT_LT(bytes.size(), records[1].value.dump().size());
}

TEST(PropertyDictionary, DecodingWithADifferentDictionaryFailsClearly) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<uint8_t> bytes = encodePropertyRecords(sampleRecords(), d);
  PropertyDictionary other = parsePropertyDictionary("# id: other\nalpha\nbeta\n").take();
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bytes.data(), bytes.size(), other);
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.error().find("dictionary"), std::string::npos) << back.error();
}

TEST(PropertyDictionary, MalformedDictionaryFilesAreRejected) {
  EXPECT_FALSE(parsePropertyDictionary("alpha\nbeta\n").ok());               // no id
  EXPECT_FALSE(parsePropertyDictionary("# id: x\nalpha\nalpha\n").ok());     // duplicate
  EXPECT_FALSE(parsePropertyDictionary("# id: x\nalpha\n\nbeta\n").ok());   // empty entry
  PropertyDictionary a = parsePropertyDictionary("# id: x\nalpha\nbeta\n").take();
  PropertyDictionary b = parsePropertyDictionary("# id: x\nalpha\ngamma\n").take();
  EXPECT_NE(a.hash, b.hash);
}

TEST(PropertyDictionary, EveryTruncationFailsCleanly) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<uint8_t> bytes = encodePropertyRecords(sampleRecords(), d);
  for (size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_FALSE(decodePropertyRecords(bytes.data(), n, d).ok()) << n;
  }
}

TEST(PropertyDictionary, RandomCorruptionNeverCrashes) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<uint8_t> bytes = encodePropertyRecords(sampleRecords(), d);
  std::mt19937 rng(5);
  size_t failures = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<uint8_t> bad = bytes;
    for (int k = 0; k < 2; ++k) bad[rng() % bad.size()] = uint8_t(rng());
    failures += !decodePropertyRecords(bad.data(), bad.size(), d).ok();
  }
  EXPECT_GT(failures, 0u);
}

TEST(PropertyDictionary, DeepNestingIsRejected) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  nlohmann::json v = 1;
  for (int i = 0; i < 100; ++i) v = nlohmann::json::array({v});
  std::vector<uint8_t> bytes = encodePropertyRecords({{1, v}}, d);
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bytes.data(), bytes.size(), d);
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.error().find("nested"), std::string::npos);
}

// ---- version 2: typed columns (formats/property_dictionary_columns.h) ----

namespace {

nlohmann::json row(const std::string& set, const std::string& name, const std::string& value, const char* unit = nullptr,
                   const char* type = nullptr) {
  nlohmann::json r = {{"set", set}, {"name", name}, {"value", value}};
  if (unit) r["unit"] = unit;
  if (type) r["type"] = type;
  return r;
}

// Component records with the strings version 2 codes specially (GlobalIds, UUIDs, decimals)
// and look-alikes that must stay text, repeated property sets, and records of other shapes.
std::vector<PropertyRecord> columnRecords() {
  using nlohmann::json;
  std::vector<PropertyRecord> records;
  records.push_back({0, {{"mepack", {{"properties", json::array({row("ifc", "schema", "IFC4")})}}}}});
  const char* values[] = {"0", "270", "-12.50", "0.0022249079999987", "007", "-0", "-0.0", "1e-07", "1.", ".5",
                          "9007199254740991", "9007199254740992", "12345678901234567890", "", "TRUE", "F\xc3\xbcr",
                          "8C826359-B394-49D6-BDD5-49D50F806B56", "8baf7d75-8b9b-46d0-b8ce-3ad1c19e6b19",
                          "8baf7d75-8B9B-46d0-b8ce-3ad1c19e6b19", "4lZgrXC6jDkASNXvyPr5TP", "3$$$$$$$$$$$$$$$$$$$$$",
                          "0.000000000000000000000000000000000000000000000000000000000000000000001"};
  uint32_t target = 1;
  for (const char* v : values) {
    json properties = json::array({row("Dimensions", "Width", v, "mm", "real"), row("Dimensions", "Note", v),
                                   row("Other", "Family", "Duct: Bogen"), row("Other", "Type", "Duct: Bogen"),
                                   row("Phasing", "Phase Created", "Neue Konstruktion", nullptr, "string")});
    json m = {{"id", target % 2 ? "1lZgrXC6jDkASNXvyPr5TP" : "0000000000000000000000"},
              {"class", "IfcDuctSegment"},
              {"storey", v},
              {"systems", json::array({"Zuluft", v})},
              {"properties", properties}};
    if (target % 3 == 0) m.erase("systems");
    if (target % 4 == 0) m["properties"] = json::array();
    records.push_back({target++, {{"mepack", m}}});
  }
  records.push_back({target++, {{"mepack", json::object()}}});
  // Not the component layout: foreign keys, a non-string value, a row without "set".
  records.push_back({target++, {{"mepack", {{"id", "x"}}}, {"foreign", 1}}});
  records.push_back({target++, {{"mepack", {{"properties", json::array({{{"name", "a"}, {"value", "b"}}})}}}}});
  records.push_back({target++, {{"mepack", {{"id", 5}}}}});
  records.push_back({target + 7, {{"n", -12}, {"u", 18446744073709551615ull}, {"f", 0.1}, {"b", true}, {"z", nullptr},
                                 {"t", json::array({{{"a", 1}}, {{"b", "x"}}})}}});
  return records;
}

// A file of tests/fuzz/corpus/property_stream/ (empty when missing).
std::vector<uint8_t> checkedInSeed(const std::string& name) {
  std::ifstream in(test::sourceDir() + "/tests/fuzz/corpus/property_stream/" + name, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void expectRoundTrip(const std::vector<PropertyRecord>& records, uint8_t version,
                     PropertyGrouping grouping = PropertyGrouping::kSetRuns) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<uint8_t> bytes = encodePropertyRecords(records, d, version, grouping);
  ASSERT_EQ(bytes[4], version);
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bytes.data(), bytes.size(), d);
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back.value().size(), records.size());
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(back.value()[i].target, records[i].target);
    EXPECT_EQ(back.value()[i].value, records[i].value) << back.value()[i].value.dump() << "\n" << records[i].value.dump();
  }
}

}  // namespace

TEST(PropertyColumns, ComponentRecordsAndOtherShapesRoundTripExactly) {
  for (uint8_t version : {2, 3}) {
    SCOPED_TRACE(int(version));
    expectRoundTrip(columnRecords(), version, PropertyGrouping::kSetRuns);
    expectRoundTrip(columnRecords(), version, PropertyGrouping::kWholeList);
  }
}

// ---- version 3: same-record references, noisy decimals, GlobalIds as XOR ----

namespace {

std::vector<uint8_t> deflated(const std::vector<uint8_t>& bytes) { return deflateBytes(bytes.data(), bytes.size(), 9); }

}  // namespace

TEST(PropertyColumns, AValueRepeatedInsideARecordCostsLessInVersionThree) {
  // Revit's Family / Family and Type / Type / Type Id, ArchiCAD's Name / element ids: the same
  // text in several columns of one component, new to each column.
  using nlohmann::json;
  std::vector<PropertyRecord> records;
  for (int k = 0; k < 40; ++k) {
    std::string type = "Rectangular Duct: Bogen " + std::to_string(k * 7919 % 1000);
    records.push_back({uint32_t(k + 1),
                       {{"mepack",
                         {{"class", "IfcDuctFitting"}, {"objectType", type}, {"typeName", type},
                          {"properties", json::array({row("Other", "Family", type), row("Other", "Family and Type", type),
                                                      row("Other", "Type", type), row("Other", "Type Id", type)})}}}}});
  }
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<uint8_t> v2 = encodePropertyRecords(records, d, 2), v3 = encodePropertyRecords(records, d, 3);
  EXPECT_LT(deflated(v3).size() * 10, deflated(v2).size() * 9) << deflated(v2).size() << " " << deflated(v3).size();
  expectRoundTrip(records, 3);
}

TEST(PropertyColumns, FloatNoiseDecimalsAndConsecutiveGlobalIdsCostLessInVersionThree) {
  using nlohmann::json;
  std::vector<PropertyRecord> records;
  const char* noisy[] = {"478.499999999994", "2309.00000000001", "1830.50000000003", "-0.30000000000000004",
                         "295.154641754054", "0.0999999999999996", "12.000000000000002", "7.1"};
  uint8_t id[16];
  ASSERT_TRUE(packGlobalId("1lZgrXC6jDkASNXvyPr5TP", id));
  for (int k = 0; k < 64; ++k) {
    uint8_t next[16];
    std::memcpy(next, id, 16);
    next[15] = uint8_t(next[15] + k);  // Revit numbers its GlobalIds consecutively
    json props = json::array();
    for (int i = 0; i < 8; ++i) props.push_back(row("Constraints", "Offset " + std::to_string(i), noisy[(i + k) % 8], "mm", "real"));
    records.push_back({uint32_t(k + 1), {{"mepack", {{"id", unpackGlobalId(next)}, {"class", "IfcPipeSegment"}, {"properties", props}}}}});
  }
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<uint8_t> v2 = encodePropertyRecords(records, d, 2), v3 = encodePropertyRecords(records, d, 3);
  EXPECT_LT(v3.size(), v2.size());
  EXPECT_LT(deflated(v3).size() * 10, deflated(v2).size() * 8) << deflated(v2).size() << " " << deflated(v3).size();
  expectRoundTrip(records, 3);
  expectRoundTrip(records, 3, PropertyGrouping::kWholeList);
}

TEST(PropertyColumns, HostileVersionThreeCodesFailCleanly) {
  // One component record with one property; its value column holds the code value[0] (and for
  // code 7 its distance), the numbers section the rest (a hand-made decimal).
  const PropertyDictionary& d = builtinPropertyDictionary();
  auto stream = [&](const std::vector<uint64_t>& value) {
    std::vector<ByteWriter> sections(19);  // 18 fixed sections (15 text, 16 numbers, 17 ids), 1 value column
    sections[0].varint(1);
    sections[0].u8(1);
    sections[0].u8(0x80);  // properties only
    sections[0].varint(1);
    sections[0].varint(0);
    sections[0].varint(0);
    sections[2].varint(1);
    sections[2].u8(0);
    for (int c : {3, 4}) {
      sections[size_t(c)].varint(0);
      sections[size_t(c)].varint(1);  // literal of one byte, in the text section
    }
    sections[15].raw("xy", 2);
    sections[7].varint(1);
    sections[7].varint(1);
    sections[7].varint(0);
    for (size_t i = 0; i < value.size(); ++i) sections[i == 0 || value[0] == 7 ? 18 : 16].varint(value[i]);
    ByteWriter w;
    w.raw("MPKP", 4);
    w.u8(3);
    w.varint(d.entries.size());
    w.varint(1);
    w.varint(sections.size());
    for (ByteWriter& section : sections) w.varint(section.size());
    for (ByteWriter& section : sections) w.raw(section.bytes().data(), section.size());
    return decodePropertyRecords(w.bytes().data(), w.size(), d);
  };
  Result<std::vector<PropertyRecord>> ok = stream({4, 2, 25});  // decimal 2.5
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ(ok.value()[0].value["mepack"]["properties"][0]["value"], "2.5");
  Result<std::vector<PropertyRecord>> noisy = stream({8, 12 * 2, 1, 4785, 11});  // 4785e-1 - 6e-12
  ASSERT_TRUE(noisy.ok()) << noisy.error();
  EXPECT_EQ(noisy.value()[0].value["mepack"]["properties"][0]["value"], "478.499999999994");
  for (const auto& bad : std::vector<std::vector<uint64_t>>{
           {7, 1},                                    // same-record reference in a record with no strings yet
           {8, 40 * 2, 0, (uint64_t(1) << 53) - 1, 0},  // q * 10^40: step too large
           {8, 18 * 2, 0, 1000, 0},                    // 1000 * 10^18 is past 2^53
           {8, 12 * 2 + 1, 1, 0, 0},                   // negative zero
           {8, 4 * 2, 0, 0, 1},                        // 0 - 1
           {8, 4 * 2, 4, 1, 0},                        // k not below the scale
       }) {
    Result<std::vector<PropertyRecord>> back = stream(bad);
    ASSERT_FALSE(back.ok()) << bad[0];
    EXPECT_EQ(back.error().find('\n'), std::string::npos);
    EXPECT_EQ(back.error().rfind("property stream: ", 0), 0u) << back.error();
  }
}

TEST(PropertyColumns, TheSentStreamIsTheSmallestCandidateAndDecodes) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<PropertyRecord> records = columnRecords();
  CompressedProperties c = compressPropertyRecords(records, d);
  std::vector<uint8_t> runs = encodePropertyRecords(records, d, 2, PropertyGrouping::kSetRuns);
  std::vector<uint8_t> whole = encodePropertyRecords(records, d, 2, PropertyGrouping::kWholeList);
  for (const auto* stream : {&runs, &whole}) {
    EXPECT_LE(c.deflated.size(), deflateBytes(stream->data(), stream->size(), 9).size());
    EXPECT_LE(c.deflated.size(), deflateBytes(stream->data(), stream->size(), 9, presetDictionaryText(d)).size());
  }
  Result<std::vector<uint8_t>> raw = unpackPropertyBytes(c.deflated.data(), c.deflated.size(), c.raw_size,
                                                         c.lzma ? "lzma" : "deflate", c.preset, d);
  ASSERT_TRUE(raw.ok()) << raw.error();
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(raw.value().data(), raw.value().size(), d);
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back.value().size(), records.size());
  for (size_t i = 0; i < records.size(); ++i) EXPECT_EQ(back.value()[i].value, records[i].value);
  EXPECT_TRUE(compressPropertyRecords(records, d, 9, true).preset);
}

TEST(PropertyColumns, VersionOneStreamsStillDecode) {
  expectRoundTrip(columnRecords(), 1);
  expectRoundTrip(sampleRecords(), 1);
}

TEST(PropertyColumns, GlobalIdsUuidsAndDecimalsPackOnlyWhenTheTextComesBackExactly) {
  uint8_t bytes[16];
  for (const char* id : {"1lZgrXC6jDkASNXvyPr5TP", "0000000000000000000000", "3$$$$$$$$$$$$$$$$$$$$$", "2O2Fr$t4X7Zf8NOew3FLOH"}) {
    ASSERT_TRUE(packGlobalId(id, bytes)) << id;
    EXPECT_EQ(unpackGlobalId(bytes), id);
  }
  for (const char* not_id : {"4lZgrXC6jDkASNXvyPr5TP", "1lZgrXC6jDkASNXvyPr5T", "1lZgrXC6jDkASNXvyPr5T-"}) {
    EXPECT_FALSE(packGlobalId(not_id, bytes)) << not_id;
  }
  uint32_t scale = 0;
  bool negative = false;
  uint64_t magnitude = 0;
  for (const char* text : {"0", "270", "-12.50", "0.05", "0.0", "9007199254740991", "-0.000001"}) {
    ASSERT_TRUE(parseDecimal(text, &scale, &negative, &magnitude)) << text;
    EXPECT_EQ(formatDecimal(scale, negative, magnitude), text);
  }
  for (const char* text : {"007", "-0", "-0.0", "1e-07", "1.", ".5", "+1", "9007199254740992", "1 ", "", "-", "0x10"}) {
    EXPECT_FALSE(parseDecimal(text, &scale, &negative, &magnitude)) << text;
  }
}

TEST(PropertyColumns, RepeatedPropertySetsCostLessThanTheirFirstOccurrence) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  nlohmann::json properties = nlohmann::json::array();
  for (int k = 0; k < 20; ++k) properties.push_back(row("Custom Set", "Custom name " + std::to_string(k), "value " + std::to_string(k)));
  nlohmann::json record = {{"mepack", {{"class", "IfcValve"}, {"properties", properties}}}};
  size_t one = encodePropertyRecords({{1, record}}, d).size();
  size_t two = encodePropertyRecords({{1, record}, {2, record}}, d).size();
  EXPECT_LT(two - one, 10u) << one << " " << two;  // the second: target, kind, mask, group count, layout, repeat
}

TEST(PropertyColumns, EveryTruncationAndCorruptionFailsCleanly) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  for (uint8_t version : {2, 3, 4, 5, 6}) {
    SCOPED_TRACE(int(version));
    std::vector<uint8_t> bytes = encodePropertyRecords(columnRecords(), d, version);
    for (size_t n = 0; n < bytes.size(); ++n) {
      EXPECT_FALSE(decodePropertyRecords(bytes.data(), n, d).ok()) << n;
    }
    std::mt19937 rng(7);
    size_t failures = 0;
    for (int trial = 0; trial < 3000; ++trial) {
      std::vector<uint8_t> bad = bytes;
      for (int k = 0; k < 2; ++k) bad[rng() % bad.size()] = uint8_t(rng());
      Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bad.data(), bad.size(), d);
      failures += !back.ok();
      if (!back.ok()) {
        EXPECT_EQ(back.error().find('\n'), std::string::npos) << back.error();
      }
    }
    EXPECT_GT(failures, 0u);
  }
}

TEST(PropertyColumns, AStreamOfRepeatedGroupsCannotExpandWithoutBound) {
  // Hand-made stream: one definition, a layout of it 1000 times, one record whose 1000 groups
  // all repeat the first: 2 bytes restore 1000 rows, so the decoder must stop at its row bound.
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<ByteWriter> sections(16);
  ByteWriter& s = sections[0];
  s.varint(1);     // target delta
  s.u8(1);         // component record
  s.u8(0x80);      // properties only
  s.varint(1000);  // groups
  s.varint(0);
  s.varint(0);     // the first: new values
  for (int g = 1; g < 1000; ++g) {
    s.varint(0);
    s.varint(1);   // repeat of group 1 of layout 0
  }
  sections[2].varint(1);
  sections[2].u8(0);
  for (int c : {3, 4}) {
    sections[size_t(c)].varint(0);  // literal "x"
    sections[size_t(c)].varint(1);
    sections[size_t(c)].u8('x');
  }
  sections[7].varint(1);
  sections[7].varint(1000);
  for (int k = 0; k < 1000; ++k) sections[7].varint(k == 0 ? 0 : 1);  // definition 0 each time
  sections[15].varint(0);
  sections[15].varint(0);  // literal ""
  for (int k = 1; k < 1000; ++k) sections[15].varint(7);  // back-reference to it
  ByteWriter w;
  w.raw("MPKP", 4);
  w.u8(2);
  w.varint(d.entries.size());
  w.varint(1);
  w.varint(sections.size());
  for (ByteWriter& section : sections) w.varint(section.size());
  for (ByteWriter& section : sections) w.raw(section.bytes().data(), section.size());
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(w.bytes().data(), w.size(), d);
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.error().find("bound"), std::string::npos) << back.error();
}

TEST(PropertyColumns, EveryRealModelsPropertiesRoundTripExactlyAndShrinkOverall) {
  if (test::sharedModel("eneff-bim/4.1_AHUheating_VDI6020.ifc").empty()) GTEST_SKIP() << "shared models not found";
  const PropertyDictionary& d = builtinPropertyDictionary();
  size_t models = 0, v1_total = 0, v2_total = 0, v3_total = 0;
  for (const auto& dir : std::filesystem::directory_iterator(test::modelsDir())) {
    if (!dir.is_directory()) continue;
    for (const auto& file : std::filesystem::directory_iterator(dir.path())) {
      std::string ext = file.path().extension().string();
      if (ext != ".ifc" && ext != ".gltf") continue;
      SCOPED_TRACE(file.path().filename().string());
      Result<Model> model = readModel(file.path().string());
      ASSERT_TRUE(model.ok()) << model.error();
      Result<GltfDocument> doc = buildGltfDocument(model.value(), WriteOptions{}, GltfWriteHooks{}, "", false);
      ASSERT_TRUE(doc.ok()) << doc.error();
      std::vector<PropertyRecord> records;
      const nlohmann::json& j = doc.value().json;
      if (j["asset"].contains("extras")) records.push_back({0, j["asset"]["extras"]});
      for (size_t n = 0; n < j["nodes"].size(); ++n) {
        if (j["nodes"][n].contains("extras")) records.push_back({uint32_t(n + 1), j["nodes"][n]["extras"]});
      }
      ASSERT_FALSE(records.empty());
      std::vector<uint8_t> v2 = encodePropertyRecords(records, d, 2), v3 = encodePropertyRecords(records, d, 3);
      for (uint8_t version : {2, 3, 4, 5, 6}) {
        for (PropertyGrouping grouping : {PropertyGrouping::kSetRuns, PropertyGrouping::kWholeList}) {
          std::vector<uint8_t> stream = encodePropertyRecords(records, d, version, grouping);
          Result<std::vector<PropertyRecord>> back = decodePropertyRecords(stream.data(), stream.size(), d);
          ASSERT_TRUE(back.ok()) << back.error();
          ASSERT_EQ(back.value().size(), records.size());
          for (size_t i = 0; i < records.size(); ++i) {
            ASSERT_EQ(back.value()[i].target, records[i].target);
            ASSERT_EQ(back.value()[i].value, records[i].value) << "version " << int(version) << " record " << i;
          }
        }
      }
      std::vector<uint8_t> v1 = encodePropertyRecords(records, d, 1);
      size_t z1 = deflateBytes(v1.data(), v1.size(), 9).size(), z2 = deflateBytes(v2.data(), v2.size(), 9).size();
      size_t z3 = deflateBytes(v3.data(), v3.size(), 9).size();
      std::printf("  %-45s records %5zu  v1 %7zu  v2 %7zu  v3 %7zu bytes after deflate\n", file.path().stem().c_str(),
                  records.size(), z1, z2, z3);
      v1_total += z1;
      v2_total += z2;
      v3_total += z3;
      ++models;
    }
  }
  EXPECT_GE(models, 2u);
  EXPECT_LT(v2_total, v1_total);
  EXPECT_LT(v3_total, v2_total);
}

TEST(PropertyColumns, TheCheckedInVersionThreeSeedDecodesToTheRecordsOfARealModel) {
  // tests/fuzz/corpus/property_stream/v3_part02.bin: the stream `mepack optimize` sent for
  // PART02_Wilfer (session 4): the asset record and one component with 95 properties.
  std::vector<uint8_t> bytes = checkedInSeed("v3_part02.bin");
  ASSERT_GT(bytes.size(), 5u);
  EXPECT_EQ(bytes[4], 3);
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bytes.data(), bytes.size(), builtinPropertyDictionary());
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back.value().size(), 2u);
  EXPECT_EQ(back.value()[0].target, 0u);
  const nlohmann::json& m = back.value()[1].value["mepack"];
  uint8_t id[16];
  EXPECT_TRUE(packGlobalId(m["id"].get<std::string>(), id));
  EXPECT_EQ(m["properties"].size(), 95u);
  // The same records encode to a stream that decodes to them again.
  std::vector<uint8_t> again = encodePropertyRecords(back.value(), builtinPropertyDictionary(), 3);
  Result<std::vector<PropertyRecord>> twice = decodePropertyRecords(again.data(), again.size(), builtinPropertyDictionary());
  ASSERT_TRUE(twice.ok()) << twice.error();
  EXPECT_EQ(twice.value()[1].value, back.value()[1].value);
}

TEST(PropertyColumns, TheCheckedInFuzzSeedsAreValidVersionTwoStreams) {
  // tests/fuzz/corpus/property_stream/ (written by a separate encoder, so this also checks that
  // the C++ decoder follows docs/extensions/MEPACK_properties.md rather than only its own encoder).
  std::vector<uint8_t> bytes = checkedInSeed("v2_components.bin");
  ASSERT_GT(bytes.size(), 5u);
  EXPECT_EQ(bytes[4], 2);
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bytes.data(), bytes.size(), builtinPropertyDictionary());
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back.value().size(), 5u);
  EXPECT_EQ(back.value()[1].value["mepack"]["id"], "1lZgrXC6jDkASNXvyPr5TP");
  EXPECT_EQ(back.value()[2].value["mepack"]["properties"], back.value()[1].value["mepack"]["properties"]);
  EXPECT_EQ(back.value()[3].value["mepack"]["id"], "8baf7d75-8b9b-46d0-b8ce-3ad1c19e6b19");
  EXPECT_EQ(back.value()[4].value["extra"][2], 0.5);
}

// ---- "compression": "lzma": LZMA with the dictionary text as preset window ----

TEST(PropertyLzma, TheSentStreamIsLzmaWhenThatIsSmallerAndDecodesExactly) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<PropertyRecord> records = columnRecords();
  CompressedProperties deflate_only = compressPropertyRecords(records, d, 9, false, 15, false);
  EXPECT_FALSE(deflate_only.lzma);
  CompressedProperties c = compressPropertyRecords(records, d);
  EXPECT_LE(c.deflated.size(), deflate_only.deflated.size());
  std::vector<uint8_t> stream = encodePropertyRecords(records, d, kPropertyStreamVersion, c.grouping);
  if (c.lzma) {
    EXPECT_TRUE(c.preset);
    EXPECT_LT(c.deflated.size(), deflate_only.deflated.size());
    for (uint32_t lc = 0; lc <= 3; ++lc) {
      EXPECT_LE(c.deflated.size(), lzmaBytesWithPreset(stream.data(), stream.size(), presetDictionaryText(d), lc).size());
    }
  }
  for (const CompressedProperties* sent : {&c, &deflate_only}) {
    Result<std::vector<uint8_t>> raw = unpackPropertyBytes(sent->deflated.data(), sent->deflated.size(), sent->raw_size,
                                                           sent->lzma ? "lzma" : "deflate", sent->preset, d);
    ASSERT_TRUE(raw.ok()) << raw.error();
    Result<std::vector<PropertyRecord>> back = decodePropertyRecords(raw.value().data(), raw.value().size(), d);
    ASSERT_TRUE(back.ok()) << back.error();
    ASSERT_EQ(back.value().size(), records.size());
    for (size_t i = 0; i < records.size(); ++i) EXPECT_EQ(back.value()[i].value, records[i].value);
  }
}

TEST(PropertyLzma, ThePresetWindowMakesDictionaryTextCheapAndIsNeededToDecode) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  const std::string preset = presetDictionaryText(d);
  // Dictionary entries as raw text: with the window they are matches into it.
  std::string text;
  for (size_t i = 0; i < d.entries.size(); i += 7) text += d.entries[i] + "\n";
  const auto* bytes = reinterpret_cast<const uint8_t*>(text.data());
  std::vector<uint8_t> with = lzmaBytesWithPreset(bytes, text.size(), preset, 1);
  std::vector<uint8_t> without = lzmaBytesWithPreset(bytes, text.size(), std::string(), 1);
  ASSERT_FALSE(with.empty());
  EXPECT_LT(with.size() * 2, without.size());
  Result<std::vector<uint8_t>> back = unpackPropertyBytes(with.data(), with.size(), text.size(), "lzma", true, d);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(std::string(back.value().begin(), back.value().end()), text);
  Result<std::vector<uint8_t>> no_window = unpackPropertyBytes(with.data(), with.size(), text.size(), "lzma", false, d);
  EXPECT_TRUE(!no_window.ok() || std::string(no_window.value().begin(), no_window.value().end()) != text);
  Result<std::vector<uint8_t>> unknown = unpackPropertyBytes(with.data(), with.size(), text.size(), "brotli", true, d);
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().find('\n'), std::string::npos);
  EXPECT_NE(unknown.error().find("brotli"), std::string::npos);
  // Position bits are not allowed with a preset (the properties byte is lc alone).
  std::vector<uint8_t> bad = with;
  bad[0] = uint8_t(1 + 45 * 2);
  EXPECT_FALSE(unpackPropertyBytes(bad.data(), bad.size(), text.size(), "lzma", true, d).ok());
  EXPECT_FALSE(unpackPropertyBytes(with.data(), with.size(), text.size() + 1, "lzma", true, d).ok());
  EXPECT_FALSE(unpackPropertyBytes(with.data(), with.size() - 1, text.size(), "lzma", true, d).ok());
}

TEST(PropertyLzma, JavaScriptDecoderEqualsLiblzmaWithThePresetWindowOnStreamsAndCorruptions) {
  if (test::runCommand("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  const PropertyDictionary& d = builtinPropertyDictionary();
  const std::string preset = presetDictionaryText(d);
  std::vector<PropertyRecord> records = columnRecords();
  std::vector<uint8_t> stream = encodePropertyRecords(records, d, kPropertyStreamVersion, PropertyGrouping::kSetRuns);
  struct Case {
    std::vector<uint8_t> bytes;
    size_t size;
  };
  std::vector<Case> cases;
  std::mt19937 rng(11);
  for (uint32_t lc = 0; lc <= 4; ++lc) {
    std::vector<uint8_t> x = lzmaBytesWithPreset(stream.data(), stream.size(), preset, lc);
    ASSERT_FALSE(x.empty());
    cases.push_back({x, stream.size()});
    cases.push_back({x, stream.size() - 1});
    for (int trial = 0; trial < 30; ++trial) {
      std::vector<uint8_t> bad = x;
      for (int k = 0; k < 1 + trial % 3; ++k) bad[1 + rng() % (bad.size() - 1)] = uint8_t(rng());
      cases.push_back({bad, stream.size()});
    }
  }
  std::vector<uint8_t> position_bits = cases[0].bytes;
  position_bits[0] = uint8_t(1 + 9);
  cases.push_back({position_bits, stream.size()});
  test::TempDir dir;
  auto write = [](const std::string& path, const void* data, size_t size) {
    std::ofstream out(path, std::ios::binary);
    out.write(static_cast<const char*>(data), std::streamsize(size));
  };
  write(dir.file("preset.bin"), preset.data(), preset.size());
  for (size_t i = 0; i < cases.size(); ++i) {
    write(dir.file("c" + std::to_string(i) + ".lzma"), cases[i].bytes.data(), cases[i].bytes.size());
    const std::string size = std::to_string(cases[i].size);
    write(dir.file("c" + std::to_string(i) + ".size"), size.data(), size.size());
  }
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/property_lzma.mjs' '" + dir.path() + "'";
  ASSERT_EQ(test::runCommand(command), 0) << command;
  size_t decoded = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    Result<std::vector<uint8_t>> cpp = unpackPropertyBytes(cases[i].bytes.data(), cases[i].bytes.size(), cases[i].size,
                                                           "lzma", true, d);
    const std::string js = test::readText(dir.file("c" + std::to_string(i) + ".lzma.js.out"), "(missing)");
    const bool js_error = js.rfind("error: ", 0) == 0;
    ASSERT_EQ(!cpp.ok(), js_error) << "case " << i << ": C++ " << (cpp.ok() ? "ok" : cpp.error()) << " / JS " << js.substr(0, 120);
    if (cpp.ok()) {
      ++decoded;
      ASSERT_TRUE(std::string(cpp.value().begin(), cpp.value().end()) == js) << "case " << i << " decodes differently";
    }
  }
  EXPECT_GE(decoded, 5u);
}

// ---- version 4: layouts as permutations of earlier layouts ----

namespace {

// Components whose "Other" set has the same eight properties in a different order each time (as
// Revit writes them), and whose values differ, so the groups are new.
std::vector<PropertyRecord> shuffledSetRecords() {
  std::mt19937 rng(3);
  std::vector<std::string> names = {"InstallationDate", "SerialNumber", "AssetIdentifier", "BarCode",
                                    "WarrantyStartDate", "TagNumber", "Color", "Finish"};
  std::vector<PropertyRecord> records;
  for (uint32_t c = 0; c < 60; ++c) {
    std::shuffle(names.begin(), names.end(), rng);
    nlohmann::json properties = nlohmann::json::array();
    properties.push_back(row("Identity Data", "Mark", std::to_string(c)));
    for (const std::string& n : names) properties.push_back(row("Other", n, c % 3 ? "N/A" : std::to_string(c)));
    records.push_back({c + 1, {{"mepack", {{"class", "IfcFlowTerminal"}, {"properties", properties}}}}});
  }
  return records;
}

// A hand-made version-4 stream: `definitions` definitions (value of definition k: dictionary entry
// k), the given layouts section, and one component of one new group of layout `layout_used`.
Result<std::vector<PropertyRecord>> layoutStream(const std::vector<uint64_t>& layouts, size_t definitions,
                                                 uint64_t layout_used) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<ByteWriter> sections(18 + definitions);
  sections[0].varint(1);
  sections[0].u8(1);
  sections[0].u8(0x80);
  sections[0].varint(1);
  sections[0].varint(layout_used);
  sections[0].varint(0);
  sections[2].varint(definitions);
  for (size_t k = 0; k < definitions; ++k) {
    sections[2].u8(0);
    for (int c : {3, 4}) {
      sections[size_t(c)].varint(0);
      sections[size_t(c)].varint(1);
      sections[15].raw(c == 3 ? "s" : "n", 1);
    }
    sections[18 + k].varint(1);  // value: dictionary entry k
    sections[18 + k].varint(k);
  }
  for (uint64_t v : layouts) sections[7].varint(v);
  ByteWriter w;
  w.raw("MPKP", 4);
  w.u8(4);
  w.varint(d.entries.size());
  w.varint(1);
  w.varint(sections.size());
  for (ByteWriter& section : sections) w.varint(section.size());
  for (ByteWriter& section : sections) w.raw(section.bytes().data(), section.size());
  return decodePropertyRecords(w.bytes().data(), w.size(), d);
}

}  // namespace

TEST(PropertyColumns, ReorderedPropertySetsCostLessInVersionFourAndRoundTripExactly) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<PropertyRecord> records = shuffledSetRecords();
  expectRoundTrip(records, 4, PropertyGrouping::kSetRuns);
  expectRoundTrip(records, 4, PropertyGrouping::kWholeList);
  expectRoundTrip(columnRecords(), 4, PropertyGrouping::kSetRuns);
  expectRoundTrip(columnRecords(), 4, PropertyGrouping::kWholeList);
  expectRoundTrip(sampleRecords(), 4);
  std::vector<uint8_t> v3 = encodePropertyRecords(records, d, 3), v4 = encodePropertyRecords(records, d, 4);
  size_t z3 = deflateBytes(v3.data(), v3.size(), 9).size(), z4 = deflateBytes(v4.data(), v4.size(), 9).size();
  EXPECT_LT(z4, z3);
}

TEST(PropertyColumns, HostileVersionFourLayoutsFailCleanly) {
  // Layouts: [0 1 2] as deltas, then the permutation of layout 0 given by indices (2, 0).
  Result<std::vector<PropertyRecord>> ok = layoutStream({2, 6, 0, 0, 0, 3, 2, 0}, 3, 1);
  ASSERT_TRUE(ok.ok()) << ok.error();
  const nlohmann::json& rows = ok.value()[0].value["mepack"]["properties"];
  ASSERT_EQ(rows.size(), 3u);
  const PropertyDictionary& d = builtinPropertyDictionary();
  EXPECT_EQ(rows[0]["value"], d.entries[2]);
  EXPECT_EQ(rows[1]["value"], d.entries[0]);
  EXPECT_EQ(rows[2]["value"], d.entries[1]);
  for (const auto& bad : std::vector<std::vector<uint64_t>>{
           {2, 6, 0, 0, 0, 1},        // permutation at distance 0
           {2, 6, 0, 0, 0, 5, 0, 0},  // distance 2 from layout 1: before the first layout
           {1, 3},                    // the first layout a permutation
           {2, 6, 0, 0, 0, 3, 3, 0},  // index 3 of 3 left
           {2, 6, 0, 0, 0, 3, 0, 2},  // index 2 of 2 left
           {2, 6, 0, 0, 0, 3, 0},     // truncated permutation
           {1, 0},                    // a layout of 0 definitions
       }) {
    Result<std::vector<PropertyRecord>> back = layoutStream(bad, 3, 1);
    ASSERT_FALSE(back.ok()) << bad[1];
    EXPECT_EQ(back.error().find('\n'), std::string::npos);
    EXPECT_EQ(back.error().rfind("property stream: ", 0), 0u) << back.error();
  }
  // A permutation of a layout longer than 64 is refused (the decoder's work is quadratic in k).
  std::vector<uint64_t> long_layout = {2, 2 * 65};
  for (int k = 0; k < 65; ++k) long_layout.push_back(0);
  long_layout.push_back(3);
  for (int k = 0; k < 64; ++k) long_layout.push_back(0);
  Result<std::vector<PropertyRecord>> too_long = layoutStream(long_layout, 65, 0);
  ASSERT_FALSE(too_long.ok());
  EXPECT_NE(too_long.error().find("longer than 64"), std::string::npos) << too_long.error();
  long_layout[1] = 2 * 64;
  long_layout.erase(long_layout.begin() + 2);
  long_layout.pop_back();
  Result<std::vector<PropertyRecord>> at_limit = layoutStream(long_layout, 64, 1);
  EXPECT_TRUE(at_limit.ok()) << at_limit.error();
}

// ---- version 5: back-references by recency, decimal scales in the column ----

namespace {

// Version 7: components of three types in a shuffled order (as a building's pipes, bends and
// valves follow the network), each type with its own class, predefined type, object type and
// property values, a Length of its own per component, and every fourth component of a type a
// copy of that type's previous one.
std::vector<PropertyRecord> typedRecords() {
  std::mt19937 rng(7);
  const char* names[3] = {"Pipe Types:Kupfer", "Bogen Kupfer:Allgemein", "Valve:DN15"};
  const char* classes[3] = {"IfcPipeSegment", "IfcPipeFitting", "IfcValve"};
  const char* predefined[3] = {"RIGIDSEGMENT", "BEND", "ISOLATING"};
  std::vector<PropertyRecord> records;
  int seen[3] = {0, 0, 0};
  std::string last_length[3];
  for (uint32_t c = 0; c < 150; ++c) {
    const int t = int(rng() % 3);
    const std::string length = seen[t] % 4 == 3 ? last_length[t] : std::to_string(200 + rng() % 5000) + "." + std::to_string(rng() % 1000);
    last_length[t] = length;
    ++seen[t];
    nlohmann::json properties = nlohmann::json::array();
    properties.push_back(row("Constraints", "Horizontal Justification", t == 1 ? "Left" : "Center"));
    properties.push_back(row("Dimensions", "Size", "DN" + std::to_string(15 + 5 * t) + " mm"));
    properties.push_back(row("Dimensions", "Length", length));
    properties.push_back(row("Mechanical", "Material", t == 2 ? "Messing" : "Kupfer"));
    properties.push_back(row("Other", "Family", std::string(names[t]) + " family"));
    properties.push_back(row("Other", "Type", std::string(names[t]) + " type"));
    records.push_back({c + 1, {{"mepack", {{"class", classes[t]}, {"predefinedType", predefined[t]},
                                           {"objectType", std::string(names[t]) + ":" + std::to_string(1000 + t)},
                                           {"typeName", names[t]}, {"properties", properties}}}}});
  }
  return records;
}

// Components whose "Length" alternates between a few of many distinct values in pairs (as Revit
// writes an element and its parts, or pairs of fittings), with a "Mark" of their own.
std::vector<PropertyRecord> recentValueRecords() {
  std::mt19937 rng(5);
  std::vector<std::string> lengths;
  for (int i = 0; i < 40; ++i) lengths.push_back(std::to_string(100 + 37 * i) + "." + std::to_string(i % 10));
  std::vector<PropertyRecord> records;
  size_t current = 0;
  for (uint32_t c = 0; c < 200; ++c) {
    if (c % 2 == 0) current = rng() % lengths.size();
    nlohmann::json properties = nlohmann::json::array();
    properties.push_back(row("Identity Data", "Mark", std::to_string(c)));
    properties.push_back(row("Dimensions", "Length", lengths[current]));
    properties.push_back(row("Dimensions", "Offset", c % 5 ? "20.0000000000025" : "19.9999999999998"));
    records.push_back({c + 1, {{"mepack", {{"class", "IfcPipeSegment"}, {"properties", properties}}}}});
  }
  return records;
}

// A hand-made version-5 stream: one definition, and one component of one new group per value
// code list in `values` (each a list of varints in the definition's value column).
// Version 7: `group_codes`, when given, is each component's group count code (0: the groups of
// the type's previous record, n + 1: n groups) instead of one group.
Result<std::vector<PropertyRecord>> recentStream(uint8_t version, const std::vector<std::vector<uint64_t>>& values,
                                                 const std::vector<uint64_t>& group_codes = {}) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<ByteWriter> sections(19);
  sections[2].varint(1);
  sections[2].u8(0);
  for (int c : {3, 4}) {
    sections[size_t(c)].varint(0);
    sections[size_t(c)].varint(1);
    sections[15].raw(c == 3 ? "s" : "n", 1);
  }
  sections[7].varint(1);
  sections[7].varint(version >= 4 ? 2 : 1);
  sections[7].varint(0);
  for (size_t i = 0; i < values.size(); ++i) {
    sections[0].varint(1);
    sections[0].u8(1);
    sections[0].u8(0x80);
    const uint64_t group_code = i < group_codes.size() ? group_codes[i] : version >= 7 ? 2 : 1;
    sections[0].varint(group_code);
    if (group_code != 0) {
      sections[0].varint(0);
      sections[0].varint(0);
    }
    for (uint64_t v : values[i]) sections[18].varint(v);
  }
  ByteWriter w;
  w.raw("MPKP", 4);
  w.u8(version);
  w.varint(d.entries.size());
  w.varint(values.size());
  w.varint(sections.size());
  for (ByteWriter& section : sections) w.varint(section.size());
  for (ByteWriter& section : sections) w.raw(section.bytes().data(), section.size());
  return decodePropertyRecords(w.bytes().data(), w.size(), d);
}

std::vector<std::string> valuesOf(const std::vector<PropertyRecord>& records) {
  std::vector<std::string> out;
  for (const PropertyRecord& r : records) out.push_back(r.value["mepack"]["properties"][0]["value"].get<std::string>());
  return out;
}

}  // namespace

namespace {

// `records` and the other sample records round-trip exactly in `version`, and `records` are
// smaller (LZMA with the preset window, as sent) than in the version before.
void expectRoundTripAndFewerBytesThanTheVersionBefore(const std::vector<PropertyRecord>& records, uint8_t version) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  for (PropertyGrouping grouping : {PropertyGrouping::kSetRuns, PropertyGrouping::kWholeList}) {
    expectRoundTrip(records, version, grouping);
    expectRoundTrip(columnRecords(), version, grouping);
    expectRoundTrip(shuffledSetRecords(), version, grouping);
  }
  expectRoundTrip(sampleRecords(), version);
  std::vector<uint8_t> before = encodePropertyRecords(records, d, uint8_t(version - 1));
  std::vector<uint8_t> now = encodePropertyRecords(records, d, version);
  const std::string preset = presetDictionaryText(d);
  EXPECT_LT(lzmaBytesWithPreset(now.data(), now.size(), preset, 1).size(),
            lzmaBytesWithPreset(before.data(), before.size(), preset, 1).size());
}

}  // namespace

TEST(PropertyColumns, RecentValuesCostLessInVersionFiveAndRoundTripExactly) {
  expectRoundTripAndFewerBytesThanTheVersionBefore(recentValueRecords(), 5);
}

TEST(PropertyColumns, VersionFiveBackReferencesNameTheLatestStringsFirst) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  // Entries 5, 6, 7; then rank 0 (7), rank 2 (5, the oldest of three), seen index 1 (6) after
  // the eight ranks, then rank 0 again: 6, now the latest.
  Result<std::vector<PropertyRecord>> ok = recentStream(5, {{1, 5}, {1, 6}, {1, 7}, {13}, {15}, {13 + 8 + 1}, {13}});
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ(valuesOf(ok.value()), (std::vector<std::string>{d.entries[5], d.entries[6], d.entries[7], d.entries[7],
                                                            d.entries[5], d.entries[6], d.entries[6]}));
  // The same codes in version 4 are first-seen indices: 13 is entry 5, 15 entry 7.
  Result<std::vector<PropertyRecord>> v4 = recentStream(4, {{1, 5}, {1, 6}, {1, 7}, {13}, {15}});
  ASSERT_TRUE(v4.ok()) << v4.error();
  EXPECT_EQ(valuesOf(v4.value()).back(), d.entries[7]);
  for (const auto& bad : std::vector<std::vector<std::vector<uint64_t>>>{
           {{13}},                        // nothing seen yet
           {{1, 5}, {14}},                // rank 1 with one string seen
           {{1, 5}, {1, 6}, {13 + 7}},    // rank 7 with two
           {{1, 5}, {13 + 8 + 1}},        // seen index 1 of one
           {{1, 5}, {uint64_t(1) << 62}}, // a huge rank
       }) {
    Result<std::vector<PropertyRecord>> back = recentStream(5, bad);
    ASSERT_FALSE(back.ok());
    EXPECT_EQ(back.error().find('\n'), std::string::npos);
    EXPECT_EQ(back.error().rfind("property stream: ", 0), 0u) << back.error();
  }
  // Decimal scales are in the column in version 5: a code 4 without its scale byte is truncated.
  Result<std::vector<PropertyRecord>> no_scale = recentStream(5, {{4}});
  ASSERT_FALSE(no_scale.ok());
  EXPECT_NE(no_scale.error().find("decimal"), std::string::npos) << no_scale.error();
}

TEST(PropertyColumns, JavaScriptDecoderEqualsTheCppDecoderOnVersionFiveToSevenStreamsAndCorruptions) {
  if (test::runCommand("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "node not installed";
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<std::vector<uint8_t>> cases;
  std::mt19937 rng(17);
  for (const auto& records : {recentValueRecords(), columnRecords(), shuffledSetRecords(), typedRecords()}) {
    for (auto [version, grouping] : {std::pair{5, PropertyGrouping::kSetRuns}, std::pair{5, PropertyGrouping::kWholeList},
                                     std::pair{6, PropertyGrouping::kSetRuns}, std::pair{6, PropertyGrouping::kWholeList},
                                     std::pair{7, PropertyGrouping::kSetRuns}, std::pair{7, PropertyGrouping::kWholeList}}) {
      std::vector<uint8_t> stream = encodePropertyRecords(records, d, uint8_t(version), grouping);
      cases.push_back(stream);
      for (int trial = 0; trial < 25; ++trial) {
        std::vector<uint8_t> bad = stream;
        if (trial % 5 == 0) {
          bad.resize(bad.size() - 1 - rng() % (bad.size() / 2));
        } else {
          for (int k = 0; k < 1 + trial % 3; ++k) bad[5 + rng() % (bad.size() - 5)] = uint8_t(rng());
        }
        cases.push_back(bad);
      }
    }
  }
  test::TempDir dir;
  for (size_t i = 0; i < cases.size(); ++i) {
    std::ofstream out(dir.file("c" + std::to_string(i) + ".mpkp"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(cases[i].data()), std::streamsize(cases[i].size()));
  }
  std::string command = "node '" + test::sourceDir() + "/formats/js/tests/property_streams.mjs' '" + dir.path() + "'";
  ASSERT_EQ(test::runCommand(command), 0) << command;
  size_t decoded = 0, failed = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    Result<std::vector<PropertyRecord>> cpp = decodePropertyRecords(cases[i].data(), cases[i].size(), d);
    const nlohmann::json js = nlohmann::json::parse(test::readText(dir.file("c" + std::to_string(i) + ".mpkp.js.json"), "null"));
    const bool js_error = js.is_string() && js.get<std::string>().rfind("error: ", 0) == 0;
    ASSERT_EQ(!cpp.ok(), js_error) << "case " << i << ": C++ " << (cpp.ok() ? "ok" : cpp.error()) << " / JS " << js.dump().substr(0, 120);
    if (!cpp.ok()) {
      ++failed;
      continue;
    }
    nlohmann::json records = nlohmann::json::array();
    for (const PropertyRecord& r : cpp.value()) records.push_back({{"target", r.target}, {"value", r.value}});
    try {
      (void)records.dump();
    } catch (const nlohmann::json::exception&) {
      continue;  // a corruption decoded to bytes that are not UTF-8: JS has U+FFFD there, C++ the bytes
    }
    ++decoded;
    ASSERT_TRUE(js == records) << "case " << i << " decodes differently";
  }
  EXPECT_GE(decoded, 6u);
  EXPECT_GE(failed, 20u);
}

TEST(PropertyColumns, TheCheckedInVersionFiveSeedDecodesAndEncodesToTheSameBytes) {
  // tests/fuzz/corpus/property_stream/v5_recent.bin: written by fuzz_make_seeds (records_v5_recent.bin),
  // twelve components whose Length values recur by recency.
  std::vector<uint8_t> bytes = checkedInSeed("v5_recent.bin");
  ASSERT_GT(bytes.size(), 5u);
  EXPECT_EQ(bytes[4], 5);
  Result<std::vector<PropertyRecord>> back = decodePropertyRecords(bytes.data(), bytes.size(), builtinPropertyDictionary());
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_EQ(back.value().size(), 12u);
  EXPECT_EQ(back.value()[4].value["mepack"]["properties"][1]["value"], "1.25");
  EXPECT_EQ(back.value()[9].value["mepack"]["properties"][1]["value"], "9.25");
  EXPECT_EQ(encodePropertyRecords(back.value(), builtinPropertyDictionary(), 5, PropertyGrouping::kWholeList), bytes);
}

// ---- version 6: dictionary entries as distances within their column ----

namespace {

// Components whose properties are standard IFC names of the dictionary, with dictionary values
// (enumerations), in the dictionary's order.
std::vector<PropertyRecord> dictionaryNameRecords() {
  const PropertyDictionary& d = builtinPropertyDictionary();
  std::vector<PropertyRecord> records;
  for (uint32_t c = 0; c < 30; ++c) {
    nlohmann::json properties = nlohmann::json::array();
    for (size_t k = 0; k < 12; ++k) {
      properties.push_back(row("Set" + std::to_string(c), d.entries[200 + 13 * c + k], d.entries[400 + 7 * c + k]));
    }
    records.push_back({c + 1, {{"mepack", {{"class", "IfcPipeSegment"}, {"properties", properties}}}}});
  }
  return records;
}

}  // namespace

TEST(PropertyColumns, NeighbouringDictionaryEntriesCostLessInVersionSixAndRoundTripExactly) {
  expectRoundTripAndFewerBytesThanTheVersionBefore(dictionaryNameRecords(), 6);
  expectRoundTrip(recentValueRecords(), 6, PropertyGrouping::kWholeList);
  EXPECT_GE(kPropertyStreamVersion, 6);
}

TEST(PropertyColumns, VersionSixDictionaryDistancesOutsideTheDictionaryFailCleanly) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  const uint64_t n = d.entries.size();
  // Entry 5 (zigzag 10 from 0), then +0 from 6 (entry 6), then -3 from 7 (zigzag 5: entry 4),
  // then the last entry (distance n - 1 - 5 from 5).
  Result<std::vector<PropertyRecord>> ok = recentStream(6, {{1, 10}, {1, 0}, {1, 5}, {1, 2 * (n - 6)}});
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ(valuesOf(ok.value()), (std::vector<std::string>{d.entries[5], d.entries[6], d.entries[4], d.entries[n - 1]}));
  for (const auto& bad : std::vector<std::vector<std::vector<uint64_t>>>{
           {{1, 1}},                       // entry -1
           {{1, 10}, {1, 13}},             // 6 - 7
           {{1, 2 * n}},                   // entry n
           {{1, 10}, {1, 2 * (n - 6)}},    // 6 + n - 6
           {{1, uint64_t(1) << 62}},       // far past the end
           {{1, (uint64_t(1) << 62) + 1}}, // far before the start
           {{1}},                          // truncated
       }) {
    Result<std::vector<PropertyRecord>> back = recentStream(6, bad);
    ASSERT_FALSE(back.ok());
    EXPECT_EQ(back.error().find('\n'), std::string::npos);
    EXPECT_NE(back.error().find("property stream: "), std::string::npos) << back.error();
  }
  // The same codes in version 5 are plain indices.
  Result<std::vector<PropertyRecord>> v5 = recentStream(5, {{1, 10}, {1, 0}});
  ASSERT_TRUE(v5.ok()) << v5.error();
  EXPECT_EQ(valuesOf(v5.value()), (std::vector<std::string>{d.entries[10], d.entries[0]}));
}

// ---- version 7: the type's previous record predicts fields, values and groups ----

TEST(PropertyColumns, InterleavedTypesCostLessInVersionSevenAndRoundTripExactly) {
  expectRoundTripAndFewerBytesThanTheVersionBefore(typedRecords(), 7);
  expectRoundTrip(recentValueRecords(), 7, PropertyGrouping::kWholeList);
  EXPECT_EQ(kPropertyStreamVersion, 7);
}

TEST(PropertyColumns, VersionSevenTypeReferencesWithoutATypeRecordFailCleanly) {
  const PropertyDictionary& d = builtinPropertyDictionary();
  // Entry 5, then code 13 (the type's previous value: entry 5 again, the records have no
  // typeName and share one type), then rank 0 (code 14), then a copy of the previous groups.
  Result<std::vector<PropertyRecord>> ok = recentStream(7, {{1, 10}, {13}, {14}, {}}, {2, 2, 2, 0});
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ(valuesOf(ok.value()), (std::vector<std::string>{d.entries[5], d.entries[5], d.entries[5], d.entries[5]}));
  // In version 6, code 13 is a back-reference (rank 0) and 14 rank 1.
  Result<std::vector<PropertyRecord>> v6 = recentStream(6, {{1, 10}, {1, 0}, {14}});
  ASSERT_TRUE(v6.ok()) << v6.error();
  EXPECT_EQ(valuesOf(v6.value()).back(), d.entries[5]);
  for (const auto& [values, group_codes] : std::vector<std::pair<std::vector<std::vector<uint64_t>>, std::vector<uint64_t>>>{
           {{{13}}, {}},                   // no record of the type yet
           {{{}}, {0}},                    // the groups of a type without a previous record
           {{{1, 10}, {15}}, {}},          // rank 1 with one string seen
           {{{1, 10}, {1, 0}}, {2, 1 + (uint64_t(1) << 40)}},  // a huge group count
       }) {
    Result<std::vector<PropertyRecord>> back = recentStream(7, values, group_codes);
    ASSERT_FALSE(back.ok());
    EXPECT_EQ(back.error().find('\n'), std::string::npos);
    EXPECT_EQ(back.error().rfind("property stream: ", 0), 0u) << back.error();
  }
}
