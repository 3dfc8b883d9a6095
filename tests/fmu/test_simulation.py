"""Simulation with the FMUs: fmpy simulate_fmu with an input table, the closed loop in a Python
master (equal to `plant-service simulate`), and an fmpy container FMU of controller + plant."""

import sys

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from conftest import FMU_DIR, ROOT, VERSIONS, ClosedLoop

sys.path.insert(0, str(ROOT / "fmi-wrapper" / "examples" / "python"))
from container import build_container  # noqa: E402  (the example is the one implementation)

H = 0.001
STEPS = 10_000  # 10 s at 1 ms, as in Ex 4.3.1


def _input_table(version, t, columns):
    """fmpy input signals: FMI 2.0 one column per scalar `q[1]`, FMI 3.0 one (n,)-column per array."""
    if version == 2:
        names = [(f"{n}[{i + 1}]", vals[i]) for n, vals in columns.items() for i in range(2)]
        dtype = [("time", np.float64)] + [(n, np.float64) for n, _ in names]
        return np.array([(tk, *[v[k] for _, v in names]) for k, tk in enumerate(t)], dtype=dtype)
    dtype = [("time", np.float64)] + [(n, np.float64, (2,)) for n in columns]
    return np.array([(tk, *[(v[0][k], v[1][k]) for v in columns.values()]) for k, tk in enumerate(t)], dtype=dtype)


