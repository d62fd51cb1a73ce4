#!/bin/bash
# The gui test of a mesh that changes during a run (issue 12: the scrubber crosses a refinement).
#   run_gui_adaptive.sh SANDBOX SCREENSHOT_CHECK SOURCE_DIR OUTDIR
# Runs the sandbox in scripted mode on the Cornell box with the `adaptive` mesher (a coarse
# uniform start, refined after each converged solve; with these parameters 90 -> 288 -> 795
# elements, at iterations 12 and 21 of Gauss-Seidel), solved through the refinements, mesh
# edges drawn. shot.png shows the newest snapshot; then the scrubber goes back to iteration 6
# (before the first refinement: the coarse mesh, shot_1.png) and forward to the newest again
# (shot_2.png). Checks, from each screenshot and its JSON:
#   * the views are rendered and not black (sandbox-screenshot-check);
#   * the solve went through at least one refinement, and the newest mesh is the finer one;
#   * the scene view draws the mesh of the snapshot it shows: scrubbed back before the first
#     refinement it has that refinement's elements_before, fewer than the newest mesh's, and
#     scrubbed forward it has the newest mesh's count again.
set -u
sandbox=$1 check=$2 source=$3 out=$4
rm -rf "$out" && mkdir -p "$out"
. "$(dirname "$0")/lsan_retry.sh"  # run_retrying_lsan_tracer
run_retrying_lsan_tracer "$out/sandbox.log" xvfb-run -a -s "-screen 0 1600x900x24" "$sandbox" "$source/scenes/cornell_box/cornell_box.json" \
  --mesher adaptive:max_edge=0.2,refinements=2 --form-factors hemicube:resolution=32 --solver gauss_seidel \
  --edges --frames 3 --then-scrub-to 6,-1 --screenshot "$out/shot.png" --width 1600 --height 900 --timeout 240
if [ $status -ne 0 ]; then echo "radiosity-sandbox exited with $status"; exit 1; fi

fail=0
# value KEY FILE: the first number after "KEY": in the state JSON.
value() { grep -o "\"$1\": *-\?[0-9]*" "$2" | head -n 1 | grep -o -- '-\?[0-9]*$'; }
for shot in shot shot_1 shot_2; do
  [ -f "$out/$shot.png" ] && [ -f "$out/$shot.json" ] || { echo "FAIL: no $shot.png / $shot.json"; exit 1; }
  "$check" "$out/$shot.png" "$out/$shot.json" --expect-pipelines 1 --expect-view scene \
    --expect-view convergence --expect-view form_factor_scene || fail=1
done

refinements=$(grep -o '"elements_before"' "$out/shot.json" | wc -l)
before=$(value elements_before "$out/shot.json")       # the first refinement's
newest=$(value elements "$out/shot.json")              # the newest mesh
view_newest=$(value scene_view_elements "$out/shot.json")
view_back=$(value scene_view_elements "$out/shot_1.json")
view_forward=$(value scene_view_elements "$out/shot_2.json")
shown_back=$(value shown_iteration "$out/shot_1.json")
refined_at=$(tr -d '\n ' < "$out/shot.json" | grep -o '"refinements":\[[^]]*' | grep -o '"iteration":[0-9]*' \
  | head -n 1 | grep -o '[0-9]*$')
echo "refinements: $refinements (the first at iteration $refined_at, $before elements before it); newest mesh: $newest elements"
echo "scene view elements: newest $view_newest, scrubbed back to iteration $shown_back: $view_back, forward again: $view_forward"
[ "$refinements" -ge 1 ] || { echo "FAIL: no refinement during the solve"; fail=1; }
[ -n "$refined_at" ] && [ -n "$shown_back" ] && [ "$shown_back" -lt "$refined_at" ] \
  || { echo "FAIL: scrubbed back to iteration $shown_back, not before the refinement at $refined_at"; fail=1; }
[ "$view_newest" = "$newest" ] || { echo "FAIL: the scene view draws $view_newest elements, the newest mesh has $newest"; fail=1; }
[ "$view_back" = "$before" ] || { echo "FAIL: scrubbed back, the scene view draws $view_back elements, not the $before of the mesh before the refinement"; fail=1; }
[ "$view_back" -lt "$view_newest" ] || { echo "FAIL: the mesh before the refinement is not the coarser"; fail=1; }
[ "$view_forward" = "$newest" ] || { echo "FAIL: scrubbed forward, the scene view draws $view_forward elements, not the newest mesh's $newest"; fail=1; }
[ $fail -eq 0 ] && echo "pass: the scrubber crosses the refinement"
exit $fail
