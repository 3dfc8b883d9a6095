"""Call sequences, argument checks, parameter rules, logging, several instances and repeated
load/free: errors are returned (and logged), the host process survives."""

import ctypes

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import VERSIONS, ClosedLoop, Slave

ERROR = 3
H = 0.001


def raises_error(fn, *args, status=ERROR, **kw):
    with pytest.raises(FMICallException) as e:
        fn(*args, **kw)
    assert e.value.status == status, e.value
    return e.value


@pytest.mark.parametrize("version", VERSIONS)
def test_two_loops_at_once(unzipped, version):
    """Two controller/plant pairs with different gains in one process stay independent."""
    a = ClosedLoop(version, unzipped)
    b = ClosedLoop(version, unzipped, controller_params={"Kv": 5.0})
    ra, rb = [], []
    for k in range(200):
        for loop, rows in ((a, ra), (b, rb)):
            x, tau, _ = loop.sample()
            rows.append(tau)
            loop.step(k * H, H, tau)
    alone = ClosedLoop(version, unzipped)
    ref = alone.run(199, H)
    assert np.array_equal(np.array(ra), ref[:, 5:7])
    assert not np.array_equal(np.array(ra), np.array(rb))
    for loop in (a, b, alone):
        loop.free()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", ["NnController", "TwoLinkArm"])
def test_fifty_load_instantiate_free_unload_cycles(unzipped, version, model):
    for i in range(50):
        s = Slave(version, unzipped[(version, model)], name=f"cycle{i}")
        s.init()
        if model == "NnController":
            s.set_array("q", [0.01 * i, 0.0])
            assert np.all(np.isfinite(s.get_array("tau")))
        else:
            s.set_array("tau", [1.0, 0.0])
        s.do_step(0.0, H)
        s.fmu.terminate()
        s.free()  # fmi*FreeInstance + dlclose


