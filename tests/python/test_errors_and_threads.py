"""Errors carry the command line's file/key/value message; a Rust panic is a Python exception;
the GIL is released while simulate runs; simulate_many runs in parallel with progress."""

import importlib.resources
import threading
import tomllib

import pytest

import nncontrol as nc
import nncontrol._nncontrol as core
from conftest import EX431, SCENARIOS


def ex431():
    return tomllib.loads(EX431.read_text())


def test_config_error_names_file_key_and_value():
    d = ex431()
    d["run"]["period"] = -0.001
    with pytest.raises(nc.ConfigError) as e:
        nc.simulate(d)
    err = e.value
    assert isinstance(err, ValueError)
    assert (err.file, err.key, err.value) == ("<dict>", "run.period", "-0.001") and err.reason
    assert str(err).startswith("invalid value in <dict>: `run.period` = -0.001")


def test_config_error_of_a_file_is_the_command_line_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(EX431.read_text().replace("[run]", "[run]\nbogus_key = 1", 1))
    with pytest.raises(nc.ConfigError) as e:
        nc.simulate(bad)
    assert e.value.file == str(bad) and "bogus_key" in str(e.value)
    with pytest.raises(nc.ConfigError, match="cannot read scenario file"):
        nc.Controller.from_scenario(tmp_path / "missing.toml")
    with pytest.raises(nc.ConfigError) as e:
        nc.simulate(EX431, duration=-1.0)
    assert e.value.key == "duration"


def test_dict_values_must_be_toml_values():
    d = ex431()
    d["run"]["duration"] = None
    with pytest.raises(TypeError, match="run.duration"):
        nc.simulate(d)
    d["run"]["duration"] = float("nan")
    with pytest.raises(nc.ConfigError, match="run.duration"):
        nc.simulate(d)
    with pytest.raises(TypeError, match="path, a TOML string or a dict"):
        nc.simulate(42)


def test_simulate_many_reports_which_scenario_is_bad():
    d = ex431()
    d["run"]["duration"] = -2.0
    with pytest.raises(nc.ConfigError) as e:
        nc.simulate_many([EX431, d], progress=False)
    assert e.value.index == 1
    with pytest.raises(ValueError):
        nc.simulate_many([EX431], workers=0)


def test_a_rust_panic_becomes_an_exception():
    core._panic_next("simulate")
    with pytest.raises(nc.InternalError, match="deliberate panic"):
        nc.simulate(EX431, duration=0.01)
    assert nc.simulate(EX431, duration=0.01).ended == "completed"

    ctrl = nc.Controller.from_scenario(EX431)
    core._panic_next("control")
    with pytest.raises(nc.InternalError, match="deliberate panic") as e:
        ctrl.control(0.0, [0.0] * 4)
    assert isinstance(e.value, RuntimeError)
    # the controller is left in an unknown state: refused from now on
    with pytest.raises(nc.InternalError, match="panicked earlier"):
        ctrl.control(0.0, [0.0] * 4)
    assert nc.Controller.from_scenario(EX431).control(0.0, [0.0] * 4).shape == (2,)


def test_the_gil_is_released_while_simulate_runs():
    done = []
    worker = threading.Thread(target=lambda: done.append(nc.simulate(EX431, duration=20.0)))
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1
    worker.join()
    assert done and done[0].ended == "completed"
    # With the GIL held for the whole run this loop could not have run meanwhile.
    assert ticks > 10_000, ticks


def test_simulate_many_parallel_equals_serial_with_progress():
    d = ex431()
    variants = []
    for kv in (5.0, 10.0, 20.0, 40.0):
        v = ex431()
        v["controller"]["kv"] = kv
        variants.append(v)
    seen = []
    par = nc.simulate_many(variants, workers=2, duration=1.0, progress=seen.append)
    ser = [nc.simulate(v, duration=1.0) for v in variants]
    assert [r.summary for r in par] == [r.summary for r in ser]
    assert seen and seen[-1] == len(variants) and seen == sorted(seen)
    assert len({r.trajectory_digest for r in par}) == len(variants)
    assert d == ex431()  # the dicts are not changed


def test_simulate_many_raise_mode_and_empty():
    naive = [s for s in SCENARIOS if s.stem == "ex5_1_1_force_position_naive"]
    runs = nc.simulate_many([EX431] + naive, duration=1.0, progress=False)
    assert runs[0].diverged is None and runs[1].diverged is not None
    with pytest.raises(nc.Diverged):
        nc.simulate_many(naive, progress=False, on_diverged="raise")
    assert nc.simulate_many([], progress=False) == []


def test_package_ships_stubs_and_py_typed():
    files = {p.name for p in importlib.resources.files("nncontrol").iterdir()}
    assert {"py.typed", "__init__.pyi", "_nncontrol.pyi"} <= files


def test_ctrl_c_stops_a_long_run_promptly():
    import _thread
    import signal
    import time

    # Python's own SIGINT handler, whatever this process inherited: a shell that starts a job
    # in the background without job control (`cmd &` in a script, nohup) hands it SIGINT
    # ignored, and then interrupt_main() does nothing at all.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer = threading.Timer(0.3, _thread.interrupt_main)
        timer.start()
        t0 = time.perf_counter()
        with pytest.raises(KeyboardInterrupt):
            nc.simulate(EX431, duration=20000.0)  # ~10 s of work if it were not stopped
        timer.join()
        assert time.perf_counter() - t0 < 5.0
    finally:
        signal.signal(signal.SIGINT, previous)
