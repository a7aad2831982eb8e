#include "compare/io_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

#include <zlib.h>

namespace mepack::compare {

Result<std::vector<uint8_t>> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return bytes;
}

Status writeFile(const std::string& path, const void* data, size_t size) {
  std::string tmp = path + ".tmp" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Status::error(path + ": cannot write");
    out.write(static_cast<const char*>(data), std::streamsize(size));
    if (!out) return Status::error(path + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Status::error(path + ": rename failed: " + ec.message());
  return {};
}

size_t fileSize(const std::string& path) {
  std::error_code ec;
  auto size = std::filesystem::file_size(path, ec);
  return ec ? 0 : size_t(size);
}

std::vector<uint8_t> gzipBytes(const std::vector<uint8_t>& data, int level) {
  z_stream zs{};
  // windowBits 15 + 16: gzip header and trailer, as `gzip -9` writes.
  deflateInit2(&zs, level, Z_DEFLATED, 15 + 16, 9, Z_DEFAULT_STRATEGY);
  std::vector<uint8_t> out(deflateBound(&zs, uLong(data.size())) + 32);
  zs.next_in = const_cast<Bytef*>(data.data());
  zs.avail_in = uInt(data.size());
  zs.next_out = out.data();
  zs.avail_out = uInt(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

Result<std::vector<uint8_t>> gunzipBytes(const std::vector<uint8_t>& data, size_t max_output) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 16) != Z_OK) return Status::error("inflateInit failed");
  std::vector<uint8_t> out;
  zs.next_in = const_cast<Bytef*>(data.data());
  zs.avail_in = uInt(data.size());
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (out.size() >= max_output) { inflateEnd(&zs); return Status::error("gzip output too large"); }
    size_t old = out.size();
    out.resize(std::min(max_output, std::max<size_t>(old * 2, 1 << 16)));
    zs.next_out = out.data() + old;
    zs.avail_out = uInt(out.size() - old);
    rc = inflate(&zs, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END) { inflateEnd(&zs); return Status::error("corrupt gzip stream"); }
    out.resize(zs.total_out);
  }
  inflateEnd(&zs);
  return out;
}

double bestMilliseconds(int runs, const std::function<void()>& f) {
  double best = 1e300;
  for (int i = 0; i < runs; ++i) {
    const double start = nowSeconds();
    f();
    best = std::min(best, (nowSeconds() - start) * 1000.0);
  }
  return best;
}

double median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

CommandResult runCommand(const std::vector<std::string>& argv, double timeout_seconds, const std::string& working_dir) {
  CommandResult result;
  std::string cmd;
  if (!working_dir.empty()) cmd += "cd " + shellQuote(working_dir) + " && ";
  // `timeout` kills the peer tool when it runs away; its exit code 124 marks the timeout.
  cmd += "timeout -k 5 " + std::to_string(int(std::ceil(timeout_seconds)));
  for (const std::string& a : argv) cmd += " " + shellQuote(a);
  cmd += " 2>&1";
  double start = nowSeconds();
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return result;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) {
    result.output.append(buf, n);
    if (result.output.size() > 16384) result.output.erase(0, result.output.size() - 8192);
  }
  int status = pclose(pipe);
  result.seconds = nowSeconds() - start;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace mepack::compare
