#!/bin/bash
# One gui test of radiosity-sandbox: run it headless under Xvfb in scripted mode, then
# check its screenshot with sandbox-screenshot-check.
#   run_gui_case.sh SANDBOX CHECKER OUTDIR [sandbox args...] -- [checker args...]
# The sandbox gets --screenshot OUTDIR/shot.png --export OUTDIR/export; in the checker's
# arguments @OUT@ stands for OUTDIR.
set -u
sandbox=$1 checker=$2 out=$3
shift 3
sandbox_args=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do sandbox_args+=("$1"); shift; done
[ $# -gt 0 ] && shift
check_args=()
for a in "$@"; do check_args+=("${a//@OUT@/$out}"); done
rm -rf "$out" && mkdir -p "$out"
. "$(dirname "$0")/lsan_retry.sh"  # run_retrying_lsan_tracer
run_retrying_lsan_tracer "$out/sandbox.log" xvfb-run -a -s "-screen 0 1920x1080x24" "$sandbox" "${sandbox_args[@]}" \
  --screenshot "$out/shot.png" --export "$out/export" --timeout 240
if [ $status -ne 0 ]; then echo "radiosity-sandbox exited with $status"; exit 1; fi
exec "$checker" "$out/shot.png" "$out/shot.json" "${check_args[@]}"
