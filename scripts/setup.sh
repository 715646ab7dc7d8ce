#!/usr/bin/env bash
# One command for a new machine: install the dependencies, build, then
#   setup.sh demo [demo options]   run `machtex demo` on the built-in scene (writes demo-out/)
#   setup.sh test                  run every test (CTest), then the sanitizer stage
#                                  (scripts/sanitize.sh: the reader suites under ASan + UBSan)
#                                  and the fuzz stage (scripts/fuzz.sh: every fuzz target for
#                                  FUZZ_SECONDS, default 30); CI runs exactly this.
#                                  SANITIZE=0 or FUZZ_SECONDS=0 leave a stage out; the test
#                                  build treats warnings as errors (WERROR=OFF to only warn)
#   setup.sh build                 only build
# Environment: BUILD_DIR (default build), BUILD_TYPE (default Release), JOBS, CMAKE_ARGS (extra
# CMake arguments for every build), and those of scripts/sanitize.sh and scripts/fuzz.sh.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
what=${1:-build}
shift || true
bash scripts/install-deps.sh
build=${BUILD_DIR:-build}
# The test build (CI's) treats warnings as errors (GCC, -Wall -Wextra); a user's build only warns.
werror=OFF
[ "$what" != test ] || werror=${WERROR:-ON}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" -DMACHTEX_REQUIRE_PYTHON=ON \
  -DMACHTEX_WERROR="$werror" ${CMAKE_ARGS:-}
cmake --build "$build" ${JOBS:+-j "$JOBS"}
case "$what" in
  demo) "$build/bake/machtex" demo "$@" ;;
  test)
    ctest --test-dir "$build" --output-on-failure -j "${JOBS:-2}" "$@"
    [ "${SANITIZE:-1}" = 0 ] || bash scripts/sanitize.sh
    [ "${FUZZ_SECONDS:-30}" = 0 ] || bash scripts/fuzz.sh
    ;;
  build) ;;
  *) echo "setup.sh: unknown action '$what' (demo, test or build)" >&2; exit 2 ;;
esac
