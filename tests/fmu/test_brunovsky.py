"""NnBrunovsky (the chapter 2/6 controllers, default Table 6.3.1) and VanDerPol (the controlled
Van der Pol plant): validation, the closed loop in a Python master equal to `plant-service
simulate` of Ex 6.3.1, and get/set/serialize state round trips — for FMI 2.0 and FMI 3.0."""

import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import ROOT, TARGET, VERSIONS, Slave, extract_all, packaged, read_trajectory

MODELS = ["NnBrunovsky", "VanDerPol"]
SCENARIO = ROOT / "scenarios" / "ex6_3_1_van_der_pol.toml"
H = 0.001  # run.period of Ex 6.3.1
STEPS = 20_000  # run.duration = 20 s
DIAG = ["r_norm", "f_hat", "g_hat", "I", "u_c"]  # the CSV's diagnostic columns for nn_unknown_g


@pytest.fixture(scope="module")
def bfmus():
    return packaged(MODELS)


@pytest.fixture(scope="module")
def bunzipped(bfmus, tmp_path_factory):
    return extract_all(bfmus, tmp_path_factory.mktemp("unzipped_brunovsky"))


@pytest.fixture(scope="module")
def vdp_trajectory(tmp_path_factory):
    exe = TARGET / "release" / "plant-service"
    if not exe.is_file():
        pytest.fail(f"{exe} not built (run `cargo build --release --workspace --bins`)")
    out = tmp_path_factory.mktemp("simulate_vdp")
    subprocess.run([str(exe), "simulate", str(SCENARIO), "--out", str(out)], check=True, capture_output=True)
    return read_trajectory(out / "trajectory.csv")


class VdpLoop:
    """The master of docs/semantics.md: set x_k -> get u_k -> step the plant -> DoStep."""

    def __init__(self, version, bunzipped, controller_params=None, plant_params=None):
        self.c = Slave(version, bunzipped[(version, "NnBrunovsky")], name="controller")
        self.p = Slave(version, bunzipped[(version, "VanDerPol")], name="plant")
        self.c.init(params=controller_params)
        self.p.init(params=plant_params)
        self.c_in = self.c.vrs("x")
        self.c_out = [self.c.vr("u")] + [self.c.vr(n) for n in DIAG]
        self.p_out = self.p.vrs("x")
        self.p_in = [self.p.vr("u")]

    def run(self, steps, h=H, k0=0):
        rows = []
        for k in range(k0, k0 + steps + 1):
            t = k * h
            x = self.p.get_reals(self.p_out, 2)
            self.c.set_reals(self.c_in, x)
            out = self.c.get_reals(self.c_out, len(self.c_out))
            rows.append([t, *x, *out])
            if k < k0 + steps:
                self.p.set_reals(self.p_in, out[:1])
                self.p.do_step(t, h)
                self.c.do_step(t, h)
        return np.array(rows)

    def free(self):
        for s in (self.c, self.p):
            s.fmu.terminate()
            s.free()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_validate_fmu_has_no_problems(bfmus, version, model):
    problems = validate_fmu(str(bfmus[(version, model)]))
    assert problems == [], problems


@pytest.mark.parametrize("version", VERSIONS)
def test_model_descriptions(bfmus, version):
    el = (lambda n: [n]) if version == 3 else (lambda n: [f"{n}[1]", f"{n}[2]"])
    md = read_model_description(str(bfmus[(version, "NnBrunovsky")]))
    v = {x.name: x for x in md.modelVariables}
    assert v["scenario"].causality == "parameter" and v["scenario"].start == "ex6_3_1_van_der_pol"
    assert all(v[n].causality == "input" for n in el("x"))
    assert all(v[n].causality == "output" for n in ["u", *DIAG])
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert deps["u"] == sorted(el("x"))  # direct feed-through
    with zipfile.ZipFile(bfmus[(version, "NnBrunovsky")]) as z:
        res = [n for n in z.namelist() if n.startswith("resources/")]
    assert "resources/ex6_3_1_van_der_pol.toml" in res
    assert not any("ex4_" in n for n in res)  # arm scenarios are not packed

    md = read_model_description(str(bfmus[(version, "VanDerPol")]))
    v = {x.name: x for x in md.modelVariables}
    assert v["input_gain"].start == "well_defined"
    assert [float(s) for n in el("x0") for s in str(v[n].start).split()] == [1.0, 1.0]
    assert int(v["substeps"].start) == 2
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert deps[el("x")[0]] == []  # the plant integrates: no feed-through


