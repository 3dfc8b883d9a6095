"""nc.simulate / nc.simulate_many give the very summary (trajectory_digest included) of the Rust
`plant-service simulate`, for every scenario in scenarios/."""

import tomllib

import numpy as np
import pytest

import nncontrol as nc
from conftest import EX431, SCENARIOS, ROOT, rust_simulate, without_files


@pytest.fixture(scope="module")
def python_runs():
    # All scenarios at once, on two threads: also the parallel path.
    runs = nc.simulate_many(SCENARIOS, workers=2, progress=False)
    return {s.stem: r for s, r in zip(SCENARIOS, runs)}


def test_there_are_scenarios():
    assert len(SCENARIOS) >= 50


@pytest.mark.parametrize("stem", [s.stem for s in SCENARIOS])
def test_summary_equals_plant_service_simulate(stem, python_runs, rust_summaries):
    run, rust = python_runs[stem], rust_summaries[stem]
    assert run.summary["trajectory_digest"] == rust["trajectory_digest"]
    assert without_files(run.summary) == without_files(rust)
    assert run.summary["files"] == {}
    assert len(run.t) == rust["samples"]


def test_simulate_equals_simulate_many(python_runs):
    run = nc.simulate(EX431)
    assert run.summary == python_runs[EX431.stem].summary
    assert np.array_equal(run.x, python_runs[EX431.stem].x)


def test_dict_and_toml_string_give_the_same_run(python_runs):
    text = EX431.read_text()
    by_text = nc.simulate(text)
    by_dict = nc.simulate(tomllib.loads(text))
    want = python_runs[EX431.stem].summary["trajectory_digest"]
    assert by_text.trajectory_digest == want and by_dict.trajectory_digest == want
    # The name comes from the text's `name` or "scenario" (there is no file stem).
    assert by_dict.summary["scenario"] == tomllib.loads(text).get("name", "scenario")


def test_overrides_match_the_command_line_flags(tmp_path):
    run = nc.simulate(EX431, duration=0.5, period=0.002)
    rust = rust_simulate(EX431, tmp_path, "--duration", "0.5", "--period", "0.002")
    assert without_files(run.summary) == without_files(rust)
    assert run.summary["steps"] == 250


def test_out_writes_the_command_line_outputs(tmp_path):
    run = nc.simulate(EX431, duration=0.2, out=tmp_path)
    for f in ("trajectory.csv", "summary.json", "tracking.png", "controller_state.bin"):
        assert (tmp_path / f).is_file(), f
    rows = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert len(rows) == 1 + len(run.t)
    assert run.summary["files"] == {"trajectory.csv": "written", "tracking.png": "written",
                                    "controller_state.bin": "written"}


def test_diverged_run_raises_with_t_signal_and_the_samples_before(rust_summaries):
    s = ROOT / "scenarios" / "ex5_1_1_force_position_naive.toml"
    rust = rust_summaries[s.stem]
    assert rust["ended"].startswith("diverged at t = ")
    with pytest.raises(nc.Diverged) as e:
        nc.simulate(s)
    err = e.value
    assert isinstance(err, ArithmeticError) and isinstance(err, nc.NncontrolError)
    assert str(err) == rust["ended"]
    assert f"{err.signal} = " in rust["ended"] and err.t == pytest.approx(float(rust["ended"].split()[4][:-1]))
    assert not np.isfinite(err.value)
    assert err.k == rust["samples"] == len(err.run.t)
    assert without_files(err.run.summary) == without_files(rust)
    # on_diverged="return" hands the run back
    run = nc.simulate(s, on_diverged="return")
    assert run.diverged is not None and without_files(run.summary) == without_files(rust)


@pytest.mark.parametrize("stem", [s.stem for s in SCENARIOS])
def test_controller_and_plant_of_every_scenario_give_its_first_samples(stem, python_runs):
    """Every scenario's controller and plant (any kind, any state length) from Python: the
    first two samples of the run."""
    path = ROOT / "scenarios" / f"{stem}.toml"
    run = python_runs[stem]
    ctrl, plant = nc.Controller.from_scenario(path), nc.Plant.from_scenario(path)
    assert ctrl.state_names == plant.state_names == run.state_names
    assert ctrl.input_names == plant.input_names == run.input_names
    h = run.summary["period_s"]
    for k in range(2):
        x = plant.state
        u = ctrl.control(k * h, x)
        assert np.array_equal(x, run.x[k]) and np.array_equal(u, run.u[k])
        ctrl.advance(h)
        plant.step(u, h, k * h)
