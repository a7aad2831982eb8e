// Command-line parsing for mepack subcommands: gltfpack-style flags (-i in -o out -v -r report.json),
// help text grouped by stage with every default stated, one-line usage errors.
//
//   ArgParser args("convert", "Reads any supported model and writes glTF/GLB, unchanged.");
//   CommonArgs common;
//   addCommonArgs(args, common);          // -i, -o, -v, -r, -h
//   args.group("Output");
//   args.flag("--pretty", &pretty, "indent the JSON of a .gltf");
//   if (int code = args.parseOrExit(argc, argv); code >= 0) return code;  // help or usage error
#pragma once

#include <string>
#include <vector>

namespace mepack::cli {

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 1;  // unreadable/invalid input, failed write
constexpr int kExitUsage = 2;     // unknown flag, missing argument, bad value

class ArgParser {
 public:
  ArgParser(std::string command, std::string summary, std::string usage = "");

  // Starts a help group ("Input/output", "Instancing", ...); options added next belong to it.
  void group(const std::string& title);

  // Options. `names` is "-i" or "-i,--input" (first name used in help). The default shown in
  // help is the target's value at the time of the call, unless `default_text` is given.
  void flag(const std::string& names, bool* target, const std::string& help);
  void option(const std::string& names, std::string* target, const std::string& metavar, const std::string& help,
              const std::string& default_text = "");
  void option(const std::string& names, int* target, const std::string& metavar, const std::string& help, int min,
              int max);
  void option(const std::string& names, double* target, const std::string& metavar, const std::string& help,
              double min, double max);
  // Free arguments (e.g. a preset name); without this, any free argument is a usage error.
  void positional(std::vector<std::string>* target, const std::string& metavar, size_t max_count);

  // Parses argv[first..argc). Returns true on success; on failure error() says why (one line).
  // helpRequested() is true after -h/--help.
  bool parse(int argc, char** argv, int first = 2);
  const std::string& error() const { return error_; }
  bool helpRequested() const { return help_requested_; }

  // parse() plus the usual handling: prints help to stdout (returns kExitOk) or
  // "mepack <command>: <error>" to stderr (returns kExitUsage); returns -1 to carry on.
  int parseOrExit(int argc, char** argv, int first = 2);

  std::string help() const;
  const std::string& command() const { return command_; }

 private:
  enum class Kind { Flag, String, Int, Double };
  struct Option {
    std::vector<std::string> names;
    Kind kind;
    void* target;
    std::string metavar, help, default_text, group;
    double min = 0, max = 0;
  };
  std::string command_, summary_, usage_, current_group_;
  std::vector<Option> options_;
  std::vector<std::string>* positional_ = nullptr;
  std::string positional_metavar_;
  size_t positional_max_ = 0;
  std::string error_;
  bool help_requested_ = false;
};

// Flags every subcommand shares, with gltfpack's words.
struct CommonArgs {
  std::string input;   // -i
  std::string output;  // -o
  std::string report;  // -r: JSON report path
  bool verbose = false;  // -v
};
// Adds -i, -o, -r (when with_report) and -v in an "Input/output" group.
void addCommonArgs(ArgParser& args, CommonArgs& common, bool with_output = true, bool with_report = true);

// Prints "mepack: <message>" to stderr (message usually starts with the file name).
void printError(const std::string& message);

}  // namespace mepack::cli
