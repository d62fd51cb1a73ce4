#!/bin/bash
# A student's solver compared with the reference in the sandbox (issue 15), under Xvfb:
#   run_gui_compare_reference.sh SANDBOX CHECKER BUILD_DIR SOURCE_DIR OUTDIR CMAKE
# Builds the Jacobi exercise (lessons/exercises/jacobi) twice against BUILD_DIR: once with the
# reference lines (a correct plug-in, exercise_jacobi) and once with lines that forget rho
# (B = E + F B, registered as forgets_rho_jacobi). Each is loaded with --plugin and run with
# --compare-reference direct on the Cornell box (uniform:max_edge=0.2, 90 elements), the scene
# views coloured by the difference. The screenshot's views must be rendered, and the state JSON's
# difference (max over elements of max over RGB |B_A - B_B|, relative to max B) must be
#   wrong kernel:   > 0.1 at the shown iteration and at the last point of the chart's series;
#   right kernel:   < 1e-3 there, after > 0.1 at iteration 0 (B = E against direct's B).
set -u
sandbox=$1 checker=$2 build=$3 source=$4 out=$5 cmake=$6
unset RADIOSITY_PLUGINS
fail() { echo "FAILED: $*"; for f in "$out"/*/shot.json; do [ -f "$f" ] && echo "$f:" && jq '.difference | del(.series)' "$f"; done; exit 1; }
rm -rf "$out" && mkdir -p "$out"
GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)
LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
exercise=$source/lessons/exercises/jacobi

# The two plug-ins: the exercise's file with lines put between its markers.
build_with() {  # NAME LINES_FILE KERNEL
    local dir=$out/$1
    cp -r "$exercise" "$dir"
    awk -v lines="$2" '
        /\/\/ >>> your lines/ { print; while ((getline l < lines) > 0) print l; skip = 1; next }
        /\/\/ <<< your lines/ { skip = 0 }
        !skip { print }' "$exercise/exercise_jacobi.cpp" | sed "s/\"exercise_jacobi\"/\"$3\"/" >"$dir/exercise_jacobi.cpp"
    "$cmake" -S "$dir" -B "$dir/build" "${GENERATOR[@]}" "${LAUNCHER[@]}" -Dradiosity_DIR="$build" >"$dir/configure.log" 2>&1 ||
        { cat "$dir/configure.log"; fail "configure the $1 plug-in"; }
    "$cmake" --build "$dir/build" >"$dir/build.log" 2>&1 || { cat "$dir/build.log"; fail "build the $1 plug-in"; }
}
cat >"$out/forgets_rho.txt" <<'EOF'
            for (std::size_t j = 0; j < n; ++j) gathered += row[j] * previous[j];  // sum_j F_ij B_j^(k)
            state.radiosity[i] = E + gathered;                                   // rho forgotten: B_i = E_i + sum_j F_ij B_j
EOF
build_with right "$exercise/reference_lines.txt" exercise_jacobi
build_with wrong "$out/forgets_rho.txt" forgets_rho_jacobi

# One sandbox run: the plug-in against direct, coloured by the difference, element 40 picked.
run_case() {  # NAME KERNEL_SPEC
    local dir=$out/$1
    xvfb-run -a -s "-screen 0 1920x1080x24" "$sandbox" --plugin "$dir/build/exercise_jacobi.so" \
        --mesher uniform:max_edge=0.2 --form-factors hemicube:resolution=64 --solver "$2" --compare-reference direct \
        --colouring difference --pick 40 --frames 2 --screenshot "$dir/shot.png" --timeout 240 >"$dir/sandbox.log" 2>&1 ||
        { tail -20 "$dir/sandbox.log"; fail "$1: radiosity-sandbox exited with $?"; }
    "$checker" "$dir/shot.png" "$dir/shot.json" --expect-compare --expect-pipelines 2 --expect-picked 40 \
        --expect-view scene --expect-view scene_b --expect-view convergence || fail "$1: the screenshot check"
    field() { jq -r "$1" "$dir/shot.json"; }
    [ "$(field '.pipelines[1].solver | split(":")[0]')" = direct ] || fail "$1: pipeline B is not direct"
    [ "$(field '.pipelines[0].mesher')" = "$(field '.pipelines[1].mesher')" ] || fail "$1: the meshers differ"
    [ "$(field '.pipelines[0].form_factors')" = "$(field '.pipelines[1].form_factors')" ] || fail "$1: the form factors differ"
    case "$(field '.display.colouring')" in difference*) ;; *) fail "$1: not coloured by the difference";; esac
    [ "$(field '.difference.available')" = true ] || fail "$1: no difference: $(field '.difference.message')"
    [ "$(field '.difference.picked != null')" = true ] || fail "$1: no difference of the picked element"
    [ "$(field '.convergence_chart.difference_points >= 2')" = true ] || fail "$1: no difference series in the chart"
    echo "$1: max |B_A - B_B| $(field '.difference.max') = $(field '.difference.max_relative') of max B" \
         "(mean $(field '.difference.mean_relative')), series $(field '.difference.series[0][1]') at iteration" \
         "$(field '.difference.series[0][0]') -> $(field '.difference.series[-1][1]') at $(field '.difference.series[-1][0]')"
}
run_case wrong forgets_rho_jacobi:max_iterations=300
f=$out/wrong/shot.json
[ "$(jq '.difference.max_relative > 0.1' "$f")" = true ] || fail "wrong: the difference is not large (> 0.1 of max B)"
[ "$(jq '.difference.series[-1][1] > 0.1' "$f")" = true ] || fail "wrong: the series does not end above 0.1"
run_case right exercise_jacobi
f=$out/right/shot.json
[ "$(jq '.difference.max_relative < 1e-3' "$f")" = true ] || fail "right: the difference is not tiny (< 1e-3 of max B)"
[ "$(jq '.difference.series[-1][1] < 1e-3' "$f")" = true ] || fail "right: the series does not end below 1e-3"
[ "$(jq '.difference.series[0][1] > 0.1' "$f")" = true ] || fail "right: the series does not start from B = E (> 0.1)"
echo "compare with the reference: the wrong kernel differs from direct, the right one agrees"