@pytest.mark.parametrize("version", VERSIONS)
def test_simulate_fmu_with_an_input_table(fmus, version):
    """The no-NN baseline tau = Kv r, r = de + Lambda e, with the reference from the inputs
    (use_external_reference): q = dq = 0, qd = [0.1 t, -0.2], dqd = [0.1, 0]."""
    t = np.linspace(0.0, 1.0, 101)
    zero = np.zeros_like(t)
    columns = {
        "q": (zero, zero), "dq": (zero, zero),
        "qd": (0.1 * t, zero - 0.2), "dqd": (zero + 0.1, zero), "ddqd": (zero, zero),
    }
    res = simulate_fmu(
        str(fmus[(version, "NnController")]),
        start_values={"scenario": "ex4_no_nn", "use_external_reference": True, "Kv": 20.0, "lambda": 5.0},
        input=_input_table(version, t, columns),
        output=(["tau[1]", "tau[2]", "r_norm"] if version == 2 else ["tau", "r_norm"]),
        stop_time=1.0, step_size=0.01, output_interval=0.01,
    )
    time = res["time"]
    tau1, tau2 = (res["tau[1]"], res["tau[2]"]) if version == 2 else (res["tau"][:, 0], res["tau"][:, 1])
    # fmpy samples the outputs at t_{k+1} right after DoStep, before it applies the inputs of
    # t_{k+1}: the recorded tau(t_{k+1}) is Kv r(inputs of t_k). (Same-point feed-through is
    # what the Python-master test checks.)
    t_in = np.concatenate([[0.0], time[:-1]])
    r1 = 0.1 + 5.0 * 0.1 * t_in
    r2 = 5.0 * (-0.2) + np.zeros_like(t_in)
    np.testing.assert_allclose(tau1, 20.0 * r1, atol=1e-12)
    np.testing.assert_allclose(tau2, 20.0 * r2, atol=1e-12)
    np.testing.assert_allclose(res["r_norm"], np.hypot(r1, r2), atol=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_simulate_fmu_default_scenario_runs(fmus, version):
    """The default controller (Table 4.3.2) under simulate_fmu with a measured trajectory that
    lags the reference: finite torques, weights that move."""
    t = np.linspace(0.0, 2.0, 201)
    columns = {"q": (np.sin(t - 0.1), np.cos(t - 0.1)), "dq": (np.cos(t - 0.1), -np.sin(t - 0.1)),
               "qd": (0 * t, 0 * t), "dqd": (0 * t, 0 * t), "ddqd": (0 * t, 0 * t)}
    res = simulate_fmu(str(fmus[(version, "NnController")]), input=_input_table(version, t, columns),
                       output=["W_norm", "V_norm", "r_norm"], stop_time=2.0, step_size=0.01, output_interval=0.01)
    assert np.all(np.isfinite(res["W_norm"])) and res["W_norm"][-1] > 0.0
    assert np.all(res["r_norm"][1:] > 0.0)


@pytest.mark.parametrize("version", VERSIONS)
def test_closed_loop_python_master_equals_simulate(unzipped, reference_trajectory, version):
    """set inputs -> get tau -> step plant -> DoStep: the trajectory of `plant-service simulate`."""
    loop = ClosedLoop(version, unzipped)
    got = loop.run(STEPS, H)
    loop.free()
    ref = reference_trajectory
    assert got.shape[0] == len(ref["t"]) == STEPS + 1
    columns = ["t", "q1", "q2", "dq1", "dq2", "tau1", "tau2", "r_norm", "W_norm", "V_norm"]
    for i, name in enumerate(columns):
        err = np.max(np.abs(got[:, i] - ref[name]))
        assert err <= 1e-12, f"{name}: max |FMU - simulate| = {err:.3e}"
    # in fact bit for bit: same code, same sampled-data contract
    assert np.array_equal(got[:, :7], np.column_stack([ref[c] for c in columns[:7]]))


def test_container_fmu_tracks(fmus, tmp_path, reference_trajectory):
    """NnController + TwoLinkArm in an fmpy container FMU, run by simulate_fmu: Ex 4.3.1 tracks
    (max |e| over the second half < 0.05 rad on both joints)."""
    filename = build_container(fmus[(2, "NnController")], fmus[(2, "TwoLinkArm")], tmp_path)
    res = simulate_fmu(str(filename), output=["q1", "q2", "tau1", "tau2"], stop_time=10.0, step_size=H, output_interval=0.01)
    t = res["time"]
    assert t[-1] == pytest.approx(10.0)
    late = t >= 5.0
    e1 = np.max(np.abs(np.sin(t[late]) - res["q1"][late]))
    e2 = np.max(np.abs(np.cos(t[late]) - res["q2"][late]))
    print(f"container: max |e| late = {e1:.4f} / {e2:.4f} rad")
    assert e1 < 0.05 and e2 < 0.05, (e1, e2)
    # how close the container's coupling is to the sampled-data contract of `simulate`
    ref = reference_trajectory
    ref_q1 = np.interp(t, ref["t"], ref["q1"])
    print(f"container vs simulate: max |dq1| = {np.max(np.abs(res['q1'] - ref_q1)):.3e}")


@pytest.mark.parametrize("version", VERSIONS)
def test_plain_simulate_fmu_prints_no_missing_input_warning(fmus, version, capfd):
    """Issue 14 item 2: fmpy 0.3.32 warns `missing input for variable …` only for inputs absent
    from an input table it was given (`fmpy.simulation.Input`; a start value does not silence
    it); a plain call has no table and prints nothing. With a table of q and dq only,
    NnController's unused reference inputs are named; the generic TwoLayerNnController (the
    same Ex 4.3.1 controller, no reference inputs) is silent."""
    res = simulate_fmu(str(fmus[(version, "NnController")]), stop_time=0.1, output_interval=H)
    out = capfd.readouterr()
    assert "missing input" not in out.out + out.err, out
    assert len(res) == 101 and np.all(np.isfinite(res["r_norm"]))

    t = np.linspace(0.0, 0.1, 11)
    measured = {"q": (np.sin(t), np.cos(t)), "dq": (np.cos(t), -np.sin(t))}
    simulate_fmu(str(fmus[(version, "NnController")]), input=_input_table(version, t, measured),
                 stop_time=0.1, output_interval=H)
    warned = sorted(line.split('"')[1] for line in capfd.readouterr().out.splitlines() if "missing input" in line)
    assert warned == (sorted(f"{n}[{i}]" for n in ("qd", "dqd", "ddqd") for i in (1, 2)) if version == 2
                      else ["ddqd", "dqd", "qd"]), warned

    generic = FMU_DIR / ("TwoLayerNnController.fmu" if version == 2 else "TwoLayerNnController_fmi3.fmu")
    names = [v.name for v in read_model_description(str(generic)).modelVariables if v.causality == "input"]
    assert names == ["q1", "q2", "dq1", "dq2"], names
    rows = [(tk, np.sin(tk), np.cos(tk), np.cos(tk), -np.sin(tk)) for tk in t]
    table = np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in names])
    res = simulate_fmu(str(generic), input=table, stop_time=0.1, output_interval=H)
    out = capfd.readouterr()
    assert "missing input" not in out.out + out.err, out
    assert np.all(np.isfinite(res["tau1"]))
