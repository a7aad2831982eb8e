// The one translation unit that compiles tinygltf's implementation. It is slow to build, so it
// lives alone: editing the reader does not recompile it. CMake defines TINYGLTF_NO_STB_IMAGE,
// TINYGLTF_NO_STB_IMAGE_WRITE (textures are not our concern) and TINYGLTF_NO_INCLUDE_JSON
// (we bring our own nlohmann/json, the one every other file uses).
#include <nlohmann/json.hpp>

#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
