#!/bin/bash
# Methods and plug-ins in the sandbox (issues 11 and 15), under Xvfb:
#   run_gui_plugins.sh toy|reload SANDBOX CHECKER BUILD_DIR SOURCE_DIR OUTDIR CMAKE
# Both build tests/plugins/toy_no_f against BUILD_DIR (on_the_fly_jacobi.so and _v2.so: a toy
# method that stores no form-factor matrix).
#   toy:    the sandbox runs it (--plugin): it converges, the scene and convergence views render,
#           no form-factor matrix is made (generation 0, no matrix view).
#   reload: the sandbox watches a folder (--plugin-dir) holding version 1; once it has solved, the
#           test copies a version that also registers `jacobi` over the file: refused (one line),
#           version 1 stays and solves again; then version 2: the sandbox reloads it, the solve runs
#           again on the new kernel (its summary and statistics in the state JSON) on the same mesh.
set -u
mode=$1 sandbox=$2 checker=$3 build=$4 source=$5 out=$6 cmake=$7
unset RADIOSITY_PLUGINS
fail() { echo "FAILED: $*"; [ -f "$out/shot.json" ] && jq '.pipelines[0] | del(.accuracy)' "$out/shot.json"; [ -f "$out/sandbox.log" ] && tail -20 "$out/sandbox.log"; exit 1; }
field() { jq -r "$1" "$out/shot.json"; }
rm -rf "$out" && mkdir -p "$out"
GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)
LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cp -r "$source/tests/plugins/toy_no_f" "$out/toy"
"$cmake" -S "$out/toy" -B "$out/toy/build" "${GENERATOR[@]}" "${LAUNCHER[@]}" -Dradiosity_DIR="$build" >"$out/toy/configure.log" 2>&1 ||
    { cat "$out/toy/configure.log"; fail "configure the toy plug-in"; }
"$cmake" --build "$out/toy/build" >"$out/toy/build.log" 2>&1 || { cat "$out/toy/build.log"; fail "build the toy plug-in"; }
v1=$out/toy/build/on_the_fly_jacobi.so v2=$out/toy/build/on_the_fly_jacobi_v2.so
mesh=(--mesher none)  # 20 polygons: 400 form factors a sweep

case $mode in
toy)
    xvfb-run -a -s "-screen 0 1920x1080x24" "$sandbox" --plugin "$v1" "${mesh[@]}" --solver on_the_fly_jacobi:tolerance=1e-4 \
        --frames 2 --screenshot "$out/shot.png" --export "$out/export" --timeout 240 >"$out/sandbox.log" 2>&1 ||
        fail "radiosity-sandbox exited with $?"
    "$checker" "$out/shot.png" "$out/shot.json" --expect-solver on_the_fly_jacobi --expect-form-factor-generation 0 \
        --expect-view scene --expect-view convergence || fail "the screenshot check"
    [ "$(field '.pipelines[0].converged')" = true ] || fail "the toy did not converge"
    [ "$(field '.views | has("form_factor_matrix")')" = false ] || fail "a form-factor matrix view is shown"
    [ "$(field '.pipelines[0] | has("form_factor_rows")')" = false ] || fail "the pipeline built a form-factor matrix"
    [ "$(field '.pipelines[0].solver_statistics.form_factors_kept')" = 0 ] || fail "no statistics from the toy"
    [ -s "$out/export/solution.vtp" ] || [ -n "$(ls "$out/export" 2>/dev/null)" ] || fail "nothing exported"
    echo "toy method: converged in $(field '.pipelines[0].iteration') sweeps to residual $(field '.pipelines[0].residual'), no F made"
    ;;
reload)
    mkdir -p "$out/watch"
    cp "$v1" "$out/watch/toy.so"
    xvfb-run -a -s "-screen 0 1920x1080x24" "$sandbox" --plugin-dir "$out/watch" "${mesh[@]}" \
        --solver on_the_fly_jacobi:tolerance=1e-4 --wait-for-reload 1 --frames 2 \
        --screenshot "$out/shot.png" --timeout 240 >"$out/sandbox.log" 2>&1 &
    pid=$!
    for _ in $(seq 1 240); do
        grep -q "waiting for 1 plug-in reloads" "$out/sandbox.log" && break
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.5
    done
    grep -q "waiting for 1 plug-in reloads" "$out/sandbox.log" || { kill "$pid" 2>/dev/null; fail "the sandbox never waited for the reload"; }
    # A version that also registers `jacobi` (a name the program has) is refused; the previous one
    # stays and solves again.
    cp "$out/toy/build/on_the_fly_jacobi_clash.so" "$out/watch/toy.so"
    for _ in $(seq 1 120); do grep -q "a name that exists" "$out/sandbox.log" && break; sleep 0.5; done
    grep -q "registers the solver 'jacobi' kernel, a name that exists already" "$out/sandbox.log" ||
        { kill "$pid" 2>/dev/null; fail "the clashing version was not refused"; }
    sleep 3
    cp "$v2" "$out/watch/toy.so"  # in place, as a rebuild writes it: the sandbox maps a private copy
    wait "$pid" || fail "radiosity-sandbox exited with $?"
    grep -q "toy.so: reloaded" "$out/sandbox.log" || fail "the sandbox did not say it reloaded"
    "$checker" "$out/shot.png" "$out/shot.json" --expect-solver on_the_fly_jacobi --expect-solves 3 \
        --expect-view scene --expect-view convergence || fail "the screenshot check"
    case "$(field '.pipelines[0].solver_summary')" in "toy v2:"*) ;; *) fail "the solver's summary is not version 2's";; esac
    [ "$(field '.pipelines[0].solver_statistics.toy_version')" = 2 ] || fail "the solve after the reload is not version 2's"
    [ "$(field '.pipelines[0].converged')" = true ] || fail "version 2 did not converge"
    [ "$(field '.pipelines[0].mesh_generation')" = 1 ] || fail "the mesh was rebuilt (only the solver changed)"
    [ "$(field '.plugin_watch.reloads')" = 1 ] || fail "plugin_watch.reloads is not 1"
    # The chart shows the run after the last reload only (3 solves: version 1, again after the refused clash, version 2).
    [ "$(field '.convergence_chart.runs_charted')" = 1 ] || fail "the chart shows $(field '.convergence_chart.runs_charted') runs, not the one after the reload"
    [ "$(field '.plugin_watch.files[0].version')" = 2 ] || fail "the watched file is not at version 2"
    echo "reload: version 1 solved, a clashing version refused, version 2 reloaded and solved on the same mesh ($(field '.pipelines[0].iteration') sweeps)"
    ;;
*) echo "usage: run_gui_plugins.sh toy|reload ..."; exit 2 ;;
esac
