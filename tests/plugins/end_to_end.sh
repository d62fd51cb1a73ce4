#!/bin/bash
# The students' plug-ins end to end (tests/plugins/plugins.cmake):
#   end_to_end.sh RADIOSITY BUILD_DIR WORK_DIR FIXTURES_DIR CMAKE
# Each step prints what it checks; the first that fails ends the test with its output.
set -u
RADIOSITY=$1 BUILD=$2 WORK=$3 FIXTURES=$4 CMAKE=$5
unset RADIOSITY_PLUGINS
rm -rf "$WORK" && mkdir -p "$WORK"
GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)
LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

fail() { echo "FAILED: $*"; exit 1; }
# expect CODE TEXT COMMAND...: runs it, wants exit status CODE and TEXT in its output.
expect() {
    local code=$1 text=$2; shift 2
    local out status
    out=$("$@" 2>&1); status=$?
    [ "$status" = "$code" ] || { echo "$out"; fail "'$*' exited $status, expected $code"; }
    [ -z "$text" ] || grep -qF -- "$text" <<<"$out" || { echo "$out"; fail "'$*' did not say: $text"; }
    echo "ok: $* -> $code${text:+, says \"$text\"}"
}
build() {  # build DIR: configure (once) and build the plug-in folder against this build folder
    [ -f "$1/build/CMakeCache.txt" ] ||
        "$CMAKE" -S "$1" -B "$1/build" "${GENERATOR[@]}" "${LAUNCHER[@]}" -Dradiosity_DIR="$BUILD" >"$1/configure.log" 2>&1 ||
        { cat "$1/configure.log"; fail "configure $1"; }
    "$CMAKE" --build "$1/build" >"$1/build.log" 2>&1 || { cat "$1/build.log"; fail "build $1"; }
}

# 1. The starter: new-kernel writes it, it builds, it runs, and the check fails it at the furnace.
expect 0 "check solver:my_jacobi" "$RADIOSITY" new-kernel solver my_jacobi --dir "$WORK/my_jacobi"
for f in my_jacobi.cpp CMakeLists.txt README.md; do [ -s "$WORK/my_jacobi/$f" ] || fail "no $f"; done
grep -q "radiosity_DIR=$BUILD" "$WORK/my_jacobi/README.md" || fail "README does not name this build folder"
grep -q "TODO" "$WORK/my_jacobi/my_jacobi.cpp" || fail "the starter marks no TODO"
build "$WORK/my_jacobi"
expect 0 "[plug-in" "$RADIOSITY" --plugin "$WORK/my_jacobi/build/my_jacobi.so" kernels
expect 1 "FAIL  furnace" "$RADIOSITY" --plugin "$WORK/my_jacobi/build/my_jacobi.so" check solver:my_jacobi

# 2. The lines filled in (the reference Jacobi): every property passes, --plugin after the subcommand too.
sed -i 's|state.radiosity\[i\] = previous\[i\];  // TODO.*|for (std::size_t j = 0; j < n; ++j) gathered += row[j] * previous[j];  // sum_j F_ij B_j\n            state.radiosity[i] = system.emission(i) + system.reflectance(i) * gathered;  // B_i = E_i + rho_i sum_j F_ij B_j|' \
    "$WORK/my_jacobi/my_jacobi.cpp"
build "$WORK/my_jacobi"
expect 0 "PASS  furnace" "$RADIOSITY" check --plugin "$WORK/my_jacobi/build/my_jacobi.so" solver:my_jacobi
expect 0 "converged" "$RADIOSITY" --plugin "$WORK/my_jacobi/build/my_jacobi.so" solve "$FIXTURES/../../scenes/cube_room/cube_room.json" \
    --mesher none --solver my_jacobi --out "$WORK/solve-out" --reference none

# 2b. The same kernel built against an install (cmake --install: headers, package, bin/radiosity).
"$CMAKE" --install "$BUILD" --prefix "$WORK/prefix" >"$WORK/install.log" 2>&1 || { cat "$WORK/install.log"; fail "install"; }
"$CMAKE" -S "$WORK/my_jacobi" -B "$WORK/my_jacobi/build-installed" "${GENERATOR[@]}" "${LAUNCHER[@]}" \
    -Dradiosity_DIR="$WORK/prefix/lib/cmake/radiosity" >"$WORK/installed.log" 2>&1 &&
    "$CMAKE" --build "$WORK/my_jacobi/build-installed" >>"$WORK/installed.log" 2>&1 || { cat "$WORK/installed.log"; fail "build against the install"; }
