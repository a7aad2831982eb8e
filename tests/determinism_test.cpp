// Determinism (issue 9): the same input and options give byte-identical output whatever the
// thread count, on the generated check-in island and on real models.
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "tests/test_support.h"

using namespace mepack;

namespace {

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Optimizes `input` with the default pipeline on `threads` threads; returns the output bytes.
std::string optimizeWithThreads(const test::TempDir& dir, const std::string& input, int threads) {
  std::string output = dir.file("out-" + std::to_string(threads) + ".glb");
  std::string command = "'" + test::cliPath() + "' optimize -i '" + input + "' -o '" + output + "' --threads " +
                        std::to_string(threads) + " 2>/dev/null";
  EXPECT_EQ(test::runCommand(command), 0) << command;
  return readBytes(output);
}

void expectSameBytesForOneAndTwoThreads(const std::string& input) {
  test::TempDir dir;
  std::string one = optimizeWithThreads(dir, input, 1);
  std::string two = optimizeWithThreads(dir, input, 2);
  ASSERT_FALSE(one.empty()) << input;
  EXPECT_EQ(one.size(), two.size()) << input;
  EXPECT_TRUE(one == two) << input << ": output differs between 1 and 2 threads";
}

}  // namespace

TEST(Determinism, CheckinPresetOptimizesToTheSameBytesOnOneAndTwoThreads) {
  test::TempDir dir;
  std::string input = dir.file("checkin.glb");
  ASSERT_EQ(test::runCommand("'" + test::cliPath() + "' generate checkin -o '" + input + "' 2>/dev/null"), 0);
  expectSameBytesForOneAndTwoThreads(input);
}

TEST(Determinism, RealGltfModelOptimizesToTheSameBytesOnOneAndTwoThreads) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "gltf-2cylinderengine/2CylinderEngine.gltf");
  expectSameBytesForOneAndTwoThreads(path);
}

TEST(Determinism, RealIfcModelsOptimizeToTheSameBytesOnOneAndTwoThreads) {
  MEPACK_REQUIRE_SHARED_MODEL(heat_pump, "eneff-bim/2.2_HeatPumpFloorHeating.ifc");
  expectSameBytesForOneAndTwoThreads(heat_pump);
  MEPACK_REQUIRE_SHARED_MODEL(hvac, "bim2sim/hvac_heating.ifc");
  expectSameBytesForOneAndTwoThreads(hvac);
}

TEST(Determinism, RepeatedRunsGiveTheSameBytes) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "eneff-bim/4.1_AHUheating_VDI6020.ifc");
  test::TempDir dir;
  std::string first = optimizeWithThreads(dir, path, 2);
  std::string second = optimizeWithThreads(dir, path, 2);
  ASSERT_FALSE(first.empty());
  EXPECT_TRUE(first == second) << "two runs with the same options differ";
}

// IFC++'s booleans order some objects by address: before the CLI turned address randomisation
// off for IFC input (cli/stable_addresses.h), every run of this file gave other bytes.
TEST(Determinism, RepeatedRunsOfAnIfcModelWithBooleanCutsGiveTheSameBytes) {
  MEPACK_REQUIRE_SHARED_MODEL(path, "bimserver-testfiles/AC11-Institute-Var-2-IFC.ifc");
  test::TempDir dir;
  std::string runs[2];
  for (int i = 0; i < 2; ++i) {
    const std::string output = dir.file("convert-" + std::to_string(i) + ".glb");
    const std::string command = "'" + test::cliPath() + "' convert -i '" + path + "' -o '" + output + "' 2>/dev/null";
    ASSERT_EQ(test::runCommand(command), 0) << command;
    runs[i] = readBytes(output);
  }
  ASSERT_FALSE(runs[0].empty());
  EXPECT_TRUE(runs[0] == runs[1]) << "two conversions of the same IFC file differ";
}
