// Shared helpers for tests: where the real models are, temporary folders, running tools.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

namespace mepack::test {

// Folder of the shared real models: $MEPACK_MODELS, else ../shared/models beside the checkout.
inline std::string modelsDir() {
  const char* env = std::getenv("MEPACK_MODELS");
  return env && *env ? std::string(env) : std::string(MEPACK_DEFAULT_MODELS_DIR);
}

// Path of a shared model, or "" when it is absent (the caller then GTEST_SKIP()s).
inline std::string sharedModel(const std::string& relative) {
  std::filesystem::path p = std::filesystem::path(modelsDir()) / relative;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

#define MEPACK_REQUIRE_SHARED_MODEL(var, relative)                                                     \
  const std::string var = ::mepack::test::sharedModel(relative);                                     \
  if (var.empty()) GTEST_SKIP() << "shared model " << relative << " not found under "               \
                                << ::mepack::test::modelsDir() << " (set MEPACK_MODELS to run this test)"

// A fresh temporary folder, removed when the object goes out of scope.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "mepack-test-XXXXXX").string();
    path_ = mkdtemp(pattern.data()) ? pattern : std::string();
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return (std::filesystem::path(path_) / name).string(); }

 private:
  std::string path_;
};

inline std::string sourceDir() { return MEPACK_SOURCE_DIR; }
inline std::string cliPath() { return MEPACK_CLI_PATH; }

// Runs a shell command; returns its exit status (0..255), or -1 when it could not run.
inline int runCommand(const std::string& command) {
  int status = std::system(command.c_str());
  if (status == -1) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Quotes a path for the shell.
inline std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// A whole file as bytes; `if_missing` when it cannot be opened.
inline std::string readText(const std::string& path, const std::string& if_missing = "") {
  std::ifstream in(path, std::ios::binary);
  if (!in) return if_missing;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// What a shell command printed on stdout (and stderr when the command redirects it) and its exit
// status (0..255, or -1 when it could not run or did not exit normally).
struct CommandOutput {
  int exit_code = -1;
  std::string output;
};

inline CommandOutput runCapturing(const std::string& command) {
  CommandOutput run;
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return run;
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0;) run.output.append(buffer, n);
  int status = pclose(pipe);
  run.exit_code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

// Runs the mepack command line with `args` (already shell-quoted where needed).
inline CommandOutput runCli(const std::string& args, bool with_stderr = true) {
  return runCapturing(shellQuote(cliPath()) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null"));
}

// Runs the Khronos glTF-Validator (tests/validate_gltf.mjs, npm gltf-validator) on a .gltf/.glb.
// Returns its numErrors, or -1 when node or the validator is missing or the file could not be
// validated (tests treat -1 as a failure: setup.sh installs both). *report gets the JSON report
// (or the error output).
inline int validateGltf(const std::string& path, std::string* report = nullptr) {
  CommandOutput run = runCapturing("node " + shellQuote(sourceDir() + "/tests/validate_gltf.mjs") + " " + shellQuote(path) + " 2>&1");
  if (report) *report = run.output;
  if (run.exit_code < 0 || run.exit_code > 1) return -1;
  nlohmann::json j = nlohmann::json::parse(run.output, nullptr, false);
  if (!j.is_object() || !j.contains("numErrors") || !j["numErrors"].is_number_integer()) return -1;
  return j["numErrors"].get<int>();
}

}  // namespace mepack::test
