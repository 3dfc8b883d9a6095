"""The closed loops as SSP 1.0 archives (target/fmu/ClosedLoop.ssp, ClosedLoopBrunovsky.ssp),
loaded and run with fmpy's SSP support."""

import tomllib

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

from conftest import FMU_DIR, ROOT, SCENARIO, TARGET, read_trajectory

H = 0.001


def ssp(name):
    path = FMU_DIR / f"{name}.ssp"
    if not path.is_file():
        pytest.fail(f"{path} not built (run `cargo run --release -p fmi-wrapper --bin fmu-package`)")
    return path


def bound_parameters(ssd):
    """{element name: {parameter: (type, value)}} of the SSD's inline parameter sets."""
    out = {}
    for c in ssd.system.elements:
        out[c.name] = {p.name: (p.type, p.value)
                       for b in c.parameterBindings for s in b.parameterValues for p in s.parameters}
    return out


def numeric_parameter_set(ssd):
    """The SSD's numeric parameters as one fmpy ParameterSet with `<element>.<name>` names
    (fmpy's SSP master sets Real and Integer parameters only)."""
    params = []
    for element, values in bound_parameters(ssd).items():
        for name, (kind, value) in values.items():
            if kind in ("Real", "Integer"):
                params.append(Parameter(name=f"{element}.{name}", type=kind,
                                        value=float(value) if kind == "Real" else int(value)))
    return ParameterSet(name="scenario", parameters=params)


def test_arm_ssp_validates_and_carries_the_scenarios_parameters():
    ssd = read_ssd(str(ssp("ClosedLoop")), validate=True)  # against the SSP 1.0 schemas
    assert [c.name for c in ssd.system.elements] == ["controller", "plant"]
    assert [c.source for c in ssd.system.elements] == ["resources/NnController.fmu", "resources/TwoLinkArm.fmu"]
    scen = tomllib.loads(SCENARIO.read_text())
    p = bound_parameters(ssd)
    for key in ("m1", "m2", "a1", "a2", "g"):
        assert float(p["plant"][key][1]) == scen["plant"][key]
    assert float(p["controller"]["Kv"][1]) == scen["controller"]["kv"]
    assert float(p["controller"]["F"][1]) == scen["controller"]["f"]
    assert int(p["controller"]["hidden"][1]) == scen["controller"]["hidden"]
    assert p["controller"]["scenario"] == ("String", "ex4_3_1_two_layer_nn")
    assert "Gamma" not in p["controller"]  # not a parameter of the two-layer NN
    wired = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert ("plant", "q[1]", "controller", "q[1]") in wired and ("controller", "tau[2]", "plant", "tau[2]") in wired
    assert len(wired) == 6


def test_arm_ssp_runs_in_fmpy_and_follows_simulate(tmp_path):
    """fmpy's SSP master steps every component, then copies the connections (a Jacobi scheme):
    the controller sees the plant one communication step later than in the sampled-data
    contract, so the loop is close to `simulate`, not equal. Applying the SSD's parameter
    values (the FMUs' declared starts) changes nothing."""
    import subprocess
    subprocess.run([str(TARGET / "release" / "plant-service"), "simulate", str(SCENARIO), "--out", str(tmp_path)],
                   check=True, capture_output=True)
    ref = read_trajectory(tmp_path / "trajectory.csv")
    res = simulate_ssp(str(ssp("ClosedLoop")), stop_time=2.0, step_size=H)
    n = 2000  # fmpy adds up the time, so it may take one step more
    assert len(res) in (n, n + 1)
    res = res[:n]
    # row k holds the outputs after the step from t_k: compare with simulate at t_{k+1}
    for conn, col in (("plant.q[1]", "q1"), ("plant.q[2]", "q2")):
        err = np.max(np.abs(res[conn] - ref[col][1:n + 1]))
        assert err < 5e-3, f"{conn}: {err}"
    ssd = read_ssd(str(ssp("ClosedLoop")))
    again = simulate_ssp(str(ssp("ClosedLoop")), stop_time=0.2, step_size=H, parameter_set=numeric_parameter_set(ssd))
    plain = simulate_ssp(str(ssp("ClosedLoop")), stop_time=0.2, step_size=H)
    for name in plain.dtype.names:
        assert np.array_equal(again[name], plain[name]), name


def test_brunovsky_ssp_validates_and_runs():
    ssd = read_ssd(str(ssp("ClosedLoopBrunovsky")), validate=True)
    p = bound_parameters(ssd)
    scen = tomllib.loads((ROOT / "scenarios" / "ex6_3_1_van_der_pol.toml").read_text())
    assert p["controller"]["scenario"] == ("String", "ex6_3_1_van_der_pol")
    assert [float(p["plant"][f"x0[{i}]"][1]) for i in (1, 2)] == scen["plant"]["x0"]
    res = simulate_ssp(str(ssp("ClosedLoopBrunovsky")), stop_time=1.0, step_size=H)
    assert np.all(np.isfinite(res["plant.x[1]"])) and np.all(np.isfinite(res["controller.u"]))
