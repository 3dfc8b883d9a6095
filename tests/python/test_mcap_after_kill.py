"""An MCAP log whose writer is killed (kill -9) mid-run is read by the standard `mcap` reader
(make_reader(...).iter_messages(), the indexed reader for a file on disk) up to the last flushed
message: every message it yields is the trajectory.csv row of its sample, bit for bit, and at
most the writer's flush size (8 KiB of messages) is missing behind the rows trajectory.csv got."""

import csv
import os
import signal
import subprocess
import time

from mcap.reader import make_reader

from conftest import EX431, PLANT_SERVICE, read_mcap

FLUSH_BYTES = 8 * 1024


def test_a_killed_writers_mcap_reads_up_to_the_last_flush(tmp_path):
    assert PLANT_SERVICE.is_file(), f"{PLANT_SERVICE} is missing (the workspace build makes it)"
    log = tmp_path / "run.mcap"
    proc = subprocess.Popen(
        [str(PLANT_SERVICE), "simulate", str(EX431), "--duration", "3600", "--out",
         str(tmp_path / "out"), "--mcap", str(log)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        # 600 kB: some 1,300 samples written before the kill (the check below wants > 1000)
        while time.monotonic() < deadline and (not log.exists() or log.stat().st_size < 600_000):
            assert proc.poll() is None, "the run ended before it was killed"
            time.sleep(0.01)
        assert log.stat().st_size >= 600_000, "the MCAP log did not grow"
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL

    topics = read_mcap(log)
    trajectory = [m for _, m in topics.get("/trajectory", [])]
    controller = [m for _, m in topics.get("/controller", [])]
    assert len(trajectory) > 1000, len(trajectory)
    assert [m["k"] for m in trajectory] == list(range(len(trajectory)))
    assert [m["k"] for m in controller] == list(range(len(controller)))
    assert len(trajectory) - len(controller) in (0, 1)

    with open(tmp_path / "out" / "trajectory.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    rows = [r for r in rows if len(r) == len(header)][:-1]  # the last row may be cut
    # the same samples, the same bits (Python's float parses Rust's shortest round-trip text)
    for m, row in zip(trajectory, rows):
        for name, text in zip(header, row):
            if name in m:
                assert m[name] == float(text), (m["k"], name)
    # what a kill loses is at most one flush of messages behind what reached trajectory.csv
    sample_bytes = log.stat().st_size / max(len(trajectory), 1)
    allowed = int(FLUSH_BYTES / sample_bytes) + 2
    assert len(trajectory) >= len(rows) - allowed, (len(trajectory), len(rows), allowed)


def test_a_completed_mcap_has_its_summary_for_the_indexed_reader(tmp_path):
    log = tmp_path / "run.mcap"
    r = subprocess.run([str(PLANT_SERVICE), "simulate", str(EX431), "--duration", "2", "--out",
                        str(tmp_path / "out"), "--mcap", str(log)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with open(log, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        topics = sorted(c.topic for c in summary.channels.values())
        assert topics == ["/controller", "/trajectory"]
        assert sorted(s.name for s in summary.schemas.values()) == [
            "nncontrol.ControllerState", "nncontrol.Trajectory"]
        stats = summary.statistics
        messages = list(reader.iter_messages())
        assert stats.message_count == len(messages) == 2 * 2001
        assert stats.message_start_time == 0 and stats.message_end_time == 2_000_000_000
        assert stats.channel_message_counts == {0: 2001, 1: 2001}
        [run] = list(reader.iter_metadata())
        assert run.name == "run" and run.metadata["scenario"] == "ex4_3_1_two_layer_nn"
    with open(log, "rb") as f:
        assert f.read()[-8:] == b"\x89MCAP0\r\n"
