#!/usr/bin/env bash
# Builds the runtime, parser, atlas and bake test suites with AddressSanitizer + UBSan
# (MACHTEX_SANITIZE=ON, GCC, its own build folder) and runs them: the suites labelled runtime,
# runtime_io, cameras, geometry, atlas and bake, which hold the asset reader and writer, the camera
# formats, the mesh and cage readers, the atlas, the bake's passes and part files, and the replay of
# every fuzz corpus (tests/fuzz/README.md). The eval and cli suites run the same code through the
# tools and would add most of the time.
#   scripts/sanitize.sh [ctest arguments...]
# Environment: SANITIZE_BUILD_DIR (default build-asan), JOBS, CMAKE_ARGS (extra CMake arguments).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
build=${SANITIZE_BUILD_DIR:-build-asan}
started=$(date +%s)
# -O1 with line tables (-g1): AddressSanitizer's own advice, and on this machine less than half
# the compile time of -O2 -g (the OpenVDB sources dominate), with file:line in every report.
cmake -S . -B "$build" -G Ninja ${CMAKE_ARGS:-} -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DMACHTEX_SANITIZE=ON -DMACHTEX_FUZZ=OFF -DMACHTEX_BUILD_TESTS=ON -DMACHTEX_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" ${JOBS:+-j "$JOBS"} --target test_runtime test_runtime_io test_cameras test_geometry test_atlas test_bake \
  fuzz_targets
echo "sanitize.sh: built in $(( $(date +%s) - started )) s"
t0=$(date +%s)
# Left out: runtime_builds_with_glm_alone recompiles the runtime without any sanitizer, the
# embedding tests (runtime_embed_*) install and build the whole project, which this stage does
# not build, and the Remesh tests (OpenVDB level sets of whole meshes, no reader) take two minutes under ASan, as
# long as everything else together.
ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1} \
  ctest --test-dir "$build" --output-on-failure -j "${JOBS:-2}" \
    -L '^(runtime|runtime_io|cameras|geometry|atlas|bake)$' -E '^(runtime_builds_with_glm_alone|runtime_embed_.*|Remesh\..*)$' "$@"
echo "sanitize.sh: tests ran in $(( $(date +%s) - t0 )) s"
