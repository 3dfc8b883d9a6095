"""FMU parameters the way FMI importers set them (issue 14, item 1).

A parameter has a value from the start: setting it to its declared start changes nothing, one
the chosen law does not use is ignored with a warning, and `fmu-package --scenario FILE` builds
an FMU whose declared starts are that scenario's."""

import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import ROOT, SCENARIO, TARGET, VERSIONS, ClosedLoop, Slave, packaged, read_trajectory

H = 0.001
WARNING = 1  # fmi2Warning / fmi3Warning


def declared_parameter_starts(fmu):
    """{name: start} of every parameter in modelDescription.xml, typed as the variable."""
    md = read_model_description(str(fmu))
    out = {}
    for v in md.modelVariables:
        if v.causality not in ("parameter", "structuralParameter") or v.start is None:
            continue
        if v.type in ("Real", "Float64"):
            out[v.name] = float(v.start)
        elif v.type in ("Integer", "Int32"):
            out[v.name] = int(v.start)
        elif v.type == "Boolean":
            out[v.name] = v.start in (True, "true", "1")
        else:
            out[v.name] = v.start
    return out


def run_alone(fmu, start_values, steps=200):
    """The controller alone under simulate_fmu (inputs at their starts): its outputs per step."""
    return simulate_fmu(str(fmu), start_values=start_values, stop_time=steps * H, step_size=H,
                        output_interval=H, output=["tau[1]", "tau[2]", "W_norm", "V_norm"]
                        if "_fmi3" not in str(fmu) else ["tau", "W_norm", "V_norm"])


def as_matrix(res):
    return np.column_stack([np.asarray(res[n]).reshape(len(res), -1) for n in res.dtype.names])


@pytest.mark.parametrize("version", VERSIONS)
def test_setting_every_declared_start_runs_the_default_unchanged(fmus, version):
    fmu = fmus[(version, "NnController")]
    starts = declared_parameter_starts(fmu)
    assert {"Kv", "Gamma", "Kp", "hidden", "scenario"} <= set(starts)
    plain = run_alone(fmu, {})
    every = run_alone(fmu, starts)
    assert np.array_equal(as_matrix(plain), as_matrix(every))


@pytest.mark.parametrize("version", VERSIONS)
def test_kind_without_its_gains_takes_the_declared_starts(unzipped, version):
    s = Slave(version, unzipped[(version, "NnController")])
    s.init(params={"controller": "pd_computed_torque"})
    assert s.get_scalar("Kp") == 100.0 and s.get_scalar("Kd") == 20.0
    s.do_step(0.0, H)
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_unused_parameter_is_ignored_with_a_warning(unzipped, version):
    s = Slave(version, unzipped[(version, "NnController")])
    s.init(params={"Gamma": 3.0})
    assert s.log.has("`Gamma` = 3", status=WARNING), s.log.text()
    assert s.log.has("does not use it: ignored", status=WARNING), s.log.text()
    s.free()
    # and it changes nothing: the same torques as without it
    a, b = (Slave(version, unzipped[(version, "NnController")], name=n) for n in ("a", "b"))
    a.init(params={"Gamma": 3.0})
    b.init()
    for k in range(20):
        for x in (a, b):
            x.set_array("q", [0.1 * k, 0.0])
        assert a.get_array("tau") == b.get_array("tau")
        for x in (a, b):
            x.do_step(k * H, H)
    a.free()
    b.free()


