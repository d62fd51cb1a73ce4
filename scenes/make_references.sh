#!/usr/bin/env bash
# Writes reference.json beside every scene of scenes/ (and scenes/hard/) with the settings the
# shipped files were made with: `radiosity reference` (path tracing on Embree, seed 1; the same
# file on any thread count). Run from the repository root after building:
#   scenes/make_references.sh [build/bin/radiosity]
set -euo pipefail
RADIOSITY=${1:-build/bin/radiosity}
# The Cornell box: surfaces to 0.1% relative standard error, probes to about 0.2%.
"$RADIOSITY" reference scenes/cornell_box/cornell_box.json --force \
  --paths-per-probe 262144 --target-error 0.001 --max-paths 67108864
for s in cornell_box_empty cube_room furnace_cube parallel_squares perpendicular_squares shadow_plates square_shadow; do
  "$RADIOSITY" reference scenes/$s/$s.json --force --paths-per-probe 65536 --target-error 0.001 --max-paths 16777216
done
# The real scenes (Blender exports of 6,324 and 16,727 triangles, lit from their scene files):
# the default settings, which keep the time to minutes.
for s in teapot_box lucy_box; do
  "$RADIOSITY" reference scenes/$s/$s.json --force
done
# The hard cases: smaller budgets (the furnaces' values are analytic, the tracer only checks closure).
for f in scenes/hard/*.json; do
  case $f in *.reference.json) continue ;; esac  # the references themselves
  case $(basename "$f") in
    furnace_rho_09*) args="--paths-per-probe 256 --min-paths 4096 --max-paths 4096" ;;
    *) args="--paths-per-probe 16384 --target-error 0.003 --max-paths 4194304" ;;
  esac
  "$RADIOSITY" reference "$f" --force --out "${f%.json}.reference.json" $args
done