@pytest.mark.parametrize("version", VERSIONS)
def test_closed_loop_python_master_equals_simulate(bunzipped, vdp_trajectory, version):
    loop = VdpLoop(version, bunzipped)
    got = loop.run(STEPS)
    loop.free()
    ref = vdp_trajectory
    assert len(ref["t"]) == STEPS + 1 == len(got)
    assert np.array_equal(got[:, 0], ref["t"])
    for i, name in enumerate(["x1", "x2", "u", *DIAG], start=1):
        err = np.max(np.abs(got[:, i] - ref[name]))
        assert err <= 1e-12, f"{name}: max |FMU - simulate| = {err:.3e}"
    # and it tracks y_d = sin t (Ex 6.3.1)
    late = ref["t"] >= 10.0
    assert np.max(np.abs(got[late, 1] - np.sin(ref["t"][late]))) < 0.05


@pytest.mark.parametrize("version", VERSIONS)
def test_get_set_state_continues_bit_identically(bunzipped, version):
    loop = VdpLoop(version, bunzipped)
    loop.run(500)
    # a state taken between "get u" and DoStep too (the pending sample must come along)
    x = loop.p.get_reals(loop.p_out, 2)
    loop.c.set_reals(loop.c_in, x)
    loop.c.get_reals(loop.c_out, len(loop.c_out))
    c_get, c_set, c_free, c_ser, c_deser = loop.c.state_api()
    p_get, p_set, p_free, p_ser, p_deser = loop.p.state_api()
    cs, ps = c_get(), p_get()
    blobs = (c_ser(cs), p_ser(ps))
    first = loop.run(300, k0=500)
    c_set(cs)
    p_set(ps)
    again = loop.run(300, k0=500)
    assert np.array_equal(first, again)
    c_free(cs)
    p_free(ps)
    loop.free()

    # fresh instances with other parameters: the serialized state brings everything along
    other = VdpLoop(version, bunzipped, controller_params={"scenario": "ex6_3_2_ill_defined"},
                    plant_params={"input_gain": "unit", "substeps": 1})
    for s, blob, (_, set_, free, _, deser) in zip((other.c, other.p), blobs,
                                                 (other.c.state_api(), other.p.state_api())):
        st = deser(blob)
        set_(st)
        free(st)
    third = other.run(300, k0=500)
    assert np.array_equal(first, third)
    other.free()


WEIGHT_NORMS = ["W_f_norm", "V_f_norm", "W_g_norm", "V_g_norm", "W_norm", "V_norm"]


@pytest.mark.parametrize("version", VERSIONS)
def test_weight_norms_start_at_the_initial_weights_and_change_in_the_closed_loop(bfmus, bunzipped, version,
                                                                                 tmp_path):
    md = read_model_description(str(bfmus[(version, "NnBrunovsky")]))
    v = {x.name: x for x in md.modelVariables}
    assert all(v[n].causality == "output" for n in WEIGHT_NORMS)
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert all(deps[n] == [] for n in WEIGHT_NORMS)  # the weights, not x_k

    loop = VdpLoop(version, bunzipped)
    vrs = [loop.c.vr(n) for n in WEIGHT_NORMS]
    start = loop.c.get_reals(vrs, len(vrs))
    w_f, v_f, w_g, v_g, w, v_known = start
    # Ex 6.3.1's initial weights: W_f = 0, W_g = 0.4 in each of the L = 10 entries; Table 6.2.1's
    # names read 0 under Table 6.3.1
    assert w_f == 0.0 and abs(w_g - 0.4 * np.sqrt(10)) < 1e-12 and w == v_known == 0.0
    # V_f, V_g (uniform in [-1, 1]): what the generic controller FMU of the same scenario reports
    gpath = packaged(["VanDerPolNnController"])[(version, "VanDerPolNnController")]
    gdir = extract_all({(version, "generic"): gpath}, tmp_path)[(version, "generic")]
    generic = Slave(version, gdir, name="generic")
    generic.init()
    g_start = generic.get_reals([generic.vr(n) for n in WEIGHT_NORMS[:4]], 4)
    generic.fmu.terminate()
    generic.free()
    assert [v_f, v_g] == [g_start[1], g_start[3]] and 0.0 < v_f and 0.0 < v_g

    loop.run(2000)
    late = loop.c.get_reals(vrs, len(vrs))
    loop.free()
    assert all(np.isfinite(late))
    assert late[0] > 0.0 and late[1] != v_f and late[2] != w_g and late[3] != v_g, late
    assert late[4] == late[5] == 0.0
