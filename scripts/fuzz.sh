#!/usr/bin/env bash
# Builds the `fuzz` preset (clang, libFuzzer, ASan + UBSan) and fuzzes the
# config loader and validator for a fixed time (default 60 s) on a copy of
# the seed corpus (tests/fuzz/corpus/ plus the checked-in regressions), so
# the checked-in corpus never grows. Exits non-zero on any finding; a
# crashing input is kept under build/fuzz/findings/ and printed as hex.
#   scripts/fuzz.sh [seconds]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$(nproc)"

fuzzer=build/fuzz/tests/fuzz/fuzz_config
findings=build/fuzz/findings
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rm -rf "$findings"
mkdir -p "$work/corpus" "$findings"
cp tests/fuzz/corpus/* "$work/corpus/"
if compgen -G "tests/fuzz/regressions/*" >/dev/null; then cp tests/fuzz/regressions/* "$work/corpus/"; fi

# Leaks are findings too; UBSan already aborts (-fno-sanitize-recover=all).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
set +e
"$fuzzer" "$work/corpus" -dict=tests/fuzz/config.dict -max_total_time="$seconds" -timeout=5 \
  -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 -artifact_prefix="$findings/" 2>"$work/log"
rc=$?
set -e

execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/log" | tail -n1)
grep -E '^#[0-9]+[[:space:]]+(INITED|DONE)' "$work/log" | tail -n2 || true
echo "fuzz_config: ${execs:-?} executions in ${seconds} s, exit code $rc"
if [[ $rc -ne 0 ]]; then
  echo "fuzz_config: FINDING (last 60 lines of the log follow)" >&2
  tail -n 60 "$work/log" >&2
  for f in "$findings"/*; do
    [[ -f $f ]] || continue
    echo "--- input $f:" >&2
    od -A d -c "$f" | head -n 40 >&2
  done
  exit 1
fi
