#!/bin/bash
# Closing the sandbox while a lesson's steps are measured (gui test): the lesson panel cancels its
# runner (RunnerOptions::cancel) instead of waiting for the step to end. Lesson 08 walked to its
# last step takes about 12 s of measuring on 2 cores (minutes under ASan); --timeout ends the
# script mid-measurement, and the sandbox must be gone within a few seconds of it (the measured
# figure is printed). Exit status 2 is the timeout's.
#   run_gui_lesson_cancel.sh SANDBOX SOURCE_DIR OUTDIR
set -u
sandbox=$1 source=$2 out=$3
rm -rf "$out" && mkdir -p "$out"
. "$(dirname "$0")/lsan_retry.sh"  # run_retrying_lsan_tracer
timeout_s=5
start=$(date +%s.%N)
run_retrying_lsan_tracer "$out/log.txt" xvfb-run -a -s "-screen 0 1280x800x24" "$sandbox" \
    --lesson "$source/lessons/08_form_factor_cost" --lesson-step 4 --frames 2 --timeout $timeout_s
seconds=$(echo "$(date +%s.%N) - $start" | bc)
echo "exit status $status after $seconds s (timeout $timeout_s s)"
[ $status -eq 2 ] || { echo "FAIL: expected exit status 2 (timed out)"; exit 1; }
grep -q "timed out after $timeout_s s" "$out/log.txt" || { echo "FAIL: no timeout message"; exit 1; }
# Startup (Xvfb, GL) before the timeout's clock starts, and the exit after it: 7 s in all at most
# (measured: 2.2 s in release; the lesson measures for about 12 s in all headless, so without the cancel it would run on for about 7 s).
if [ "$(echo "$seconds > $timeout_s + 7" | bc)" -eq 1 ]; then
    echo "FAIL: the sandbox took $seconds s; the measurement was not cancelled at the timeout"; exit 1
fi
echo "PASS: closed mid-measurement in $seconds s"
