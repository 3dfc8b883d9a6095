"""The Python examples under fmi-wrapper/examples/python run as they stand (short runs)."""

import subprocess
import sys

import pytest

from conftest import FMU_DIR, ROOT

EXAMPLES = ROOT / "fmi-wrapper" / "examples" / "python"


def run(script, *args):
    res = subprocess.run([sys.executable, str(EXAMPLES / script), "--fmu-dir", str(FMU_DIR), *args],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, f"{script}: {res.stdout}\n{res.stderr}"
    return res.stdout


@pytest.mark.parametrize("script", ["fmi2_closed_loop.py", "fmi3_closed_loop.py"])
def test_closed_loop_examples_run(script):
    out = run(script, "--duration", "1")
    assert "1000 steps; max |e| over the second half" in out, out


def test_container_example_runs(tmp_path):
    out = run("container.py", "--duration", "1", "--out", str(tmp_path))
    assert "1001 rows" in out and (tmp_path / "NnArmLoop.fmu").is_file(), out


def test_parameter_sweep_example_runs_and_plots(tmp_path):
    png = tmp_path / "sweep.png"
    out = run("parameter_sweep.py", "--kv", "10,40", "--hidden", "5", "--duration", "1", "--out", str(png))
    rows = [line.split() for line in out.splitlines() if line.strip() and line.split()[0].replace(".", "").isdigit()]
    assert len(rows) == 2, out
    # a stiffer Kv tracks better over the second half
    assert float(rows[1][2]) < float(rows[0][2]), out
    assert png.is_file() and png.stat().st_size > 10_000
