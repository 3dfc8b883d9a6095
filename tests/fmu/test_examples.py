"""The Python examples under fmi-wrapper/examples/python run as they stand (short runs)."""

import re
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


def test_weights_snapshot_example_continues_bit_for_bit_in_a_new_process(tmp_path):
    out = run("weights_snapshot.py", "--duration", "1", "--out", str(tmp_path))
    assert "continued run equals the uninterrupted run bit for bit: True (1000 steps" in out, out
    assert "learned weights carried over (|W|, |V| equal to the snapshot's bit for bit): True" in out, out
    assert "a corrupted blob (one bit flipped) is refused: True" in out, out
    assert "the controller's blob offered to the plant FMU is refused: True" in out, out
    blob = (tmp_path / "controller.fmustate").read_bytes()
    assert blob[:8] == b"FMIWSTAT" and (tmp_path / "plant.fmustate").is_file()


def test_generic_closed_loop_example_runs():
    out = run("generic_closed_loop.py", "--duration", "0.2")
    values = dict(kv.split(" = ") for kv in out.split(": ", 1)[1].strip().split(", "))
    assert list(values)[:2] == ["q1", "q2"] and all(abs(float(v)) < 1e3 for v in values.values()), out


def test_ssp_example_runs():
    out = run("ssp_closed_loop.py", "--duration", "6")
    rows, err = out.split(" rows; ")[0], float(out.split("second half: ")[1].split(" rad")[0])
    # fmpy adds up the time, so it may take one step more; Ex 4.3.1 tracks within 0.05 rad by 3 s
    assert int(rows) in (6000, 6001) and err < 0.05, out


REGION = re.compile(r"^# \[readme: ([\w-]+)\]\n(.*?)^# \[/readme: \1\]\n", re.S | re.M)


def test_readme_python_snippets_are_exact_excerpts_of_the_examples():
    """Every ```python block of the README is a marked region (`# [readme: NAME]` …
    `# [/readme: NAME]`) of an example run above, and every marked region is in the README: the
    snippets cannot drift from code that runs."""
    regions = {}
    for f in sorted(EXAMPLES.glob("*.py")):
        for m in REGION.finditer(f.read_text()):
            assert m.group(1) not in regions, f"region {m.group(1)} twice"
            regions[m.group(1)] = (f.name, m.group(2))
    assert {"fmi2", "fmi3", "snapshot"} <= set(regions), regions.keys()
    blocks = re.findall(r"^```python\n(.*?)^```\n", (ROOT / "README.md").read_text(), re.S | re.M)
    assert blocks
    for b in blocks:
        assert b in [text for _, text in regions.values()], f"README snippet is no example's marked region:\n{b}"
    for name, (f, text) in regions.items():
        assert text in blocks, f"{f}: region {name} is not in the README"


def test_readme_summary_json_excerpt_is_what_simulate_writes(tmp_path):
    """The README's summary.json excerpt (the `outputs` key and the per-output arrays) is the
    start of what `plant-service simulate` of Ex 5.1.1 writes today."""
    readme = (ROOT / "README.md").read_text()
    excerpt = re.search(r"^  ```json\n(.*?)^  ```\n", readme, re.S | re.M).group(1)
    # the block is indented by the list item's two spaces, as the file's top-level keys are
    exe = FMU_DIR.parent / "release" / "plant-service"
    subprocess.run([str(exe), "simulate", str(ROOT / "scenarios" / "ex5_1_1_force_position.toml"),
                    "--out", str(tmp_path)], check=True, capture_output=True)
    assert excerpt in (tmp_path / "summary.json").read_text(), excerpt
