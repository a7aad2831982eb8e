#!/usr/bin/env bash
# Sanitizer run (issue 9, docs/hardening.md): builds the library, the mepack CLI and the GoogleTest
# suite with AddressSanitizer + UndefinedBehaviorSanitizer (-O1, frame pointers, every UB check
# fatal) in build-asan/, then runs the suite under halt_on_error=1. The CLI the tests spawn is the
# sanitized one, so the bad-input corpus and the determinism tests exercise every reader and stage
# under the sanitizers too. Benchmarks are not built. Exit status: 0 when everything passes.
#   tests/run_sanitizers.sh [build dir, default build-asan] [ctest args...]
# Without ctest args it runs the whole suite except the slow real-model and browser tests, which
# check rendering and cross-tool agreement rather than memory safety and would triple the run:
# the browser render test, the web-ifc cross-check, the compare harness (external contenders) and
# the IFC import of every shared model (single pass and chunked). The determinism tests on the real models, the bad-input
# corpus and the fuzz regressions do run. `tests/run_sanitizers.sh build-asan -E NONE` runs all.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-asan}
shift || true
start=$(date +%s)
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DMEPACK_SANITIZE=ON >/dev/null
cmake --build "$build" -j2 --target mepack_lib mepack mepack_tests
built=$(date +%s)
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:detect_stack_use_after_return=0:strict_string_checks=1:check_initialization_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
if [ $# -eq 0 ]; then
  set -- -E '^(BrowserRender\.|ifc_webifc_crosscheck$|CompareHarness\.|IfcReaderSharedModels\.|IfcWriterSharedModels\.|IfcChunkerSharedModels\.)'
fi
ctest --test-dir "$build" --output-on-failure -j2 "$@"
end=$(date +%s)
echo "run_sanitizers: build $((built - start)) s, tests $((end - built)) s, total $((end - start)) s"
