"""The tables of tests/bench/loop-figures.sh, from the reports it left in OUT_DIR (Markdown on
stdout): one machine per run, its CPU model, kernel, load and stall probe first.

usage: python3 tests/bench/loop_figures_table.py OUT_DIR
"""

import json
import re
import sys
from pathlib import Path


def load(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def us(ns):
    return "-" if ns is None else f"{ns / 1e3:.1f} µs"


def spread(s, fmt="{:.2f}×"):
    if not s or s.get("median") is None:
        return "-"
    return f"{fmt.format(s['median'])} [{fmt.format(s['min'])}–{fmt.format(s['max'])}]"


def main(out):
    out = Path(out)
    m = dict(
        line.split("=", 1)
        for line in (out / "machine.txt").read_text().splitlines()
        if "=" in line
    )
    lat = load(out / "latency" / "report.json") or {}
    probe = (lat.get("machine") or {}).get("stall_probe") or {}
    print(f"### {m.get('cpu_model', '?')}, {m.get('cores', '?')} cores, kernel {m.get('kernel', '?')}")
    print()
    print(
        f"{m.get('date_utc', '?')}, commit {m.get('commit', '?')}; load average (1/5/15 min) "
        f"before {m.get('load_before', '?')}, after the latency rounds "
        f"{m.get('load_after_latency', '?')}, at the end {m.get('load_after', '?')}; stall probe: a "
        f"lone busy thread stopped {probe.get('gaps_over_100us', '?')} times for > 100 µs "
        f"({probe.get('gaps_over_1ms', '?')} > 1 ms, longest {probe.get('max_gap_us', 0):.0f} µs) "
        f"in {probe.get('duration_s', '?')} s."
    )
    print()
    print(
        f"Realtime loop over iceoryx2 (`latency-report --rounds {lat.get('rounds', '?')}`, "
        f"{lat.get('duration_s', '?')} s per run; median [range] of the per-round figures):"
    )
    print()
    print(
        "| wait, period | loop rtt p50 | floor rtt p50 | loop / floor p50 (goal ≤ 1.3×) "
        "| in-loop compute p50 | law step (same rounds) | compute / law (goal ≤ 1.5×) | missed |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for s in lat.get("round_summaries", []):
        label = s["label"].replace("iceoryx2-", "")
        print(
            f"| {label} | {us(s['loop_p50_ns'].get('median'))} | {us(s['floor_p50_ns'].get('median'))} "
            f"| {spread(s['p50_over_floor'])} | {us(s['compute_p50_ns'].get('median'))} "
            f"| {s['law_step_ns'].get('median') or 0:.0f} ns | {spread(s['compute_over_law_step'])} "
            f"| {spread(s['missed_deadlines'], '{:.0f}')} |"
        )
    busy = load(out / "latency-busy" / "report.json")
    if busy:
        print()
        print("Realtime at 1 kHz beside two busy loops (`latency-report --busy-loops 2`):")
        print()
        print("| wait | ended | loop rtt p50 | p99 | missed / measured | safe-torque steps |")
        print("|---|---|---|---|---|---|")
        for c in busy.get("configs", []):
            if "error" in c:
                print(f"| {c['wait']} | failed: {c['error'].splitlines()[0]} | | | | |")
                continue
            measured = (c.get("samples") or 0) - (c.get("warmup_steps") or 0)
            print(
                f"| {c['wait']} | {c.get('ended')} | {us(c['rtt_ns']['p50'])} | {us(c['rtt_ns']['p99'])} "
                f"| {c.get('missed_deadlines')} / {measured} | {c.get('safe_torque_steps', '-')} |"
            )
    print()
    print(
        "Lockstep (`lockstep-throughput --rounds 3`, Ex 4.3.1, floor and loop alternated, each round "
        "against the faster floor around it, median [range]; goal ≥ 0.7× the floor):"
    )
    print()
    print("| transport, wait | busy loops | steps/s | floor round trips/s | steps / floor | settled rounds | simulate steps/s |")
    print("|---|---|---|---|---|---|---|")

    for name, what in [
        ("lockstep-spin", "none added"),
        ("lockstep-spin-no-csv", "none added; trajectory.csv off (`--record-every 100000`)"),
        ("lockstep-spin-yield", "none added"),
        ("lockstep-spin-yield-busy", "two busy loops"),
    ]:
        r = load(out / f"{name}.json")
        if not r:
            continue
        for t in r["transports"]:
            lo, hi = t["steps_over_floor_range"]
            ratio = spread({"median": t["steps_over_floor"], "min": lo, "max": hi})
            settled = t["steps_over_floor_settled"]
            print(
                f"| {t['transport']}, {t['wait']} | {what} | {t['steps_per_s']:,.0f} "
                f"| {t['floor_round_trips_per_s']:,.0f} | {ratio} "
                f"| {settled['n']} of {len(t['rounds'])}: {spread(settled)} "
                f"| {r['simulate_steps_per_s']:,.0f} |"
            )
    fmu = (out / "fmu_step.txt").read_text() if (out / "fmu_step.txt").exists() else ""
    ratios = re.findall(r"C ABI / bare step = ([0-9.]+)", fmu)
    with_ref = re.findall(r"C ABI / bare step \+ reference = ([0-9.]+)", fmu)
    calls = re.findall(r"per call \(fastest batches\): (.*)", fmu)
    print()
    print(
        "FMU step (`fmu_step --bench nothing`, 3 runs, median of 101 interleaved rounds each; goal ≤ 1.2×): "
        f"C ABI / bare step {', '.join(ratios) or '-'}; / bare step + reference "
        f"{', '.join(with_ref) or '-'}; per call: {calls[0] if calls else '-'}."
    )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/loop-figures")
