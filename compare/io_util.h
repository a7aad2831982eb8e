// Small I/O helpers for the comparison harness: whole files, in-process gzip (zlib, level 9),
// wall-clock timing and running the peer tools as subprocesses with a time limit.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "formats/result.h"

namespace mepack::compare {

Result<std::vector<uint8_t>> readFile(const std::string& path);
// Writes to a temporary name beside `path`, then renames.
Status writeFile(const std::string& path, const void* data, size_t size);
size_t fileSize(const std::string& path);  // 0 when absent

// gzip stream (RFC 1952) at zlib level 9: what a web server sends with Content-Encoding: gzip.
std::vector<uint8_t> gzipBytes(const std::vector<uint8_t>& data, int level = 9);
// Inverse of gzipBytes; fails on corrupt input or output beyond max_output bytes.
Result<std::vector<uint8_t>> gunzipBytes(const std::vector<uint8_t>& data, size_t max_output = size_t(4) << 30);

// Seconds since an arbitrary epoch (steady clock).
inline double nowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> values);  // NaN when empty

// Smallest wall time of `runs` calls of f, in milliseconds: the least disturbed run on a shared
// machine (benchmarks report it as "best of N").
double bestMilliseconds(int runs, const std::function<void()>& f);

struct CommandResult {
  int exit_code = -1;     // -1 when it could not run or was killed; 124 when timed out
  double seconds = 0;     // wall time
  std::string output;     // stdout and stderr, last few KB
};
// Runs `argv` (no shell; arguments are quoted) with `timeout_seconds`, from `working_dir`
// when not empty.
CommandResult runCommand(const std::vector<std::string>& argv, double timeout_seconds,
                         const std::string& working_dir = "");
std::string shellQuote(const std::string& s);

}  // namespace mepack::compare
