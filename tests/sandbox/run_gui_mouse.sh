#!/bin/bash
# The gui test of real mouse input: pointer moves and button presses sent through the X
# server to the sandbox's window under Xvfb (sandbox-x-input), not the scripted --pick.
#   run_gui_mouse.sh SANDBOX CHECKER X_INPUT OUTDIR
# 1. A scripted run writes the layout: which element is drawn nearest the middle of the
#    scene view, and at which window pixel.
# 2. The same run again, with the mouse: a click on that pixel must pick that element; a
#    drag across the view must orbit the camera (the element moves on screen) and must not
#    count as a click (the pick stays).
set -u
sandbox=$1 checker=$2 input=$3 out=$4
common=(--mesher uniform:max_edge=0.1 --form-factors exact --solver southwell:tolerance=1e-3 --width 1280 --height 800)
screen=(-s "-screen 0 1280x800x24")
rm -rf "$out" && mkdir -p "$out"
. "$(dirname "$0")/lsan_retry.sh"  # run_retrying_lsan_tracer

run_retrying_lsan_tracer "$out/layout.log" xvfb-run -a "${screen[@]}" "$sandbox" "${common[@]}" --frames 2 \
  --screenshot "$out/layout.png" --timeout 240
[ $status -eq 0 ] || { echo "layout run failed"; exit 1; }
read -r id x y < <("$checker" "$out/layout.png" "$out/layout.json" --print-central-probe) \
  || { echo "no element in the scene view"; exit 1; }
echo "element $id is drawn at ($x, $y)"

# The sandbox renders 600 frames once solved, then exits: time for the input to arrive.
# The click is repeated (each picks the same element), so that a slow first frame on a
# loaded machine cannot swallow it; then the drag.
cat > "$out/with_mouse.sh" <<SCRIPT
#!/bin/bash
"$sandbox" ${common[*]} --frames 600 --screenshot "$out/shot.png" --timeout 240 &
app=\$!
"$input" wait-window "radiosity sandbox" 60 sleep 2 click $x $y sleep 1 click $x $y sleep 1 click $x $y sleep 1 \\
  click $x $y sleep 1 \\
  drag $((x + 4)) $y $((x + 64)) $y || { kill \$app; exit 1; }
wait \$app
SCRIPT
chmod +x "$out/with_mouse.sh"
run_retrying_lsan_tracer "$out/mouse.log" xvfb-run -a "${screen[@]}" "$out/with_mouse.sh"
[ $status -eq 0 ] || { echo "the run with the mouse failed"; exit 1; }
exec "$checker" "$out/shot.png" "$out/shot.json" --expect-picked "$id" --expect-probe-moved "$id" "$x" "$y" 20 \
  --expect-view scene --expect-view form_factor_scene
