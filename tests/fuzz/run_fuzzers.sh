#!/usr/bin/env bash
# Builds the libFuzzer targets (OBJ+MTL reader, JSON scene reader, kernel-spec parser)
# with clang, ASan and UBSan into build-fuzz/, and runs each for SECONDS (default 60)
# from the seed corpus in tests/fuzz/corpus/. Fails on the first crash, leak, UBSan
# report, timeout or out-of-memory; the reproducer is left in build-fuzz/artifacts/.
#
#   tests/fuzz/run_fuzzers.sh [SECONDS]       CXX=clang++-14 to pick the compiler
#
# Each stage prints its time budget and the time it took.
set -euo pipefail
SECONDS_EACH=${1:-60}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT=$ROOT/build-fuzz
CXX=${CXX:-clang++}
JOBS=$(nproc)
FLAGS=(-std=c++20 -g -O1 -fno-omit-frame-pointer -fsanitize=address,undefined
       -I"$ROOT/kernels" -I"$ROOT/tests/fuzz" -isystem /usr/include/eigen3 -w)
LIBS=(-ltbb -ltinyobjloader -lembree3)
LAUNCHER=$(command -v ccache || true)

stage() {  # stage NAME BUDGET_SECONDS
    STAGE_NAME=$1
    STAGE_START=$(date +%s)
    echo "=== fuzz stage: $1 (time budget ${2} s)"
}
stage_end() {
    echo "=== fuzz stage: $STAGE_NAME took $(( $(date +%s) - STAGE_START )) s"
}

mkdir -p "$OUT/obj" "$OUT/artifacts"
TOTAL_START=$(date +%s)

stage build 600
# Every kernel source (the kernel-spec target needs the registries), instrumented for
# coverage; compiled in parallel; only changed sources are rebuilt.
mapfile -t SOURCES < <(cd "$ROOT" && find kernels -name '*.cpp' | sort)
export CXX OUT ROOT LAUNCHER
export FLAGS_STR="${FLAGS[*]}"
printf '%s\n' "${SOURCES[@]}" | xargs -P "$JOBS" -I{} bash -c '
    src={}; obj="$OUT/obj/${src//\//_}.o"
    if [ ! -f "$obj" ] || [ "$ROOT/$src" -nt "$obj" ] || [ -n "$(find "$ROOT/kernels" -name "*.h" -newer "$obj" -print -quit)" ]; then
        $LAUNCHER $CXX $FLAGS_STR -fsanitize=fuzzer-no-link -c "$ROOT/$src" -o "$obj" || exit 255
    fi'
OBJECTS=()
for src in "${SOURCES[@]}"; do OBJECTS+=("$OUT/obj/${src//\//_}.o"); done
# Objects of kernel files that no longer exist would break the link: drop them.
for obj in "$OUT"/obj/*.o; do
    keep=0; for o in "${OBJECTS[@]}"; do [ "$o" = "$obj" ] && keep=1; done
    [ $keep = 1 ] || rm -f "$obj"
done
for target in obj json spec; do
    $LAUNCHER $CXX "${FLAGS[@]}" -fsanitize=fuzzer -c "$ROOT/tests/fuzz/fuzz_$target.cpp" -o "$OUT/fuzz_$target.o" &
done
wait
for target in obj json spec; do
    $CXX "${FLAGS[@]}" -fsanitize=fuzzer "$OUT/fuzz_$target.o" "${OBJECTS[@]}" "${LIBS[@]}" -o "$OUT/fuzz_$target" &
done
wait
for target in obj json spec; do [ -x "$OUT/fuzz_$target" ] || { echo "build of fuzz_$target failed"; exit 1; }; done
stage_end

# UBSan reports are fatal; leaks are findings too.
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
status=0
for target in obj json spec; do
    stage "fuzz_$target" "$SECONDS_EACH"
    # The corpus grows in build-fuzz/corpus (the seeds in the repository stay as they are).
    mkdir -p "$OUT/corpus/$target"
    if ! (cd "$OUT" && TMPDIR="$OUT" ./fuzz_$target -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
            -max_len=4096 -print_final_stats=1 -artifact_prefix="$OUT/artifacts/${target}-" \
            "$OUT/corpus/$target" "$ROOT/tests/fuzz/corpus/$target" 2>"$OUT/fuzz_$target.log"); then
        echo "fuzz_$target FAILED: see $OUT/fuzz_$target.log and $OUT/artifacts/"
        tail -n 60 "$OUT/fuzz_$target.log"
        status=1
    else
        grep -E '^stat::number_of_executed_units|^#[0-9]+.*DONE' "$OUT/fuzz_$target.log" | tail -n 2 || true
    fi
    rm -rf "$OUT"/rad_fuzz_*
    stage_end
done
echo "=== fuzzing took $(( $(date +%s) - TOTAL_START )) s in all"
exit $status