@pytest.fixture(scope="module")
def dedicated(tmp_path_factory):
    """A scenario with kv = 40 and F = 12 (Ex 4.3.1 otherwise), packaged as its own FMU, and the
    `plant-service simulate` trajectory of the same file."""
    base = tmp_path_factory.mktemp("dedicated")
    text = SCENARIO.read_text()
    assert "kv = 20.0" in text and "f = 10.0" in text
    scenario = base / "stiff_arm.toml"
    scenario.write_text(text.replace("kv = 20.0", "kv = 40.0", 1).replace("f = 10.0", "f = 12.0", 1))
    out = base / "fmu"
    res = subprocess.run([str(TARGET / "release" / "fmu-package"), "--scenario", str(scenario), "--out", str(out)],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    sim = base / "simulate"
    subprocess.run([str(TARGET / "release" / "plant-service"), "simulate", str(scenario), "--out", str(sim)],
                   check=True, capture_output=True)
    return {"fmus": {2: out / "NnController_stiff_arm.fmu", 3: out / "NnController_stiff_arm_fmi3.fmu"},
            "trajectory": read_trajectory(sim / "trajectory.csv"), "base": base}


@pytest.mark.parametrize("version", VERSIONS)
def test_dedicated_fmu_declares_its_scenarios_starts(dedicated, version):
    fmu = dedicated["fmus"][version]
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.coSimulation.modelIdentifier == "NnController_stiff_arm"
    starts = declared_parameter_starts(fmu)
    assert (starts["Kv"], starts["F"], starts["scenario"]) == (40.0, 12.0, "stiff_arm")
    assert float(md.defaultExperiment.stepSize) == 0.001 and float(md.defaultExperiment.stopTime) == 10.0
    with zipfile.ZipFile(fmu) as z:
        assert "resources/stiff_arm.toml" in z.namelist()


@pytest.mark.parametrize("version", VERSIONS)
def test_dedicated_fmu_with_every_start_set_equals_simulate(dedicated, unzipped, tmp_path, version):
    """An importer that sets every declared start: the closed loop with the plant FMU is the
    `simulate` trajectory of the dedicated scenario, bit for bit (2 s)."""
    d = tmp_path / "c"
    with zipfile.ZipFile(dedicated["fmus"][version]) as z:
        z.extractall(d)
    starts = declared_parameter_starts(dedicated["fmus"][version])
    if version == 3:
        starts.pop("hidden")  # structural: set in Instantiated only (the start anyway)
    loop = ClosedLoop(version, {(version, "NnController"): d, (version, "TwoLinkArm"): unzipped[(version, "TwoLinkArm")]},
                      controller_params=starts)
    steps = 2000
    got = loop.run(steps, H)
    loop.free()
    ref = dedicated["trajectory"]
    cols = ["t", "q1", "q2", "dq1", "dq2", "tau1", "tau2"]
    assert np.array_equal(got[:, :7], np.column_stack([ref[c][: steps + 1] for c in cols]))


def test_packager_refuses_a_scenario_it_cannot_dedicate(tmp_path):
    exe = str(TARGET / "release" / "fmu-package")
    res = subprocess.run([exe, "--scenario", str(ROOT / "scenarios" / "ex6_3_1_van_der_pol.toml"),
                          "--out", str(tmp_path)], capture_output=True, text=True)
    assert res.returncode == 1 and "van_der_pol" in res.stderr, res.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENARIO.read_text().replace("kv = 20.0", "kv = -1.0", 1))
    res = subprocess.run([exe, "--scenario", str(bad), "--out", str(tmp_path)], capture_output=True, text=True)
    assert res.returncode == 1 and "controller.kv" in res.stderr, res.stderr
    assert not list(tmp_path.glob("*.fmu"))


@pytest.mark.parametrize("version", VERSIONS)
def test_a_step_other_than_the_scenario_period_is_reported_once(unzipped, version):
    s = Slave(version, unzipped[(version, "NnController")])
    s.init()
    for k in range(3):
        s.do_step(k * 2 * H, 2 * H)
    said = [m for st, _, m in s.log.messages if st == WARNING and "differs from the scenario's period" in m]
    assert len(said) == 1 and "output_interval" in said[0], s.log.text()
    s.free()
    s = Slave(version, unzipped[(version, "NnController")])
    s.init()
    s.do_step(0.0, H)
    assert not s.log.has("differs"), s.log.text()
    s.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_brunovsky_gains_are_parameters(version):
    """NnBrunovsky's gains are parameters with Ex 6.3.1's starts: setting every start changes
    nothing, a different Kv changes the control."""
    fmu = packaged(["NnBrunovsky"])[(version, "NnBrunovsky")]
    starts = declared_parameter_starts(fmu)
    assert (starts["Kv"], starts["M_g"], starts["hidden"], starts["scenario"]) == (20.0, 20.0, 10, "ex6_3_1_van_der_pol")
    out = ["u"]
    base = simulate_fmu(str(fmu), stop_time=0.05, step_size=H, output_interval=H, output=out)
    every = simulate_fmu(str(fmu), stop_time=0.05, step_size=H, output_interval=H, output=out,
                         start_values={k: v for k, v in starts.items() if not (version == 3 and k == "hidden")})
    stiff = simulate_fmu(str(fmu), stop_time=0.05, step_size=H, output_interval=H, output=out,
                         start_values={"Kv": 40.0})
    assert np.array_equal(base["u"], every["u"])
    assert not np.array_equal(base["u"], stiff["u"])
