# Sourced by the gui test scripts. LeakSanitizer's tracer sometimes crashes at the sandbox's exit
# ("Tracer caught signal 11 ... LeakSanitizer has encountered a fatal error": its stop-the-world
# thread dies among Mesa's and TBB's threads), which is no finding about our code: the leak check
# could not run. Such a run is made once more; any other failure, a leak report included, stands.
#   run_retrying_lsan_tracer LOG COMMAND...   runs it (output into LOG, then shown), sets $status.
run_retrying_lsan_tracer() {
  local log=$1; shift
  for attempt in 1 2; do
    "$@" > "$log" 2>&1
    status=$?
    cat "$log"
    if [ $status -ne 0 ] && [ $attempt -eq 1 ] && grep -q "LeakSanitizer has encountered a fatal error" "$log"; then
      echo "LeakSanitizer's tracer crashed (not a finding); running once more"
      continue
    fi
    break
  done
}
