#!/bin/bash
# The gui test of the true error and the study plot.
#   run_gui_accuracy.sh RADIOSITY SANDBOX SCREENSHOT_CHECK ACCURACY_CHECK X_INPUT SOURCE_DIR OUTDIR
# 1. Copies the empty Cornell box (its scene, OBJ and MTL, not its reference.json) into
#    OUTDIR/cornell_box_empty (a scene's own folder: its reference is reference.json there,
#    rad::defaultReferencePath) and makes a small, noisy reference beside it with
#    `radiosity reference`, and a two-run study with `radiosity study` (nothing is read from /tmp).
# 2. Runs the sandbox on it in scripted mode: the true error shown (--show-error fails
#    without a usable reference), the scene view coloured by the error, the study plot open.
#    Checks the screenshot: every view rendered (sandbox-screenshot-check), and the error
#    curve's colour in the chart, the error colouring, the error numbers in the state JSON
#    and the study's points (sandbox-accuracy-check).
# 3. The same run with the mouse (sandbox-x-input): a click on the study's coarser run
#    (uniform:max_edge=0.2) loads its configuration into pipeline A, which solves it; then the
#    pointer moves off the plot, so the point's tooltip does not cover the charts checked.
set -u
radiosity=$1 sandbox=$2 screenshot_check=$3 accuracy_check=$4 input=$5 source=$6 out=$7
dir=$out/cornell_box_empty
rm -rf "$out" && mkdir -p "$dir"
for f in "$source"/scenes/cornell_box_empty/cornell_box_empty.{json,obj,mtl}; do cp "$f" "$dir/" || exit 1; done
scene=$dir/cornell_box_empty.json

"$radiosity" reference "$scene" --out "$dir/reference.json" --probes 8 --paths-per-probe 64 \
  --min-paths 2048 --max-paths 4096 || { echo "radiosity reference failed"; exit 1; }
"$radiosity" study --scene "$scene" --mesher uniform:max_edge=0.2 --mesher uniform:max_edge=0.1 \
  --form-factors hemicube:resolution=32 --solver southwell:tolerance=0.001 --out "$out/study" --quiet \
  || { echo "radiosity study failed"; exit 1; }

common=("$scene" --mesher uniform:max_edge=0.1 --form-factors hemicube:resolution=32
        --solver southwell:tolerance=0.0001 --colour error --show-error --study "$out/study"
        --width 1280 --height 800 --timeout 120)
screen=(-s "-screen 0 1280x800x24")
# Under AddressSanitizer on a loaded machine, LeakSanitizer's own tracer has crashed at a
# sandbox's exit ("Tracer caught signal 11 ... LeakSanitizer has encountered a fatal error": the
# leak check could not run, nothing was reported about our code). That one failure, and only
# it, is retried once; any other failure, or a leak LSan does report, fails the test.
. "$(dirname "$0")/lsan_retry.sh"  # run_retrying_lsan_tracer
run_retrying_lsan_tracer "$out/shot.log" \
  xvfb-run -a "${screen[@]}" "$sandbox" "${common[@]}" --frames 3 --screenshot "$out/shot.png"
if [ $status -ne 0 ]; then echo "radiosity-sandbox exited with $status"; exit 1; fi
"$screenshot_check" "$out/shot.png" "$out/shot.json" --expect-pipelines 1 --expect-view scene \
  --expect-view convergence --expect-view study || exit 1
"$accuracy_check" "$out/shot.png" "$out/shot.json" || exit 1

# Run 0 of the study is uniform:max_edge=0.2 (the first --mesher); the layout is the same in the
# run with the mouse (same window, same study). Clicked twice, so that a slow first frame cannot
# swallow it; the sandbox renders 300 frames once solved, then exits.
read -r x y < <("$accuracy_check" "$out/shot.png" "$out/shot.json" --print-study-point 0) \
  || { echo "the study plot draws no run 0"; exit 1; }
echo "study run 0 is drawn at ($x, $y)"
cat > "$out/with_mouse.sh" <<SCRIPT
#!/bin/bash
"$sandbox" $(printf '%q ' "${common[@]}") --frames 300 --screenshot "$out/clicked.png" &
app=\$!
"$input" wait-window "radiosity sandbox" 60 sleep 2 click $x $y sleep 1 click $x $y move 1270 5 || { kill \$app; exit 1; }
wait \$app
SCRIPT
chmod +x "$out/with_mouse.sh"
run_retrying_lsan_tracer "$out/mouse.log" xvfb-run -a "${screen[@]}" "$out/with_mouse.sh"
if [ $status -ne 0 ]; then echo "the run with the mouse failed"; exit 1; fi
exec "$accuracy_check" "$out/clicked.png" "$out/clicked.json" --expect-study-run 0 --expect-mesher uniform:max_edge=0.2
