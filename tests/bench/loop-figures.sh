#!/usr/bin/env bash
# Every figure of the real-time loop and the FMU step in one go, with the machine they were
# taken on (CPU model, kernel, cores, load average before and after, a stall probe):
#
#   bash tests/bench/loop-figures.sh [OUT_DIR] [--duration 5s] [--rounds 3]
#
# 1. latency-report --rounds N over iceoryx2 with spin, spin-yield and event at 1 kHz and
#    10 kHz: loop and bare floor alternated, the law timed in the same rounds;
# 2. the same at 1 kHz with spin-yield beside two busy loops (missed deadlines, never an abort);
# 3. lockstep-throughput with its bare floor alternated (spin and spin-yield), quiet, without
#    trajectory.csv (spin), and beside two busy loops;
# 4. fmu_step --bench nothing (C ABI / bare step, per-call costs).
#
# It writes OUT_DIR/figures.md (the tables for docs/guide/latency.md) and keeps every
# report.json. Run it on a quiet machine: the load average it records says whether it was.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=results/loop-figures
duration=5s
rounds=3
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) duration=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    -*) echo "unknown option $1 (expected --duration, --rounds)" >&2; exit 2 ;;
    *) out=$1; shift ;;
  esac
done
mkdir -p "$out"
load() { cut -d' ' -f1-3 /proc/loadavg; }

echo "building the binaries and the fmu_step bench ..." >&2
cargo build --release -q -p plant-service -p controller-service -p tests --bins
cargo bench -q -p fmi-wrapper --bench fmu_step --no-run 2>/dev/null
bin=target/release
fmu_bench=$(ls -t target/release/deps/fmu_step-* 2>/dev/null | grep -v '\.d$' | head -1)

{
  echo "date_utc=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "cpu_model=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')"
  echo "cores=$(nproc)"
  echo "kernel=$(uname -r)"
  echo "load_before=$(load)"
  echo "commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
} > "$out/machine.txt"

echo "[1/4] latency-report, $rounds alternated rounds ..." >&2
$bin/latency-report --transport iceoryx2 --wait spin,spin-yield,event --period 1ms,100us \
  --duration "$duration" --rounds "$rounds" --out "$out/latency" > "$out/latency.txt"
echo "load_after_latency=$(load)" >> "$out/machine.txt"

echo "[2/4] latency-report beside two busy loops ..." >&2
$bin/latency-report --transport iceoryx2 --wait spin-yield,spin --period 1ms \
  --duration "$duration" --rounds 1 --busy-loops 2 --out "$out/latency-busy" > "$out/latency-busy.txt"

echo "[3/4] lockstep-throughput with its floor, quiet and beside two busy loops ..." >&2
for wait in spin spin-yield; do
  $bin/lockstep-throughput --transport iceoryx2,uds --wait $wait --rounds 3 \
    --out "$out/lockstep-$wait.json" > "$out/lockstep-$wait.txt"
done
# the same loop without its trajectory stream: what writing the rows costs it
$bin/lockstep-throughput --transport iceoryx2 --wait spin --rounds 3 --record-every 100000 \
  --out "$out/lockstep-spin-no-csv.json" > "$out/lockstep-spin-no-csv.txt"
$bin/lockstep-throughput --transport iceoryx2 --wait spin-yield --rounds 3 --duration 2s \
  --busy-loops 2 --out "$out/lockstep-spin-yield-busy.json" > "$out/lockstep-spin-yield-busy.txt"

echo "[4/4] fmu_step --bench nothing ..." >&2
if [ -n "$fmu_bench" ]; then
  for i in 1 2 3; do "$fmu_bench" --bench nothing; done > "$out/fmu_step.txt" 2>&1
else
  echo "no fmu_step bench binary found" > "$out/fmu_step.txt"
fi
echo "load_after=$(load)" >> "$out/machine.txt"

python3 tests/bench/loop_figures_table.py "$out" > "$out/figures.md"
cat "$out/figures.md"
