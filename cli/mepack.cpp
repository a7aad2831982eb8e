// mepack command-line tool: subcommands convert, optimize, inspect, generate, decode.
#include <cstdio>
#include <cstring>

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0) {
    std::printf("Usage: mepack <convert|optimize|inspect|generate> [options]\n");
    return argc < 2 ? 2 : 0;
  }
  std::fprintf(stderr, "mepack: unknown command '%s' (see mepack --help)\n", argv[1]);
  return 2;
}
