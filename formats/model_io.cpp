// Reading and writing by file extension, and atomic file output.
#include "formats/model_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "formats/gltf_reader.h"
#include "formats/gltf_writer.h"
#include "formats/ifc_reader.h"
#include "formats/ifc_writer.h"
#include "formats/obj_reader.h"
#include "pipeline/check_model.h"

namespace mepack {

std::string fileExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

namespace {

// Components whose transform no glTF file can carry (zero scale, beyond float range; see
// transformProblem) are dropped with one warning, whatever the reader: they draw nothing, and
// written out they would make the whole output invalid.
void dropUnusableComponents(Model& model) {
  size_t dropped = 0;
  std::string first;
  auto usable = [&](const Component& c) {
    std::string problem = transformProblem(c.transform);
    if (problem.empty()) return true;
    if (dropped++ == 0) first = c.name + ": " + problem;
    return false;
  };
  model.components.erase(std::remove_if(model.components.begin(), model.components.end(),
                                        [&](const Component& c) { return !usable(c); }),
                         model.components.end());
  if (dropped)
    model.warnings.push_back(std::to_string(dropped) + " components with unusable transforms dropped (first: " + first + ")");
}

}  // namespace

Result<Model> readModel(const std::string& path, const ReadOptions& options) {
  const std::string ext = fileExtension(path);
  Result<Model> result = Status::error("unknown input format '" + ext + "' (expected .gltf, .glb, .obj or .ifc)");
  if (ext == ".gltf" || ext == ".glb") {
    // Compressed glTF (MEPACK_*, KHR_draco_mesh_compression): decode to plain glTF in memory first.
    GltfDocument compressed;
    if (readIfCompressed(path, &compressed)) {
      Status decoded = decodeDocument(compressed);
      if (!decoded.ok()) return Status::error(path + ": " + decoded.message());
      std::vector<uint8_t> glb = serializeGlb(compressed);
      std::string dir = std::filesystem::path(path).parent_path().string();
      result = readGltfFromMemory(glb.data(), glb.size(), dir.empty() ? "." : dir, options);
    } else {
      result = readGltf(path, options);
    }
  } else if (ext == ".obj") {
    result = readObj(path, options);
  } else if (ext == ".ifc") {
    IfcReadOptions ifc_options;
    ifc_options.include_spaces = options.include_spaces;
    result = readIfc(path, ifc_options);  // its errors already name the file
    if (!result.ok()) return result;
  }
  if (!result.ok()) return Status::error(path + ": " + result.error());
  dropUnusableComponents(result.value());
  return result;
}

Status writeModel(const Model& model, const std::string& path, const WriteOptions& options) {
  // A model that fails its own checks would become an invalid file: a bug upstream, said plainly.
  std::string problem = checkModel(model);
  if (!problem.empty()) return Status::error(path + ": refusing to write an inconsistent model: " + problem);
  const std::string ext = fileExtension(path);
  Status status;
  if (ext == ".gltf" || ext == ".glb") {
    // Codec registration spot (issue 6): choose GltfWriteHooks from options here, e.g.
    // hooks.encode_primitive = quantizing / Draco / MEPACK encoders, hooks.encode_buffer_view = meshopt.
    GltfWriteHooks hooks;
    if (options.encode.codec != OutputCodec::None) return writeEncodedModel(model, path, options);
    status = writeGltf(model, path, options, hooks);
  } else if (ext == ".ifc") {
    return writeIfc(model, path);  // its errors already name the file
  } else {
    status = Status::error("unknown output format '" + ext + "' (expected .gltf, .glb or .ifc)");
  }
  if (!status.ok()) return Status::error(path + ": " + status.message());
  return status;
}

Status writeFileAtomically(const std::string& path, const void* data, size_t size) {
  return writeFileAtomically(path, std::vector<ByteSpan>{{data, size}});
}

Status writeFileAtomically(const std::string& path, const std::vector<ByteSpan>& parts) {
  namespace fs = std::filesystem;
  fs::path target(path);
  fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  // Missing folders are created (`-o out/model.glb` on a fresh checkout), as mkdir -p would.
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec) return Status::error("cannot create folder " + dir.string() + " (" + ec.message() + ")");
  }
  // Temporary name in the same folder so the rename is atomic (same filesystem).
  std::string pattern = (dir / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  int fd = ::mkstemp(pattern.data());
  if (fd < 0) return Status::error(std::string("cannot create output file (") + std::strerror(errno) + ")");
  auto fail = [&](const char* what) {
    std::string message = std::string(what) + " (" + std::strerror(errno) + ")";
    ::close(fd);
    ::unlink(pattern.c_str());
    return Status::error(message);
  };
  for (const ByteSpan& part : parts) {
    const uint8_t* p = static_cast<const uint8_t*>(part.data);
    size_t left = part.size;
    while (left > 0) {
      ssize_t n = ::write(fd, p, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return fail("cannot write output file");
      p += n;
      left -= size_t(n);
    }
  }
  // mkstemp makes 0600 files; outputs are ordinary files (0644 less the umask).
  mode_t mask = ::umask(0);
  ::umask(mask);
  if (::fchmod(fd, 0666 & ~mask) != 0) return fail("cannot set output file permissions");
  if (::close(fd) != 0) {
    std::string message = std::string("cannot write output file (") + std::strerror(errno) + ")";
    ::unlink(pattern.c_str());
    return Status::error(message);
  }
  if (::rename(pattern.c_str(), path.c_str()) != 0) {
    std::string message = std::string("cannot rename output file into place (") + std::strerror(errno) + ")";
    ::unlink(pattern.c_str());
    return Status::error(message);
  }
  return Status();
}

}  // namespace mepack
