#!/usr/bin/env bash
# One command for a new machine: install the dependencies, build, then
#   setup.sh demo [demo options]   run `machtex demo` on the built-in scene (writes demo-out/)
#   setup.sh test                  run every test (CTest)
#   setup.sh build                 only build
# Environment: BUILD_DIR (default build), BUILD_TYPE (default Release), JOBS.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
what=${1:-build}
shift || true
bash scripts/install-deps.sh
build=${BUILD_DIR:-build}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" -DMACHTEX_REQUIRE_PYTHON=ON ${CMAKE_ARGS:-}
cmake --build "$build" ${JOBS:+-j "$JOBS"}
case "$what" in
  demo) "$build/bake/machtex" demo "$@" ;;
  test) ctest --test-dir "$build" --output-on-failure -j "${JOBS:-2}" "$@" ;;
  build) ;;
  *) echo "setup.sh: unknown action '$what' (demo, test or build)" >&2; exit 2 ;;
esac
