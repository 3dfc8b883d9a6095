#!/usr/bin/env bash
# Bounded fuzzing of every target: bash tests/fuzz/run.sh [SECONDS] [TARGET...]
#
# Needs the nightly toolchain and cargo-fuzz (`rustup toolchain install nightly`,
# `cargo install cargo-fuzz`): libFuzzer instrumentation is nightly-only. Stable CI never runs
# this; it replays the committed corpus instead (tests/fuzz/cases/tests/corpus_replay.rs).
#
# Each target runs SECONDS (default 60) on one job, starting from its committed seeds
# (tests/fuzz/corpus/<target>/) in a scratch copy, so the committed corpus does not grow; new
# inputs are left in tests/fuzz/target/run-corpus/<target>/ (`cargo +nightly fuzz cmin` them
# before committing any). A crash leaves its reproducer in tests/fuzz/artifacts/<target>/;
# replay it with `cargo +nightly fuzz run <target> <file>`, fix the bug, and commit the file
# under tests/fuzz/regressions/<target>/ so the stable replay keeps it fixed.
# Exit status: 0 if no target crashed, 1 otherwise.
set -uo pipefail
cd "$(dirname "$0")"
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scenario_text state_blob fmi_calls)

cargo +nightly fuzz --version >/dev/null 2>&1 ||
  { echo "run.sh: needs cargo-fuzz on the nightly toolchain (cargo install cargo-fuzz)" >&2; exit 2; }
echo "== cargo +nightly fuzz build"
cargo +nightly fuzz build 2>&1 | grep -E '^(error|warning: unused)|Finished' || true
[ "${PIPESTATUS[0]}" -eq 0 ] || { echo "run.sh: the fuzz build failed" >&2; exit 2; }

crashed=()
for t in "${targets[@]}"; do
  work=target/run-corpus/$t
  mkdir -p "$work" "artifacts/$t"
  log=target/run-corpus/$t.log
  echo "== $t: ${seconds} s"
  # -rss_limit_mb: the targets allocate little; a leak or an unbounded allocation is a finding.
  cargo +nightly fuzz run "$t" "$work" "corpus/$t" -- \
    -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 >"$log" 2>&1
  rc=$?
  grep -E '^#[0-9]+ +DONE|stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb' "$log" | sed 's/^/   /'
  echo "   corpus: $(find "$work" -type f | wc -l) inputs in the run, $(find "corpus/$t" -type f | wc -l) committed"
  if [ $rc -ne 0 ]; then
    crashed+=("$t")
    echo "   CRASH (exit $rc): $(grep -m1 -E 'panicked at|ERROR: libFuzzer|SUMMARY' "$log")"
    grep -E 'Test unit written to' "$log" | sed 's/^/   /'
  fi
done
if [ ${#crashed[@]} -gt 0 ]; then
  echo "run.sh: crashes in ${crashed[*]} (logs in tests/fuzz/target/run-corpus/)"
  exit 1
fi
echo "run.sh: no crash"
