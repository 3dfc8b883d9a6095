"""The Python examples of the package under examples/python run as they stand (short runs)."""

import subprocess
import sys

from conftest import ROOT

EXAMPLES = ROOT / "examples" / "python"


def test_gain_sweep_runs_and_plots(tmp_path):
    png = tmp_path / "sweep.png"
    res = subprocess.run([sys.executable, str(EXAMPLES / "gain_sweep.py"), "--kv", "5,40", "--duration", "2",
                          "--workers", "2", "--out", str(png)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    rows = [line.split() for line in res.stdout.splitlines() if line.split() and line.split()[-1] == "completed"]
    assert [float(r[0]) for r in rows] == [5.0, 40.0], res.stdout
    # a stiffer Kv tracks better late in the run (rms over the second half)
    assert float(rows[1][3]) < float(rows[0][3]), res.stdout
    assert png.is_file() and png.stat().st_size > 10_000


def test_quickstart_of_the_python_guide_runs():
    """examples/python/quickstart.py holds every snippet of docs/guide/python.md (checked by
    tests/fmu/test_examples.py); it runs from the repository root as the guide says."""
    res = subprocess.run([sys.executable, str(EXAMPLES / "quickstart.py")], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    lines = res.stdout.splitlines()
    assert len(lines) == 4, res.stdout
    assert "kv 10: completed, kv 40: completed" in lines[2], res.stdout


def test_the_wire_contracts_iceoryx2_namespace_is_the_binaries():
    """examples/python/iceoryx2_namespace.py (the wire contract's Python snippet) puts a node in
    the root path and prefix `plant-service contract` reports for this user."""
    import json
    from conftest import TARGET
    contract = subprocess.run([str(TARGET / "release" / "plant-service"), "contract",
                               str(ROOT / "scenarios" / "ex4_3_1_two_layer_nn.toml")],
                              capture_output=True, text=True, timeout=60, check=True)
    want = json.loads(contract.stdout)["iceoryx2"]
    res = subprocess.run([sys.executable, str(EXAMPLES / "iceoryx2_namespace.py")], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    root_path, prefix = res.stdout.split()[-2:]
    assert (root_path, prefix) == (want["root_path"], want["prefix"]), (res.stdout, want)
