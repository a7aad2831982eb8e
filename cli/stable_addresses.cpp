#include "cli/stable_addresses.h"

#include <sys/personality.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <cstring>
#include <string>

namespace mepack::cli {

namespace {

bool namesIfcFile(const char* argument) {
  const size_t length = std::strlen(argument);
  if (length < 4) return false;
  std::string suffix(argument + length - 4);
  for (char& c : suffix) c = char(std::tolower(static_cast<unsigned char>(c)));
  return suffix == ".ifc";
}

}  // namespace

void reexecWithStableAddressesForIfc(int argc, char** argv) {
  bool reads_ifc = false;
  for (int i = 1; i < argc && !reads_ifc; ++i) reads_ifc = namesIfcFile(argv[i]);
  if (!reads_ifc) return;
  const char* keep = std::getenv("MEPACK_KEEP_ASLR");
  if (keep && std::strcmp(keep, "1") == 0) return;
  // Once only: the marker stops a loop should the kernel accept the flag without applying it.
  if (std::getenv("MEPACK_STABLE_ADDRESSES")) return;
  const int current = personality(0xffffffff);
  if (current == -1 || (current & ADDR_NO_RANDOMIZE)) return;
  if (personality(static_cast<unsigned long>(current) | ADDR_NO_RANDOMIZE) == -1) return;
  setenv("MEPACK_STABLE_ADDRESSES", "1", 1);
  execv("/proc/self/exe", argv);
  // exec failed: restore the personality and carry on in this process.
  personality(static_cast<unsigned long>(current));
  unsetenv("MEPACK_STABLE_ADDRESSES");
}

}  // namespace mepack::cli
