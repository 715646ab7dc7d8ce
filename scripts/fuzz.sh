#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz/ with clang, ASan and UBSan (MACHTEX_FUZZ=ON, only
# the libraries they link) and runs each for a bounded time, starting from its committed seed
# corpus. Fails, naming the input, when libFuzzer finds a crash, a leak, a timeout or an
# out-of-memory input in any target; the other targets still run. The target `glb` is the
# browser player's GLB loader (runtime/web/mtex_gltf.js) under its Node harness
# (tests/fuzz/js/glb_fuzz.mjs), with the same time, timeout and seed, run with the others when
# node is installed. tests/fuzz/README.md.
#   scripts/fuzz.sh [TARGET...]      (default: every target, e.g. `scripts/fuzz.sh asset ply glb`)
# Environment:
#   FUZZ_SECONDS    seconds per target (default 30)
#   FUZZ_TIMEOUT    seconds one input may take before it counts as a hang (default 10)
#   FUZZ_SEED       libFuzzer's seed (default 1: every run tries the same inputs in the same
#                   order, as far as its time allows, so CI is repeatable; 0 = a random seed, for
#                   hunting)
#   FUZZ_JOBS       targets run at a time (default 2, this machine's cores)
#   FUZZ_BUILD_DIR  build folder (default build-fuzz); CXX_FUZZ the compiler (default clang++-14)
#   JOBS            build parallelism; CMAKE_ARGS extra CMake arguments (e.g. a compiler launcher)
# Inputs that reach new code are kept in $FUZZ_BUILD_DIR/fuzz/corpus/<target>/ for the next run
# (never committed); findings go to $FUZZ_BUILD_DIR/fuzz/artifacts/<target>/, logs to
# $FUZZ_BUILD_DIR/fuzz/logs/<target>.log.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
build=${FUZZ_BUILD_DIR:-build-fuzz}
seconds=${FUZZ_SECONDS:-30}
timeout=${FUZZ_TIMEOUT:-10}
seed=${FUZZ_SEED:-1}
jobs=${FUZZ_JOBS:-2}
cxx=${CXX_FUZZ:-clang++-14}

all_targets=()
for f in tests/fuzz/*_fuzz.cpp; do
  name=$(basename "$f" _fuzz.cpp)
  all_targets+=("$name")
done
cxx_target_count=${#all_targets[@]}
all_targets+=(glb)  # last: with an odd number of C++ targets (15) it takes the free slot of the last round of 2
node=$(command -v node || true)
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=("${all_targets[@]}")
  if [ -z "$node" ]; then
    echo "fuzz.sh: glb skipped: node is not installed (scripts/install-deps.sh installs it)"
    unset 'targets[-1]'
  fi
fi
build_cxx=0
for t in "${targets[@]}"; do
  if [ "$t" = glb ]; then
    [ -n "$node" ] || { echo "fuzz.sh: the target glb needs node" >&2; exit 2; }
    continue
  fi
  [ -f "tests/fuzz/${t}_fuzz.cpp" ] || { echo "fuzz.sh: no fuzz target '$t' (known: ${all_targets[*]})" >&2; exit 2; }
  build_cxx=1
done

# -O1 with line tables and assertions on (no NDEBUG), as OSS-Fuzz builds: fast to build and
# run, file:line in every report, and a library assertion an input trips is a finding too.
started=$(date +%s)
if [ "$build_cxx" = 1 ]; then
  cmake -S . -B "$build" -G Ninja ${CMAKE_ARGS:-} -DCMAKE_CXX_COMPILER="$cxx" \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DMACHTEX_FUZZ=ON -DMACHTEX_SANITIZE=OFF -DMACHTEX_BUILD_TESTS=OFF -DMACHTEX_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build "$build" --target fuzz_targets ${JOBS:+-j "$JOBS"}
  echo "fuzz.sh: built $cxx_target_count targets in $(( $(date +%s) - started )) s"
fi

symbolizer=$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1${symbolizer:+:external_symbolizer_path=$symbolizer}}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tests/lsan.supp}

out="$build/fuzz"
mkdir -p "$out/logs"

# The GLB loader's Node harness: it prints its own summary (inputs, rate, the loader's checks
# reached) and, on a finding, the input it wrote to the artifacts.
run_glb() {
  local artifacts="$out/artifacts/glb" log="$out/logs/glb.log" result="$out/logs/glb.result"
  local t0 summary input
  mkdir -p "$artifacts"
  t0=$(date +%s)
  if "$node" tests/fuzz/js/glb_fuzz.mjs --seconds "$seconds" --timeout "$timeout" --seed "$seed" --artifacts "$artifacts" \
       --report "$out/logs/glb.json" tests/fuzz/corpus/glb >"$log" 2>&1; then
    summary=$(sed -n 's/^glb_fuzz: \([0-9]* inputs .*\)/\1/p' "$log" | tail -n 1)
    { echo "fuzz.sh: glb: ${summary:-no summary line (see $log)}, $(( $(date +%s) - t0 )) s in all"
      echo ok; } >"$result"
  else
    input=$(sed -n 's/^glb_fuzz: the input[^:]*: \([^;]*\);.*/\1/p' "$log" | head -n 1)
    { echo "fuzz.sh: glb FAILED: the harness found an input that breaks the loader: ${input:-(none written; see $log)}"
      echo "fuzz.sh: reproduce with: node tests/fuzz/js/glb_fuzz.mjs ${input:-INPUT}"
      grep '^glb_fuzz: FINDING' "$log" | head -n 5 || true
      echo "--- last lines of $log"
      tail -n 20 "$log"
      echo failed; } >"$result"
  fi
}

