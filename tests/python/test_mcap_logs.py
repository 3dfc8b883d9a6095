"""The MCAP logs (`--mcap FILE`) of a simulate run and of a two-process run, read by the standard
`mcap` reader: one /trajectory and one /controller message per trajectory.csv row, stamped t_k,
every column the same bits as the CSV; a two-process run's /latency messages are latency.csv's
rows."""

import csv
import json
import os
import subprocess

from conftest import EX431, PLANT_SERVICE, read_mcap


def assert_matches_csv(topics, csv_path):
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    trajectory, controller = topics["/trajectory"], topics["/controller"]
    assert len(trajectory) == len(rows), "one /trajectory message per CSV row"
    assert len(controller) == len(rows), "one /controller message per CSV row"
    for row, (t_ns, traj), (c_ns, ctrl) in zip(rows, trajectory, controller):
        assert t_ns == c_ns
        assert t_ns == round(float(row[0]) * 1e9)
        assert traj["k"] == ctrl["k"]
        for name, text in zip(header, row):
            got = traj[name] if name in traj else ctrl.get(name, "missing")
            assert got != "missing", f"column {name} missing from the MCAP messages"
            value = float(text)
            if got is None:
                # JSON has no NaN: a value not yet known (realtime's first ||r||) is null
                assert value != value or abs(value) == float("inf"), (name, text)
            else:
                # Python's float parses both shortest round-trip texts: equal means same bits
                assert float(got) == value, f"k {traj['k']} column {name}: {got} vs CSV {text}"


def run(args, tmp_path):
    assert PLANT_SERVICE.is_file(), f"{PLANT_SERVICE} is missing (the workspace build makes it)"
    r = subprocess.run([str(PLANT_SERVICE), *args], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "RUST_LOG": "warn"})
    assert r.returncode == 0, r.stderr
    return json.loads((tmp_path / "out" / "summary.json").read_text())


def test_a_simulate_logs_every_trajectory_csv_row_bit_for_bit(tmp_path):
    log = tmp_path / "run.mcap"
    # decimated (every 7th sample and the last), with a controller state (W_norm, V_norm)
    run(["simulate", "--duration", "1", "--record-every", "7", "--mcap", str(log), str(EX431),
         "--out", str(tmp_path / "out")], tmp_path)
    topics = read_mcap(log)
    assert_matches_csv(topics, tmp_path / "out" / "trajectory.csv")
    assert len(topics["/trajectory"]) == 1000 // 7 + 2
    assert "/latency" not in topics, "no latency channel in process"
    assert "W_norm" in topics["/controller"][0][1]


def test_a_two_process_run_logs_the_trajectory_and_every_latency_row(tmp_path):
    log = tmp_path / "run.mcap"
    summary = run(["launch", str(EX431), "--run-id", f"mcap-logs-{os.getpid()}", "--mode",
                   "realtime", "--wait", "event", "--duration", "1", "--peer-timeout", "2",
                   "--mcap", str(log), "--out", str(tmp_path / "out")], tmp_path)
    assert summary["ended"] == "completed", summary["ended"]
    topics = read_mcap(log)
    assert_matches_csv(topics, tmp_path / "out" / "trajectory.csv")
    with open(tmp_path / "out" / "latency.csv") as f:
        rows = f.read().splitlines()[1:]
    latency = topics["/latency"]
    assert len(latency) == len(rows) > 900
    field = lambda v: "" if v is None else str(v)
    for (_, m), row in zip(latency, rows):
        assert f"{m['k']},{field(m['rtt_ns'])},{field(m['compute_ns'])},{m['lateness_ns']}" == row
