#!/bin/bash
# Every exercise of lessons/exercises/ graded end to end (tests/plugins/plugins.cmake):
#   exercises.sh RADIOSITY BUILD_DIR WORK_DIR EXERCISES_DIR CMAKE
# For each: the starter builds, `check` fails it with the property a starter breaks and that
# property's sentence, the reference lines (reference_lines.txt) go between the markers, and
# `check` passes it. The stage is the exercise's file `stage` (solver when it has none).
set -u
RADIOSITY=$1 BUILD=$2 WORK=$3 EXERCISES=$4 CMAKE=$5
unset RADIOSITY_PLUGINS
rm -rf "$WORK" && mkdir -p "$WORK"
GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)
LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fail() { echo "FAILED: $*"; exit 1; }

for dir in "$EXERCISES"/*/; do
    name=$(basename "$dir")
    stage=solver
    [ -f "$dir/stage" ] && stage=$(tr -d '[:space:]' <"$dir/stage")
    # What a starter of each stage breaks, and a piece of the sentence saying what usually breaks it.
    case $stage in
        solver) property="furnace" because="forgets rho" ;;
        form-factors) property="row sums" because="every ray leaving an element lands somewhere" ;;
        *) fail "$name: no grading for the stage '$stage'" ;;
    esac
    kernel=exercise_$name
    # Copied out of the tree as a student does (new-kernel --exercise), without its reference lines.
    "$RADIOSITY" new-kernel --exercise "$name" --dir "$WORK/$name" >/dev/null || fail "$name: new-kernel --exercise"
    [ -f "$WORK/$name/sheet.md" ] && [ -f "$WORK/$name/README.md" ] || fail "$name: new-kernel --exercise copied no sheet.md or README.md"
    [ ! -e "$WORK/$name/reference_lines.txt" ] || fail "$name: new-kernel --exercise copied the reference lines"
    src="$WORK/$name/$kernel.cpp"
    grep -q ">>> your lines" "$src" || fail "$name: no '>>> your lines' marker"
    "$CMAKE" -S "$WORK/$name" -B "$WORK/$name/build" "${GENERATOR[@]}" "${LAUNCHER[@]}" -Dradiosity_DIR="$BUILD" \
        >"$WORK/$name.configure.log" 2>&1 || { cat "$WORK/$name.configure.log"; fail "$name: configure"; }
    "$CMAKE" --build "$WORK/$name/build" >"$WORK/$name.build.log" 2>&1 || { cat "$WORK/$name.build.log"; fail "$name: the starter does not build"; }
    out=$("$RADIOSITY" --plugin "$WORK/$name/build/$kernel.so" check --quiet $stage:$kernel 2>&1); status=$?
    [ $status = 1 ] || { echo "$out"; fail "$name: check of the starter exited $status, expected 1"; }
    grep -q "FAIL  $property:" <<<"$out" || { echo "$out"; fail "$name: the starter's failure does not name $property"; }
    grep -q "$because" <<<"$out" || { echo "$out"; fail "$name: the failure does not say what usually breaks $property"; }
    echo "ok: $name starter fails $property ($stage)"
    # The reference lines replace what lies between the markers.
    awk -v files="$dir/reference_lines.txt" -f "$(dirname "$0")/fill_lines.awk" "$dir/$kernel.cpp" >"$src"
    "$CMAKE" --build "$WORK/$name/build" >"$WORK/$name.build.log" 2>&1 || { cat "$WORK/$name.build.log"; fail "$name: the solution does not build"; }
    out=$("$RADIOSITY" --plugin "$WORK/$name/build/$kernel.so" check --quiet $stage:$kernel 2>&1); status=$?
    [ $status = 0 ] || { echo "$out"; fail "$name: check of the reference lines exited $status, expected 0"; }
    echo "ok: $name with the reference lines passes every property"
done
echo "exercises: every starter fails and every reference passes"
