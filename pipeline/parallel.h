// A minimal deterministic parallel-for: work items are independent and write only to their own
// slots, so the result is the same for any thread count.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <vector>
// The WebAssembly decoder (formats/wasm) is built without threads (wasi libc++ has no <thread>):
// there every loop runs on the calling thread, which gives the same result by the rule above.
#if !defined(__wasi__)
#include <thread>
#define MEPACK_HAVE_THREADS 1
#endif

namespace mepack {

// Number of worker threads to use: `requested` when > 0, else the hardware concurrency.
inline unsigned resolveThreadCount(int requested) {
  if (requested > 0) return unsigned(requested);
#if !defined(MEPACK_HAVE_THREADS)
  return 1u;
#else
  unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1u : hw;
#endif
}

// Calls body(i) for every i in [0, count), on up to `threads` threads. Items are handed out
// dynamically (good load balance), so body must not depend on the order of calls.
template <class Body>
void parallelFor(size_t count, unsigned threads, Body&& body) {
  threads = std::max(1u, std::min<unsigned>(threads, unsigned(std::min<size_t>(count, 1u << 16))));
#if !defined(MEPACK_HAVE_THREADS)
  threads = 1;
#endif
  if (threads <= 1 || count <= 1) {
    for (size_t i = 0; i < count; ++i) body(i);
    return;
  }
#if defined(MEPACK_HAVE_THREADS)
  std::atomic<size_t> next{0};
  auto worker = [&]() {
    for (size_t i = next.fetch_add(1); i < count; i = next.fetch_add(1)) body(i);
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
#endif
}

}  // namespace mepack