# Runs one target; its report goes to $out/logs/<target>.result, its last line "ok" or "failed".
run_target() {
  [ "$1" = glb ] && { run_glb; return; }
  local t=$1 corpus="$out/corpus/$1" artifacts="$out/artifacts/$1" log="$out/logs/$1.log"
  local result="$out/logs/$1.result" t0 runs cov input
  mkdir -p "$corpus" "$artifacts"
  t0=$(date +%s)
  # The writable corpus first: libFuzzer adds what it finds there, and reads the seeds too.
  if "$build/tests/fuzz/${t}_fuzz" -max_total_time="$seconds" -timeout="$timeout" -rss_limit_mb=2048 \
       -print_final_stats=1 -seed="$seed" -dict="tests/fuzz/dict/$t.dict" -artifact_prefix="$artifacts/" \
       "$corpus" "tests/fuzz/corpus/$t" >"$log" 2>&1; then
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    cov=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$log" | tail -n 1 || true)
    { echo "fuzz.sh: $t: ${runs:-?} inputs in $(( $(date +%s) - t0 )) s, ${cov:-no coverage line}, nothing found"
      echo ok; } >"$result"
  else
    input=$(sed -n 's/.*Test unit written to //p' "$log" | tail -n 1)
    { echo "fuzz.sh: $t FAILED: libFuzzer found an input that breaks the reader: ${input:-(none written; see $log)}"
      echo "fuzz.sh: reproduce with: $build/tests/fuzz/${t}_fuzz ${input:-INPUT}"
      grep -E '^(==[0-9]+== ?ERROR|SUMMARY|.*runtime error|.*MACHTEX_CHECK failed)' "$log" | head -n 5 || true
      echo "--- last lines of $log"
      tail -n 40 "$log"
      echo failed; } >"$result"
  fi
}

# FUZZ_JOBS targets at a time, reported in the order they were given.
running=0
for t in "${targets[@]}"; do
  rm -f "$out/logs/$t.result"
  run_target "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
done
wait
failed=()
for t in "${targets[@]}"; do
  sed '$d' "$out/logs/$t.result"
  [ "$(tail -n 1 "$out/logs/$t.result")" = ok ] || failed+=("$t")
done
echo "fuzz.sh: ${#targets[@]} targets, $seconds s each, $jobs at a time, $(( $(date +%s) - started )) s in all"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: findings in ${failed[*]} (inputs in $out/artifacts/)" >&2
  exit 1
fi
