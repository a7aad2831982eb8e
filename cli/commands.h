// Helpers shared by the subcommands (cli/*_command.cpp). Each subcommand is
// `int runX(int argc, char** argv)` (argv[1] is the subcommand's name) registered in cli/mepack.cpp.
#pragma once

#include <string>

#include "formats/model_io.h"
#include "pipeline/model.h"

namespace mepack::cli {

// Reads a model, printing "mepack: <file>: <what>" on failure and warnings with -v.
// Returns kExitOk or kExitBadInput.
int loadModel(const std::string& path, bool verbose, Model& model, const ReadOptions& options = {});

// Writes a model atomically; prints the error on failure. Returns kExitOk or kExitBadInput.
int saveModel(const Model& model, const std::string& path, const WriteOptions& options = {});

// Size of a file in bytes, 0 when it cannot be read; for .gltf also counts its external .bin files.
size_t fileBytes(const std::string& path);

// Checks that -i/-o were given; prints the usage error. Returns -1 when fine, else kExitUsage.
int requireArg(const std::string& command, const std::string& value, const char* flag);

}  // namespace mepack::cli
