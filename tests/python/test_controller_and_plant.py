"""nc.Controller and nc.Plant stepped from a Python loop: the same trajectory as simulate, bit
for bit, and the same saved states."""

import struct

import numpy as np
import pytest

import nncontrol as nc
from conftest import EX431, ROOT


def python_loop(ctrl, plant, steps, h, k0=0):
    """The sampled-data contract (docs/semantics.md), as run_in_process does it."""
    xs, us = [], []
    for k in range(k0, k0 + steps + 1):
        t = k * h
        x = plant.state
        u = ctrl.control(t, x)
        xs.append(x)
        us.append(u)
        if k < k0 + steps:
            ctrl.advance(h)
            plant.step(u, h, t)
    return np.array(xs), np.array(us)


@pytest.mark.parametrize("scenario", ["ex4_3_1_two_layer_nn", "arm6_two_layer_nn", "ex5_4_1_rled_backstepping_nn",
                                      "ex6_3_1_van_der_pol", "ex7_2_2_one_layer"])
def test_python_loop_equals_simulate_bit_for_bit(scenario):
    path = ROOT / "scenarios" / f"{scenario}.toml"
    # 500 periods of each
    period = nc.simulate(path, duration=None).summary["period_s"]
    run = nc.simulate(path, duration=500 * period)
    h = run.summary["period_s"]
    ctrl, plant = nc.Controller.from_scenario(path), nc.Plant.from_scenario(path)
    assert ctrl.state_names == run.state_names == plant.state_names
    xs, us = python_loop(ctrl, plant, run.summary["steps"], h)
    assert np.array_equal(xs, run.x) and np.array_equal(us, run.u)


def test_saved_state_continues_bit_for_bit_and_is_the_process_encoding():
    h = 1e-3
    a_ctrl, a_plant = nc.Controller.from_scenario(EX431), nc.Plant.from_scenario(EX431)
    python_loop(a_ctrl, a_plant, 300, h)
    blob, plant_blob = a_ctrl.save_state(), a_plant.save_state()
    want_x, want_u = python_loop(a_ctrl, a_plant, 300, h, k0=300)

    b_ctrl, b_plant = nc.Controller.from_scenario(EX431), nc.Plant.from_scenario(EX431)
    b_ctrl.restore_state(blob)
    b_plant.restore_state(plant_blob)
    x, u = python_loop(b_ctrl, b_plant, 300, h, k0=300)
    assert np.array_equal(x, want_x) and np.array_equal(u, want_u)

    # bincode of SavedState { kind: String, version: u32, data: Vec<u8> }, as inside controller_state.bin
    (n,) = struct.unpack_from("<Q", blob, 0)
    assert blob[8:8 + n].decode() == a_ctrl.kind == "two_layer_nn"
    (version, m) = struct.unpack_from("<IQ", blob, 8 + n)
    assert version == 1 and len(blob) == 8 + n + 4 + 8 + m


def test_bad_saved_states_are_refused_and_change_nothing():
    ctrl, plant = nc.Controller.from_scenario(EX431), nc.Plant.from_scenario(EX431)
    before = ctrl.save_state()
    flipped = bytearray(before)
    flipped[-1] ^= 0xFF
    for bad in (b"", before[:-3], before + b"\0", plant.save_state()):
        with pytest.raises(nc.StateError):
            ctrl.restore_state(bad)
    with pytest.raises(nc.StateError):
        plant.restore_state(before)
    assert ctrl.save_state() == before
    nan_state = bytearray(plant.save_state())
    nan_state[-8:] = struct.pack("<d", float("nan"))
    with pytest.raises(nc.StateError, match="non-finite"):
        plant.restore_state(bytes(nan_state))


def test_non_finite_and_malformed_input_is_refused():
    ctrl, plant = nc.Controller.from_scenario(EX431), nc.Plant.from_scenario(EX431)
    x = np.zeros(4)
    for t, xv, match in [(float("nan"), x, "t = NaN"), (0.0, [0, float("inf"), 0, 0], r"x\[1\] \(q2\)"),
                         (0.0, np.zeros(3), "3 values, 4 expected")]:
        with pytest.raises(nc.InputError, match=match):
            ctrl.control(t, xv)
    with pytest.raises(TypeError):
        ctrl.control(0.0, "abcd")
    for h in (0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(nc.InputError):
            ctrl.advance(h)
        with pytest.raises(nc.InputError):
            plant.step([0.0, 0.0], h)
    with pytest.raises(nc.InputError, match=r"u\[0\] \(tau1\)"):
        plant.step([float("nan"), 0.0], 1e-3)
    assert isinstance(nc.InputError("x"), ValueError)
    # A list, a strided view and an out= array all work and agree.
    u1 = ctrl.control(0.0, [0.1, 0.2, 0.0, 0.0])
    u2 = nc.Controller.from_scenario(EX431).control(0.0, np.array([0.1, 9, 0.2, 9, 0, 9, 0, 9])[::2])
    out = np.empty(2)
    u3 = nc.Controller.from_scenario(EX431).control(0.0, np.array([0.1, 0.2, 0.0, 0.0]), out)
    assert u3 is out and np.array_equal(u1, u2) and np.array_equal(u1, u3)
    with pytest.raises(nc.InputError, match="out has 3 values"):
        ctrl.control(0.0, x, np.empty(3))


def test_plant_step_to_infinity_raises_diverged():
    plant = nc.Plant.from_scenario(EX431)
    with pytest.raises(nc.Diverged) as e:
        for _ in range(100):
            plant.step([1e300, 1e300], 1e-3)
    assert e.value.signal.startswith("plant state ") and e.value.k is None and np.isfinite(e.value.t)


def test_plant_clock():
    plant = nc.Plant.from_scenario(EX431)
    assert plant.t == 0.0
    plant.step([0.0, 0.0], 0.25)
    assert plant.t == 0.25
    plant.t = 2.0
    plant.step([0.0, 0.0], 0.5)
    assert plant.t == 2.5 and plant.outputs.shape == (2,)
    with pytest.raises(nc.InputError):
        plant.t = float("nan")


def test_help_and_names():
    doc = nc.Controller.__doc__
    assert "from_scenario" in doc and "save_state" in doc and "Diverged" in doc
    assert "control" in dir(nc.Controller) and nc.Controller.control.__doc__.startswith("u_k")
    assert nc.Controller.control.__text_signature__ == "($self, t, x, out=None)"
    ctrl = nc.Controller.from_scenario(EX431)
    assert "two_layer_nn" in repr(ctrl) and ctrl.input_names == ["tau1", "tau2"]
    assert ctrl.controller_state.shape == (len(ctrl.controller_state_names),)
    assert ctrl.r_norm == 0.0 or np.isfinite(ctrl.r_norm)
