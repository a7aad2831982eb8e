// Batch mode of `mepack optimize` (issue 9): many inputs or a directory, -j jobs, one summary.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/model_io.h"
#include "test_support.h"

using namespace mepack;
namespace fs = std::filesystem;

namespace {

std::string q(const std::string& s) { return test::shellQuote(s); }

int mepackCli(const std::string& args) {
  return test::runCommand(q(test::cliPath()) + " " + args + " >/dev/null 2>&1");
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json readJson(const std::string& path) {
  return nlohmann::json::parse(readBytes(path), nullptr, false);
}

// Two tiny generated models (different seeds) in <dir>/in.
std::string makeInputs(const test::TempDir& dir) {
  std::string in = dir.file("in");
  fs::create_directories(in);
  EXPECT_EQ(mepackCli("generate tiny --seed 1 -o " + q(in + "/one.glb")), 0);
  EXPECT_EQ(mepackCli("generate tiny --seed 2 -o " + q(in + "/two.glb")), 0);
  return in;
}

TEST(BatchOptimize, DirectoryGivesOneOutputPerFileEqualToTheSingleFileCommand) {
  test::TempDir dir;
  std::string in = makeInputs(dir);
  std::string out = dir.file("out");
  ASSERT_EQ(mepackCli("optimize -i " + q(in) + " -o " + q(out) + " -j 2"), 0);
  for (const char* name : {"one", "two"}) {
    std::string batch_output = out + "/" + name + ".glb";
    ASSERT_TRUE(fs::exists(batch_output)) << batch_output;
    EXPECT_TRUE(fs::exists(out + "/" + name + ".report.json"));
    std::string single = dir.file(std::string(name) + ".single.glb");
    ASSERT_EQ(mepackCli("optimize -i " + q(in + "/" + name + ".glb") + " -o " + q(single)), 0);
    EXPECT_EQ(readBytes(batch_output), readBytes(single)) << name;
    EXPECT_TRUE(readModel(batch_output).ok());
  }
  nlohmann::json summary = readJson(out + "/summary.json");
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary["files"], 2);
  EXPECT_EQ(summary["succeeded"], 2);
  EXPECT_EQ(summary["failed"], 0);
  ASSERT_EQ(summary["results"].size(), 2u);
  EXPECT_EQ(summary["results"][0]["input"], in + "/one.glb");  // sorted by name
  EXPECT_GT(summary["results"][0]["output_bytes"].get<size_t>(), 0u);
  EXPECT_LT(summary["results"][0]["output_bytes"].get<size_t>(), summary["results"][0]["input_bytes"].get<size_t>());
}

TEST(BatchOptimize, OneAndTwoJobsWriteTheSameBytes) {
  test::TempDir dir;
  std::string in = makeInputs(dir);
  ASSERT_EQ(mepackCli("optimize -i " + q(in) + " -o " + q(dir.file("j1")) + " -j 1"), 0);
  ASSERT_EQ(mepackCli("optimize -i " + q(in) + " -o " + q(dir.file("j2")) + " -j 2 --threads 2"), 0);
  for (const char* name : {"one.glb", "two.glb"})
    EXPECT_EQ(readBytes(dir.file("j1") + "/" + name), readBytes(dir.file("j2") + "/" + name)) << name;
}

TEST(BatchOptimize, ListedInputsAndSummaryPathAreHonoured) {
  test::TempDir dir;
  std::string in = makeInputs(dir);
  std::string summary_path = dir.file("summary-of-line.json");
  ASSERT_EQ(mepackCli("optimize -i " + q(in + "/two.glb") + " " + q(in + "/one.glb") + " -o " + q(dir.file("out")) +
                      " -r " + q(summary_path)),
            0);
  nlohmann::json summary = readJson(summary_path);
  ASSERT_TRUE(summary.is_object());
  ASSERT_EQ(summary["results"].size(), 2u);
  EXPECT_EQ(summary["results"][0]["input"], in + "/two.glb");  // listed order is kept
  EXPECT_TRUE(fs::exists(dir.file("out") + "/one.glb"));
}

TEST(BatchOptimize, ABadFileFailsAloneAndIsNamedInTheSummary) {
  test::TempDir dir;
  std::string in = makeInputs(dir);
  std::ofstream(in + "/broken.glb") << "this is not a glTF file";
  std::string out = dir.file("out");
  EXPECT_EQ(mepackCli("optimize -i " + q(in) + " -o " + q(out) + " -j 2"), 1);
  nlohmann::json summary = readJson(out + "/summary.json");
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary["files"], 3);
  EXPECT_EQ(summary["failed"], 1);
  const nlohmann::json& broken = summary["results"][0];  // "broken" sorts first
  EXPECT_EQ(broken["input"], in + "/broken.glb");
  EXPECT_FALSE(broken["ok"].get<bool>());
  EXPECT_FALSE(broken["error"].get<std::string>().empty());
  EXPECT_FALSE(fs::exists(out + "/broken.glb"));
  EXPECT_TRUE(fs::exists(out + "/one.glb"));
  EXPECT_TRUE(fs::exists(out + "/two.glb"));
}

TEST(BatchOptimize, InputsThatWouldOverwriteEachOtherOrThemselvesAreRefused) {
  test::TempDir dir;
  std::string in = makeInputs(dir);
  fs::create_directories(dir.file("other"));
  fs::copy_file(in + "/one.glb", dir.file("other") + "/one.glb");
  // Same stem from two folders: both would write out/one.glb.
  EXPECT_EQ(mepackCli("optimize -i " + q(in + "/one.glb") + " " + q(dir.file("other") + "/one.glb") + " -o " +
                      q(dir.file("out"))),
            2);
  // Output folder = input folder: every output would replace its input.
  std::string before = readBytes(in + "/one.glb");
  EXPECT_EQ(mepackCli("optimize -i " + q(in) + " -o " + q(in)), 2);
  EXPECT_EQ(readBytes(in + "/one.glb"), before);
  // Several inputs and -o naming an existing file.
  std::ofstream(dir.file("a-file")) << "x";
  EXPECT_EQ(mepackCli("optimize -i " + q(in) + " -o " + q(dir.file("a-file"))), 2);
}

TEST(BatchOptimize, EmptyDirectoryIsAnError) {
  test::TempDir dir;
  fs::create_directories(dir.file("empty"));
  EXPECT_EQ(mepackCli("optimize -i " + q(dir.file("empty")) + " -o " + q(dir.file("out"))), 1);
}

}  // namespace