expect 0 "PASS  furnace" "$WORK/prefix/bin/radiosity" --plugin "$WORK/my_jacobi/build-installed/my_jacobi.so" check solver:my_jacobi
# radiosity::plugin carries Embree's include folder (embree_scene.h), in the build folder and the install.
for targets in "$BUILD/radiosityTargets.cmake" "$WORK/prefix/lib/cmake/radiosity/radiosityTargets.cmake"; do
    grep -qF 'TARGET_PROPERTY:embree,INTERFACE_INCLUDE_DIRECTORIES' "$targets" || fail "$targets: no Embree include folder"
done

# 3. Kernels with students' mistakes (forgetting rho, ...): wrong_kernels.sh.

# 4. A mesher starter builds and the check fails it at max_edge (one element per polygon).
expect 0 "check mesher:my_mesher" "$RADIOSITY" new-kernel mesher my_mesher --dir "$WORK/my_mesher"
build "$WORK/my_mesher"
expect 1 "FAIL  max_edge" "$RADIOSITY" --plugin "$WORK/my_mesher/build/my_mesher.so" check mesher:my_mesher

# 4b. A display starter (flat, which is correct) passes the display check; one that shows 0.9 B_i fails the furnace.
expect 0 "check display:my_display" "$RADIOSITY" new-kernel display my_display --dir "$WORK/my_display"
grep -q "check display:my_display" "$WORK/my_display/README.md" || fail "the display's README does not say check display:my_display"
grep -q "check display:my_display" "$WORK/my_display/my_display.cpp" || fail "the display starter does not say check display:my_display"
build "$WORK/my_display"
expect 0 "PASS  furnace" "$RADIOSITY" --plugin "$WORK/my_display/build/my_display.so" check display:my_display
sed -i 's|return (\*radiosity_)\[std::size_t(element)\];  // B(x) = B_i|return 0.9 * (*radiosity_)[std::size_t(element)];  // too dark|' \
    "$WORK/my_display/my_display.cpp"
grep -q "too dark" "$WORK/my_display/my_display.cpp" || fail "the display starter's return line has changed"
build "$WORK/my_display"
expect 1 "FAIL  furnace" "$RADIOSITY" --plugin "$WORK/my_display/build/my_display.so" check display:my_display

# 5. Refusals: another interface version, no RAD_PLUGIN(), a name that exists (exit 2, one line each).
cp -r "$FIXTURES/fixtures" "$WORK/fixtures"
build "$WORK/fixtures"
expect 2 "this radiosity has version" "$RADIOSITY" --plugin "$WORK/fixtures/build/wrong_abi.so" kernels
expect 2 "not a radiosity plug-in" "$RADIOSITY" --plugin "$WORK/fixtures/build/no_abi.so" kernels
expect 2 "registers the solver 'jacobi' kernel, a name that exists" "$RADIOSITY" --plugin "$WORK/fixtures/build/duplicate.so" kernels
expect 2 "no such plug-in file" "$RADIOSITY" --plugin "$WORK/none.so" kernels
for plugin in wrong_abi no_abi duplicate; do
    lines=$("$RADIOSITY" --plugin "$WORK/fixtures/build/$plugin.so" kernels 2>&1 | wc -l)
    [ "$lines" = 1 ] || fail "$plugin: the refusal is $lines lines, not one"
done

# 6. new-kernel refuses a non-empty folder, a bad name and an unknown stage (one line each).
expect 2 "is not empty" "$RADIOSITY" new-kernel solver my_jacobi --dir "$WORK/my_jacobi"
expect 2 "is not a kernel name" "$RADIOSITY" new-kernel solver My-Jacobi --dir "$WORK/x"
expect 2 "unknown stage" "$RADIOSITY" new-kernel integrator my_jacobi --dir "$WORK/y"
expect 2 "unknown solver kernel" "$RADIOSITY" check solver:my_jacobi
echo "plugins end to end: every step passed"
