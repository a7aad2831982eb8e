// A libFuzzer-compatible driver for compilers without -fsanitize=fuzzer (g++): runs every file
// given (or every file in a given folder) through LLVMFuzzerTestOneInput, then, with
// -seconds=N, keeps mutating those inputs at random (bit flips, byte sets, truncations,
// duplications) for N seconds. A crash aborts with the input saved as crash-<n>.bin.
//   build-fuzz/fuzz_gltf_decode_standalone -seconds=600 tests/fuzz/corpus/gltf_decode
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

static std::vector<uint8_t> current;

static void saveCurrent(int) {
  std::ofstream("crash-standalone.bin", std::ios::binary).write(reinterpret_cast<const char*>(current.data()),
                                                                 std::streamsize(current.size()));
  std::fprintf(stderr, "standalone_driver: crash; input saved as crash-standalone.bin\n");
  std::_Exit(1);
}

int main(int argc, char** argv) {
  double seconds = 0;
  std::vector<std::vector<uint8_t>> inputs;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("-seconds=", 0) == 0 || a.rfind("-max_total_time=", 0) == 0) {
      seconds = std::atof(a.substr(a.find('=') + 1).c_str());
      continue;
    }
    std::vector<std::filesystem::path> files;
    if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::directory_iterator(a)) files.push_back(e.path());
    } else {
      files.push_back(a);
    }
    for (const auto& f : files) {
      std::ifstream in(f, std::ios::binary);
      inputs.emplace_back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
  }
  std::signal(SIGSEGV, saveCurrent);
  std::signal(SIGABRT, saveCurrent);
  std::signal(SIGILL, saveCurrent);
  std::signal(SIGFPE, saveCurrent);
  if (inputs.empty()) inputs.push_back({});
  for (const auto& in : inputs) {
    current = in;
    LLVMFuzzerTestOneInput(current.data(), current.size());
  }
  std::mt19937_64 rng(12345);
  size_t runs = 0;
  auto start = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < seconds) {
    current = inputs[rng() % inputs.size()];
    int edits = 1 + int(rng() % 8);
    for (int e = 0; e < edits; ++e) {
      switch (rng() % 5) {
        case 0: if (!current.empty()) current[rng() % current.size()] ^= uint8_t(1u << (rng() % 8)); break;
        case 1: if (!current.empty()) current[rng() % current.size()] = uint8_t(rng()); break;
        case 2: if (!current.empty()) current.resize(rng() % current.size()); break;
        case 3: if (!current.empty()) { size_t at = rng() % current.size(); current.insert(current.begin() + long(at), current.begin(), current.begin() + long(std::min(current.size() - at, size_t(rng() % 64)))); } break;
        case 4: if (current.size() >= 4) { size_t at = rng() % (current.size() - 3); uint32_t v = (rng() % 2) ? 0xFFFFFFFFu : uint32_t(rng() % 1024); std::memcpy(&current[at], &v, 4); } break;
      }
    }
    LLVMFuzzerTestOneInput(current.data(), current.size());
    ++runs;
  }
  std::printf("standalone_driver: %zu inputs, %zu mutated runs in %.0f s, no crash\n", inputs.size(), runs, seconds);
  return 0;
}
