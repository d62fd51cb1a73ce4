#!/usr/bin/env bash
# Builds the libFuzzer targets (OBJ+MTL reader, JSON scene reader, kernel-spec parser) in
# the asan preset (clang, ASan + UBSan, build-asan/) and runs each for SECONDS (default 60)
# from its seed corpus in tests/fuzz/corpus/, as the ctest tests labelled `fuzz` do in CI.
# Fails on the first crash, leak, UBSan report, timeout or out-of-memory; the reproducer
# is left in build-asan/fuzz-artifacts/, the grown corpus in build-asan/tests/fuzz/corpus/.
#
#   tests/fuzz/run_fuzzers.sh [SECONDS]
set -euo pipefail
SECONDS_EACH=${1:-60}
cd "$(dirname "$0")/../.."
start=$(date +%s)
echo "=== fuzz: build (clang, ASan + UBSan, libFuzzer)"
cmake --preset asan -DRAD_FUZZ_SECONDS="$SECONDS_EACH" > /dev/null
cmake --build --preset asan --target fuzz_obj fuzz_json fuzz_spec
echo "=== fuzz: build took $(( $(date +%s) - start )) s; each target runs $SECONDS_EACH s"
ctest --preset asan -L fuzz --output-on-failure
