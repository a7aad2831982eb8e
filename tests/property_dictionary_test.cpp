#include "formats/property_dictionary.h"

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
  EXPECT_EQ(d.id, "mepack-properties-v1");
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
