#!/bin/bash
# Students' kernels with the mistakes students make (wrong_kernels/), and the starters of
# `radiosity new-kernel` as written and with their TODOs filled in from the comments
# (starter_fills/), all built in one CMake project and each checked (tests/plugins/plugins.cmake):
#   wrong_kernels.sh RADIOSITY BUILD_DIR WORK_DIR PLUGINS_DIR CMAKE
# Each wrong kernel must fail the property named for its mistake; the filled starters must pass.
set -u
RADIOSITY=$1 BUILD=$2 WORK=$3 PLUGINS=$4 CMAKE=$5
unset RADIOSITY_PLUGINS
rm -rf "$WORK" && mkdir -p "$WORK/kernels"
GENERATOR=()
command -v ninja >/dev/null && GENERATOR=(-G Ninja)
LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fail() { echo "FAILED: $*"; exit 1; }

# new-kernel refuses a name its stage has, before it writes anything.
out=$("$RADIOSITY" new-kernel solver jacobi --dir "$WORK/taken" 2>&1); status=$?
[ $status = 2 ] && grep -qF "a solver kernel called 'jacobi' exists" <<<"$out" || { echo "$out"; fail "new-kernel solver jacobi exited $status"; }
[ ! -e "$WORK/taken" ] || fail "new-kernel wrote $WORK/taken for a name that is taken"
echo "ok: new-kernel refuses the taken name jacobi and writes nothing"

# The starters filled in (filled_STAGE), and the form-factor starter as written (as_is_form_factors;
# end_to_end.sh checks the other starters as written).
"$RADIOSITY" new-kernel form-factors as_is_form_factors --dir "$WORK/starters/as_is_form_factors" >/dev/null || fail "new-kernel"
cp "$WORK/starters/as_is_form_factors/as_is_form_factors.cpp" "$WORK/kernels/"
for stage in solver mesher form-factors display; do
    s=${stage//-/_}
    "$RADIOSITY" new-kernel $stage filled_$s --dir "$WORK/starters/filled_$s" >/dev/null || fail "new-kernel $stage filled_$s"
    fills="$PLUGINS/starter_fills/$stage.txt"
    [ $stage = display ] && fills="$fills $PLUGINS/starter_fills/display_at.txt"
    awk -v files="$fills" -f "$PLUGINS/fill_lines.awk" "$WORK/starters/filled_$s/filled_$s.cpp" >"$WORK/kernels/filled_$s.cpp"
    cmp -s "$WORK/starters/filled_$s/filled_$s.cpp" "$WORK/kernels/filled_$s.cpp" && fail "$stage: the starter has no '>>> your lines' to fill"
done
cp "$PLUGINS"/wrong_kernels/* "$WORK/kernels/"
"$CMAKE" -S "$WORK/kernels" -B "$WORK/build" "${GENERATOR[@]}" "${LAUNCHER[@]}" -Dradiosity_DIR="$BUILD" >"$WORK/configure.log" 2>&1 ||
    { cat "$WORK/configure.log"; fail "configure"; }
"$CMAKE" --build "$WORK/build" >"$WORK/build.log" 2>&1 || { cat "$WORK/build.log"; fail "build"; }

# check STAGE:KERNEL STATUS TEXT...: `check` exits STATUS and prints every TEXT; a TEXT !T: never prints T.
check() {
    local spec=$1 want=$2; shift 2
    local kernel=${spec#*:}
    local out status
    out=$("$RADIOSITY" --plugin "$WORK/build/$kernel.so" check --quiet "$spec" 2>&1); status=$?
    [ "$status" = "$want" ] || { echo "$out"; fail "check $spec exited $status, expected $want"; }
    for text in "$@"; do
        if [ "${text:0:1}" = "!" ]; then
            grep -qF -- "${text:1}" <<<"$out" && { echo "$out"; fail "check $spec said: ${text:1}"; }
        else
            grep -qF -- "$text" <<<"$out" || { echo "$out"; fail "check $spec did not say: $text"; }
        fi
    done
    echo "ok: check $spec -> $status${*:+, says $*}"
}

check form-factors:as_is_form_factors 1 "FAIL  row sums:" "NOT RUN  reciprocity: check_box: no two surfaces exchange anything"
for s in solver mesher form_factors display; do
    stage=${s//_/-}
    check $stage:filled_$s 0 "!FAIL" "!NOT RUN" "!INCONCLUSIVE"
done

check solver:transposed_f 1 "FAIL  agrees with direct:" "F_ji"
check solver:nan_at_black 1 "FAIL  no NaN:" "non-finite"
check solver:forgets_rho 1 "FAIL  furnace:" "!PASS  agrees with direct" "!PASS  energy identity" \
    "INCONCLUSIVE  energy identity: inconclusive: the residual is too large to tell" " inconclusive"
check solver:lying_residual 1 "FAIL  residual truthful:"
check solver:racy_sum 1 "FAIL  deterministic:"
check solver:always_throws 1 "NOT RUN  converges:" "NOT RUN  no NaN:" "!PASS" " not run"
check form-factors:one_cosine 1 "FAIL  parallel squares:"
check form-factors:throwing_rows 1 "FAIL  valid rows:" "NOT RUN  row sums:" "NOT RUN  blocker:" "!PASS"
check mesher:drops_polygon 1 "FAIL  area preserved:"
echo "wrong kernels: each fails the property named for its mistake, and the filled starters pass"