@pytest.mark.parametrize("version", VERSIONS)
def test_illegal_call_sequences(unzipped, version):
    s = Slave(version, unzipped[(version, "NnController")])
    f = s.fmu
    raises_error(s.do_step, 0.0, H)  # not initialized
    raises_error(f.exitInitializationMode)  # not in initialization mode
    raises_error(f.terminate)
    if version == 2:
        raises_error(f.getReal, [s.vrs("tau")[0]])  # FMI 2.0: no get in Instantiated
    else:
        assert f.getFloat64([s.vr("Kv")]) == [20.0]  # FMI 3.0: start values may be read
    s.init()
    if version == 2:
        raises_error(f.setupExperiment, startTime=0.0)
    raises_error(f.enterInitializationMode)
    raises_error(s.set, "Kv", 1.0)  # fixed parameter after initialization
    raises_error(s.set, "scenario", "ex4_no_nn")
    s.do_step(0.0, H)
    raises_error(s.do_step, 0.0, H)  # repeats the old communication point
    raises_error(s.do_step, 0.5, H)  # skips ahead
    raises_error(s.do_step, H, 0.0)  # non-positive step
    raises_error(s.do_step, H, -H)
    raises_error(s.do_step, H, float("nan"))
    assert s.log.has("does not match the expected communication point", status=ERROR)
    assert s.log.has("must be positive", status=ERROR)
    s.do_step(H, H)  # still fine
    f.terminate()
    raises_error(s.do_step, 2 * H, H)  # terminated
    assert np.all(np.isfinite(s.get_array("tau")))  # get is allowed in Terminated
    f.reset()  # back to Instantiated
    s.init()
    s.do_step(0.0, H)
    assert s.log.has("illegal call in state", status=ERROR)
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_unknown_value_references_and_wrong_types(unzipped, version):
    s = Slave(version, unzipped[(version, "NnController")])
    f = s.fmu
    get_real = f.getReal if version == 2 else f.getFloat64
    set_real = f.setReal if version == 2 else f.setFloat64
    set_int = f.setInteger if version == 2 else f.setInt32
    s.init()
    raises_error(get_real, [12345])
    raises_error(set_real, [12345], [1.0])
    raises_error(set_real, [s.vrs("tau")[0]], [1.0] if version == 2 else [1.0, 1.0])  # output
    raises_error(set_real, [0], [1.0])  # time
    raises_error(set_int, [s.vr("Kv")], [1])  # type mismatch
    raises_error(get_real, [s.vr("scenario")])  # String through the Real getter
    assert s.log.has("unknown value reference 12345")
    if version == 3:
        raises_error(f.getFloat64, [s.vr("tau")], nValues=1)  # tau has 2 elements
        raises_error(f.getFloat32, [s.vr("Kv")])
    # NULL pointers straight through ctypes: Error, no crash
    c = ctypes.c_void_p(f.component)
    if version == 2:
        assert f.dll.fmi2GetReal(c, None, ctypes.c_size_t(1), None) == ERROR
        assert f.dll.fmi2DoStep(None, ctypes.c_double(0.0), ctypes.c_double(H), 0) == ERROR
        assert f.dll.fmi2EnterEventMode(c) == ERROR
    else:
        assert f.dll.fmi3GetFloat64(c, None, ctypes.c_size_t(1), None, ctypes.c_size_t(1)) == ERROR
        assert f.dll.fmi3EnterEventMode(c) == ERROR
        assert f.dll.fmi3SetTime(c, ctypes.c_double(0.0)) == ERROR
    assert s.log.has("not supported")
    s.do_step(0.0, H)  # still usable
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_parameter_rules_give_errors_with_the_scenario_message(unzipped, version):
    cases = [
        ({"Kv": -1.0}, "`controller.kv` = -1: must be > 0"),
        ({"scenario": "no_such_scenario"}, "unknown scenario"),
        ({"hidden": 65}, "`controller.hidden` = 65"),
    ]
    for params, needle in cases:
        s = Slave(version, unzipped[(version, "NnController")])
        f = s.fmu
        if version == 2:
            f.setupExperiment(startTime=0.0)
        f.enterInitializationMode() if version == 2 else f.enterInitializationMode(startTime=0.0)
        for k, v in params.items():
            if k == "hidden" and version == 3:
                continue  # structural: only before initialization in FMI 3.0 (below)
            s.set(k, v)
        if "hidden" in params and version == 3:
            s.free()
            s = Slave(version, unzipped[(version, "NnController")])
            s.set("hidden", 65)  # FMI 3.0: structural parameters are set in Instantiated
            s.fmu.enterInitializationMode(startTime=0.0)
        raises_error(s.fmu.exitInitializationMode)
        assert s.log.has(needle, status=ERROR), (params, s.log.text())
        raises_error(s.do_step, 0.0, H)  # Error state
        s.fmu.reset()
        s.init()  # the start values work again
        s.do_step(0.0, H)
        s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_other_scenarios_and_controller_kinds(unzipped, version):
    """`scenario` and `controller` select what runs; unset gains come from the scenario."""
    s = Slave(version, unzipped[(version, "NnController")])
    s.init(params={"scenario": "ex3_3_1_pd_computed_torque", "Kp": 50.0})
    assert s.get_scalar("Kp") == 50.0
    assert s.get_scalar("Kd") == 20.0  # the scenario's kv of the PD kind
    ctl = s.fmu.getString([s.vr("controller")])[0]
    assert (ctl.decode() if isinstance(ctl, bytes) else ctl) == "pd_computed_torque"
    s.set_array("q", [0.1, 0.0])
    assert np.all(np.isfinite(s.get_array("tau")))
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_logging_categories(unzipped, version):
    s = Slave(version, unzipped[(version, "NnController")], logging_on=False)
    s.init()
    assert not s.log.messages  # nothing but errors when logging is off
    raises_error(s.do_step, 5.0, H)
    assert s.log.has("expected communication point", status=ERROR)
    s.free()

    s = Slave(version, unzipped[(version, "NnController")], logging_on=True)
    s.fmu.setDebugLogging(True, ["logModel"])
    s.log.messages.clear()
    s.init(params={"Kv": 21.0})
    assert {c for _, c, _ in s.log.messages} == {"logModel"}, s.log.text()
    assert s.log.has("scenario ex4_3_1_two_layer_nn, controller two_layer_nn"), s.log.text()
    assert s.log.has("Kv = 21"), s.log.text()
    s.fmu.setDebugLogging(True, ["logCalls"])
    s.log.messages.clear()
    s.do_step(0.0, H)
    assert {c for _, c, _ in s.log.messages} == {"logCalls"}
    raises_error(s.fmu.setDebugLogging, True, ["noSuchCategory"])
    s.fmu.setDebugLogging(False, [])
    s.log.messages.clear()
    s.do_step(H, H)
    assert s.log.messages == []
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_instantiation_with_a_wrong_token_is_refused(unzipped, version):
    s = Slave(version, unzipped[(version, "NnController")], instantiate=False)
    s.fmu.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception):
        s.instantiate()
    assert s.log.has("unknown", status=ERROR), s.log.text()
    s.fmu.freeLibrary()


@pytest.mark.parametrize("version", VERSIONS)
def test_non_finite_inputs_are_refused_and_never_reach_the_weights(unzipped, version):
    """A NaN or infinite input is refused with Error and logged; nothing is set, the instance
    goes on, and the learned weights stay finite (issue: one NaN used to poison W and V)."""
    s = Slave(version, unzipped[(version, "NnController")])
    s.init()
    s.set_array("q", [0.1, 0.2])
    for bad in (float("nan"), float("inf"), -float("inf")):
        raises_error(s.set_array, "q", [0.3, bad])
        assert any("not a finite number" in m for _, _, m in s.log.messages), s.log.messages
        # Nothing of the refused call was set, not even its finite first value.
        assert s.get_array("q") == [0.1, 0.2]
    for k in range(20):
        tau = s.get_array("tau")
        assert np.all(np.isfinite(tau))
        s.do_step(k * H, H)
    w = s.get_reals([s.vr("W_norm"), s.vr("V_norm")], 2)
    assert np.all(np.isfinite(w)) and w[0] > 0.0
    s.fmu.terminate()
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_plant_step_with_a_non_finite_result_is_refused_and_the_state_kept(unzipped, version):
    s = Slave(version, unzipped[(version, "TwoLinkArm")])
    s.init()
    s.set_array("tau", [1.0, 0.0])
    s.do_step(0.0, H)
    q = s.get_array("q")
    raises_error(s.do_step, H, 1e300)
    assert any("is not finite: refused, the state is kept" in m for _, _, m in s.log.messages), s.log.messages
    assert s.get_array("q") == q
    s.free()
