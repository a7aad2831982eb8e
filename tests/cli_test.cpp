// The mepack command line: exit codes, help text, reports and output atomicity.
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/model_io.h"
#include "test_support.h"

using namespace mepack;

namespace {

using CliRun = test::CommandOutput;
using test::runCli;

using test::readText;

// A small valid input: two triangles in two groups.
std::string writeObj(const test::TempDir& dir) {
  std::string path = dir.file("in.obj");
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\no A\nf 1 2 3\no B\nf 1 2 4\n";
  return path;
}

std::string q(const std::string& s) { return test::shellQuote(s); }

}  // namespace

TEST(Cli, ExitCodesSeparateSuccessBadInputAndUsage) {
  test::TempDir dir;
  std::string in = writeObj(dir);
  EXPECT_EQ(runCli("").exit_code, 2);
  EXPECT_EQ(runCli("--help").exit_code, 0);
  EXPECT_EQ(runCli("frobnicate").exit_code, 2);
  EXPECT_EQ(runCli("convert --no-such-flag").exit_code, 2);
  EXPECT_EQ(runCli("convert -o " + q(dir.file("x.glb"))).exit_code, 2);  // no -i
  EXPECT_EQ(runCli("convert -i " + q(in)).exit_code, 2);                  // no -o
  EXPECT_EQ(runCli("optimize -i " + q(in) + " -o " + q(dir.file("x.glb")) + " --threads many").exit_code, 2);
  EXPECT_EQ(runCli("convert -i " + q(dir.file("absent.glb")) + " -o " + q(dir.file("x.glb"))).exit_code, 1);
  EXPECT_EQ(runCli("convert -i " + q(in) + " -o " + q(dir.file("x.png"))).exit_code, 1);
  EXPECT_EQ(runCli("convert -i " + q(in) + " -o " + q(dir.file("x.glb"))).exit_code, 0);
}

TEST(Cli, VersionPrintsOneLineWithTheProjectVersion) {
  CliRun run = runCli("--version", /*with_stderr=*/false);
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_TRUE(std::regex_match(run.output, std::regex("mepack [0-9]+\\.[0-9]+\\.[0-9]+\n"))) << run.output;
}

TEST(Cli, ErrorsAreOneLineNamingTheFile) {
  test::TempDir dir;
  std::string absent = dir.file("absent.glb");
  CliRun run = runCli("inspect -i " + q(absent));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.output, "mepack: " + absent + ": cannot open (No such file or directory)\n");
  run = runCli("convert --bogus");
  EXPECT_EQ(run.output, "mepack convert: unknown option '--bogus' (see mepack convert --help)\n");
}

TEST(Cli, EverySubcommandHasHelpWithDefaults) {
  CliRun top = runCli("--help");
  for (const char* command : {"convert", "optimize", "inspect"}) {
    SCOPED_TRACE(command);
    EXPECT_NE(top.output.find(command), std::string::npos);
    CliRun run = runCli(std::string(command) + " --help");
    EXPECT_EQ(run.exit_code, 0);
    EXPECT_EQ(run.output.rfind(std::string("Usage: mepack ") + command, 0), 0u) << run.output;
    EXPECT_NE(run.output.find("Input/output:"), std::string::npos);
    // Every option states its default (or that it is required); long option names put their
    // help on the next, indented line.
    std::vector<std::string> entries;
    std::stringstream lines(run.output);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("  -", 0) == 0) entries.push_back(line);
      else if (!entries.empty() && line.rfind(std::string(26, ' '), 0) == 0) entries.back() += line;
    }
    EXPECT_GE(entries.size(), 3u);
    for (const std::string& entry : entries) {
      if (entry.find("--help") != std::string::npos) continue;
      EXPECT_TRUE(entry.find("(default: ") != std::string::npos || entry.find("(required)") != std::string::npos) << entry;
    }
  }
}

TEST(Cli, ConvertWritesValidGltfAndInspectCountsIt) {
  test::TempDir dir;
  std::string out = dir.file("out.glb");
  ASSERT_EQ(runCli("convert -i " + q(writeObj(dir)) + " -o " + q(out)).exit_code, 0);
  std::string report;
  EXPECT_EQ(test::validateGltf(out, &report), 0) << report;
  CliRun run = runCli("inspect -i " + q(out) + " --json", false);
  ASSERT_EQ(run.exit_code, 0);
  nlohmann::json j = nlohmann::json::parse(run.output);
  EXPECT_EQ(j["components"], 2);
  EXPECT_EQ(j["triangles"], 2);
  EXPECT_EQ(j["vertices"], 6);
  EXPECT_EQ(j["bytes"]["positions"], 72);
  EXPECT_EQ(j["file_bytes"], std::filesystem::file_size(out));
}

TEST(Cli, OptimizeWritesAJsonReportWithInputAndOutputCounts) {
  test::TempDir dir;
  std::string out = dir.file("out.glb");
  std::string report_path = dir.file("report.json");
  ASSERT_EQ(runCli("optimize -i " + q(writeObj(dir)) + " -o " + q(out) + " -r " + q(report_path)).exit_code, 0);
  nlohmann::json r = nlohmann::json::parse(readText(report_path));
  EXPECT_EQ(r["input"]["components"], 2);
  EXPECT_EQ(r["input"]["triangles"], 2);
  EXPECT_EQ(r["output"]["file_bytes"], std::filesystem::file_size(out));
  EXPECT_GT(r["input"]["file_bytes"].get<size_t>(), 0u);
  EXPECT_TRUE(r["stages"].is_array());
}

TEST(Cli, FailedConversionLeavesAnExistingOutputUntouched) {
  test::TempDir dir;
  std::string out = dir.file("out.glb");
  std::ofstream(out) << "previous contents";
  std::string bad = dir.file("bad.obj");
  std::ofstream(bad) << "v 0 0 0\nf 1 2 3\n";
  CliRun run = runCli("convert -i " + q(bad) + " -o " + q(out));
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_EQ(readText(out), "previous contents");
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) files += entry.is_regular_file();
  EXPECT_EQ(files, 2u);
}

TEST(Cli, GltfOutputWritesItsBinBeside) {
  test::TempDir dir;
  std::string out = dir.file("model.gltf");
  ASSERT_EQ(runCli("convert -i " + q(writeObj(dir)) + " -o " + q(out)).exit_code, 0);
  EXPECT_TRUE(std::filesystem::exists(dir.file("model.bin")));
  std::string report;
  EXPECT_EQ(test::validateGltf(out, &report), 0) << report;
}
