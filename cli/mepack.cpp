// mepack command-line tool: one subcommand per job. Each subcommand parses its own flags
// (cli/cli_args.h) and returns an exit code: 0 ok, 1 bad input, 2 usage.
#include <cstdio>
#include <cstring>
#include <string>

#include "cli/cli_args.h"
#include "cli/stable_addresses.h"

namespace mepack::cli {
// Subcommands (each in cli/<name>_command.cpp). To add one: declare it here and add a row below.
int runConvert(int argc, char** argv);
int runOptimize(int argc, char** argv);
int runInspect(int argc, char** argv);
int runDecode(int argc, char** argv);
int runCompare(int argc, char** argv);
int runGenerate(int argc, char** argv);
}  // namespace mepack::cli

namespace {

struct Command {
  const char* name;
  int (*run)(int argc, char** argv);
  const char* summary;
};

const Command kCommands[] = {
    {"convert", mepack::cli::runConvert, "read any supported model, write glTF/GLB unchanged"},
    {"optimize", mepack::cli::runOptimize, "run the optimization pipeline and write glTF/GLB (+ JSON report)"},
    {"inspect", mepack::cli::runInspect, "print components, meshes, triangles and bytes by kind"},
    {"decode", mepack::cli::runDecode, "compressed glTF (MEPACK_*, Draco) -> plain glTF"},
    {"compare", mepack::cli::runCompare, "benchmark against Draco, meshopt, gltfpack, glTF-Transform (bytes, time, error)"},
    {"generate", mepack::cli::runGenerate, "write a synthetic MEP model: tiny, checkin or station preset"},
};

void printUsage(std::FILE* out) {
  std::fprintf(out, "Usage: mepack <command> [options]   (mepack <command> --help for its options)\n\n");
  std::fprintf(out, "mepack makes building-services (MEP) models small for storage, transmission and display.\n\n");
  std::fprintf(out, "Commands:\n");
  for (const Command& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(out, "\n  --version  print the version (mepack --version)\n");
  std::fprintf(out, "\nExit codes: 0 ok, 1 bad input or failed write, 2 usage error.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    printUsage(stderr);
    return mepack::cli::kExitUsage;
  }
  if (std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "help") == 0) {
    printUsage(stdout);
    return mepack::cli::kExitOk;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::printf("mepack %s\n", MEPACK_VERSION);
    return mepack::cli::kExitOk;
  }
  for (const Command& c : kCommands)
    if (std::strcmp(argv[1], c.name) == 0) {
      mepack::cli::reexecWithStableAddressesForIfc(argc, argv);
      try {
        return c.run(argc, argv);
      } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "mepack: out of memory\n");
        return mepack::cli::kExitBadInput;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "mepack: internal error: %s\n", e.what());
        return mepack::cli::kExitBadInput;
      }
    }
  std::fprintf(stderr, "mepack: unknown command '%s' (see mepack --help)\n", argv[1]);
  return mepack::cli::kExitUsage;
}
