#!/usr/bin/env bash
# The extra CI checks: (a) the asan preset (ASan + UBSan, LeakSanitizer with
# tests/lsan.supp) builds and runs the whole ctest suite clean; (b) the
# config fuzzer runs for WETSILO_FUZZ_SECONDS (default 60) without a finding.
# Either failing fails the script. Prints how long each part took.
set -euo pipefail
cd "$(dirname "$0")/.."

start=$SECONDS
scripts/build.sh asan
ctest --preset asan -j "$(nproc)"
asan_s=$((SECONDS - start))
echo "ci_extra: asan build + tests passed in ${asan_s} s"

start=$SECONDS
scripts/fuzz.sh "${WETSILO_FUZZ_SECONDS:-60}"
fuzz_s=$((SECONDS - start))
echo "ci_extra: fuzz build + run passed in ${fuzz_s} s"
echo "ci_extra: all passed (asan ${asan_s} s, fuzz ${fuzz_s} s)"
