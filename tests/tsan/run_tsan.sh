#!/usr/bin/env bash
# Builds tests/tsan/driver_tsan.cpp and every kernel source with ThreadSanitizer into
# build-tsan/ and runs it: a driver solve with a snapshot reader on another thread. Fails
# on any TSan report or failed check. CXX=g++ or clang++ (default clang++).
#
#   tests/tsan/run_tsan.sh [MESH_EDGE]      (default 0.125: 384 elements)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT=$ROOT/build-tsan
CXX=${CXX:-clang++}
JOBS=$(nproc)
FLAGS="-std=c++20 -g -O1 -fno-omit-frame-pointer -fsanitize=thread -I$ROOT/kernels -isystem /usr/include/eigen3 -w"
LAUNCHER=$(command -v ccache || true)
mkdir -p "$OUT/obj"
start=$(date +%s)
echo "=== tsan stage: build (time budget 600 s)"
mapfile -t SOURCES < <(cd "$ROOT" && find kernels -name '*.cpp' | sort)
export CXX OUT ROOT LAUNCHER FLAGS
printf '%s\n' "${SOURCES[@]}" tests/tsan/driver_tsan.cpp | xargs -P "$JOBS" -I{} bash -c '
    src={}; obj="$OUT/obj/${src//\//_}.o"
    if [ ! -f "$obj" ] || [ "$ROOT/$src" -nt "$obj" ] || [ -n "$(find "$ROOT/kernels" "$ROOT/tests/scene_builders.h" -name "*.h" -newer "$obj" -print -quit)" ]; then
        $LAUNCHER $CXX $FLAGS -c "$ROOT/$src" -o "$obj" || exit 255
    fi'
OBJECTS=()
for src in "${SOURCES[@]}" tests/tsan/driver_tsan.cpp; do OBJECTS+=("$OUT/obj/${src//\//_}.o"); done
$CXX $FLAGS "${OBJECTS[@]}" -ltbb -ltinyobjloader -lembree3 -o "$OUT/driver_tsan"
echo "=== tsan stage: build took $(( $(date +%s) - start )) s"
start=$(date +%s)
echo "=== tsan stage: run (time budget 300 s)"
# halt_on_error: the first race fails the run (exit 66) with both stacks.
TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:history_size=4} "$OUT/driver_tsan" "$@"
echo "=== tsan stage: run took $(( $(date +%s) - start )) s"
