#!/bin/bash
# The sandbox's Export writes the glTF bake and the web page of each pipeline (issue 27): run a
# gui case in compare mode (run_gui_case.sh, its screenshot checked), then the Khronos glTF
# validator on export/scene.glb and export/compare_b/scene.glb (no error, no warning), and each
# scene.html holds the pipeline's frames, and figure.html both pipelines side by side.
#   run_gui_export.sh SANDBOX CHECKER OUTDIR [sandbox args...] -- [checker args...]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=$3
"$here/../sandbox/run_gui_case.sh" "$@"
for side in "" compare_b/; do
    for file in scene.glb scene.html; do
        [ -s "$out/export/$side$file" ] || { echo "FAIL  the export has no $side$file"; exit 1; }
    done
    grep -q '"name":"iteration 24"' "$out/export/${side}scene.html" || { echo "FAIL  ${side}scene.html has no frame of iteration 24"; exit 1; }
    echo "PASS  ${side}scene.glb and ${side}scene.html written, the page with the frame of iteration 24"
done
# Compare mode: figure.html holds both pipelines side by side.
for label in A B; do
    grep -q "\"label\":\"$label: " "$out/export/figure.html" || { echo "FAIL  figure.html has no side $label"; exit 1; }
done
echo "PASS  figure.html holds pipelines A and B side by side"
node "$here/../../sandbox/web/validate.js" "$out/export/scene.glb" "$out/export/compare_b/scene.glb"
