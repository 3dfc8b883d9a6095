"""The generic scenario FMUs (`fmu-package --scenario FILE --generic`; the default run writes the
pairs of `DEFAULT_GENERIC_SCENARIOS`): for each packaged pair and FMI 2.0 / 3.0 — fmpy
validation, load/run/unload, a Python-master closed loop equal to `plant-service simulate` of
the same scenario bit for bit, FMU state get/set and serialize round trips that continue bit for
bit, and bad input (NaN, unknown value references) answered with Error and a logged reason.

The variables are read from each modelDescription.xml: the master connects the plant's outputs
to the controller's inputs of the same name and back, whatever the scenario's plant is."""

import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, ROOT, TARGET, VERSIONS, Slave, read_trajectory

ERROR = 3
# (scenario stem, base name of the pair, simulated seconds): the pairs the default
# `fmu-package` run writes (fmi_wrapper::packaging::package::DEFAULT_GENERIC_SCENARIOS)
PAIRS = [
    ("ex5_4_1_rled_backstepping_nn", "RledBackstepping", 0.6),
    ("ex5_2_1_flexible_link_open_loop", "FlexibleLinkOpenLoop", 2.5),
    ("ex4_4_partitioned_nn", "PartitionedNn", 2.0),
    ("ex4_3_1_two_layer_nn", "TwoLayerNn", 2.0),
    ("ex6_3_1_van_der_pol", "VanDerPolNn", 2.0),
    ("ex5_1_1_force_position", "ForcePosition", 1.0),
    ("ex5_3_1_flexible_link_eps026", "FlexibleLinkNn", 1.0),
    # discrete time, h = 1: 300 samples
    ("ex7_3_2_three_layer", "DiscreteThreeLayer", 300.0),
    ("ex8_3_1_one_layer_pe", "DiscreteFbOneLayer", 300.0),
    ("ex9_3_1_identifier", "DiscreteIdentifier", 300.0),
    # an n-joint URDF arm: the controller and plant FMUs each pack robots/planar3.urdf
    ("arm3_two_layer_nn", "Arm3TwoLayerNn", 2.0),
]
# learned-weight norms the generic controller outputs but trajectory.csv has no column for
WEIGHT_NORMS = {"W_f_norm", "V_f_norm", "W_g_norm", "V_g_norm"}
PAIR_IDS = [p[1] for p in PAIRS]


def fmu_file(version, model):
    return FMU_DIR / (f"{model}.fmu" if version == 2 else f"{model}_fmi3.fmu")


@pytest.fixture(scope="module")
def generic_dirs(tmp_path_factory):
    """{(version, model): extracted directory} of every packaged generic FMU."""
    base = tmp_path_factory.mktemp("generic")
    out = {}
    for _, name, _ in PAIRS:
        for model in (f"{name}Controller", f"{name}Plant"):
            for v in VERSIONS:
                path = fmu_file(v, model)
                if not path.is_file():
                    pytest.fail(f"{path} not built (run `cargo run --release -p fmi-wrapper --bin fmu-package`)")
                d = base / f"fmi{v}_{model}"
                with zipfile.ZipFile(path) as z:
                    z.extractall(d)
                out[(v, model)] = d
    return out


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """{stem: trajectory.csv of `plant-service simulate` over the test's duration}"""
    exe = TARGET / "release" / "plant-service"
    if not exe.is_file():
        pytest.fail(f"{exe} not built (run `cargo build --release --workspace --bins`)")
    out = {}
    for stem, _, duration in PAIRS:
        d = tmp_path_factory.mktemp(f"simulate_{stem}")
        subprocess.run([str(exe), "simulate", str(ROOT / "scenarios" / f"{stem}.toml"), "--out", str(d),
                        "--duration", str(duration)], check=True, capture_output=True)
        out[stem] = read_trajectory(d / "trajectory.csv")
    return out


def elements(slave, causality):
    """[(FMU variable name, its element names as trajectory.csv spells them, VR)] of `causality`
    (FMI 2.0: every scalar is its own variable `eta[1]`; FMI 3.0: an array `eta` has n values)."""
    out = []
    for v in slave.md.modelVariables:
        if v.causality != causality or v.type not in ("Real", "Float64"):
            continue
        n = int(v.dimensions[0].start) if slave.version == 3 and v.dimensions else 1
        names = [v.name] if n == 1 else [f"{v.name}[{i}]" for i in range(1, n + 1)]
        out.append((v.name, names, v.valueReference))
    return out


class GenericLoop:
    """The master of docs/semantics.md over the generic pair: at t_k = k*h read the plant's state
    outputs, set the controller's inputs of the same names, read u (direct feed-through) and the
    diagnostics, set the plant's inputs, DoStep the plant, then the controller."""

    def __init__(self, version, dirs, name):
        self.c = Slave(version, dirs[(version, f"{name}Controller")], name="controller")
        self.p = Slave(version, dirs[(version, f"{name}Plant")], name="plant")
        for s in (self.c, self.p):
            s.init()
        self.p_out = elements(self.p, "output")
        self.c_in = elements(self.c, "input")
        self.c_out = elements(self.c, "output")
        self.p_in = elements(self.p, "input")
        by_name = {n: (vr, len(el)) for n, el, vr in self.c_in}
        assert sorted(by_name) == sorted(n for n, _, _ in self.p_out), "controller inputs = plant outputs"
        self.x_vrs = [vr for _, _, vr in self.p_out]
        self.x_n = sum(len(el) for _, el, _ in self.p_out)
        self.cin_vrs = [by_name[n][0] for n, _, _ in self.p_out]
        self.cout_vrs = [vr for _, _, vr in self.c_out]
        self.cout_n = sum(len(el) for _, el, _ in self.c_out)
        u_names = [n for n, _, _ in self.p_in]
        c_out_names = [n for n, _, _ in self.c_out]
        # u is the controller's outputs named as the plant's inputs, in their order
        self.u_index = []
        offsets = np.cumsum([0] + [len(el) for _, el, _ in self.c_out])
        for n, el, _ in self.p_in:
            i = c_out_names.index(n)
            self.u_index.extend(range(offsets[i], offsets[i] + len(el)))
        self.pin_vrs = [vr for _, _, vr in self.p_in]
        assert u_names, "the plant has inputs"
        self.columns = [e for _, el, _ in self.p_out for e in el] + [e for _, el, _ in self.c_out for e in el]

    def sample(self):
        x = self.p.get_reals(self.x_vrs, self.x_n)
        self.c.set_reals(self.cin_vrs, x)
        out = self.c.get_reals(self.cout_vrs, self.cout_n)
        return x, out

    def run(self, steps, h, k0=0):
        rows = []
        for k in range(k0, k0 + steps + 1):
            t = k * h
            x, out = self.sample()
            rows.append([t, *x, *out])
            if k < k0 + steps:
                self.p.set_reals(self.pin_vrs, [out[i] for i in self.u_index])
                self.p.do_step(t, h)
                self.c.do_step(t, h)
        return np.array(rows)

    def free(self):
        for s in (self.c, self.p):
            s.fmu.terminate()
            s.free()


def period_of(slave):
    return slave.md.defaultExperiment.stepSize


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("pair", PAIRS, ids=PAIR_IDS)
def test_generic_fmus_validate(pair, version):
    for model in (f"{pair[1]}Controller", f"{pair[1]}Plant"):
        problems = validate_fmu(str(fmu_file(version, model)))
        assert problems == [], (model, problems)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("pair", PAIRS, ids=PAIR_IDS)
def test_closed_loop_equals_simulate(generic_dirs, simulated, pair, version):
    stem, name, duration = pair
    loop = GenericLoop(version, generic_dirs, name)
    h = float(period_of(loop.c))
    steps = int(round(duration / h))
    rows = loop.run(steps, h)
    loop.free()
    ref = simulated[stem]
    assert len(ref["t"]) == steps + 1
    assert np.array_equal(rows[:, 0], ref["t"])
    missing = {c for c in loop.columns if c not in ref}
    assert missing <= WEIGHT_NORMS, f"{missing} not in trajectory.csv"
    for j, col in enumerate(loop.columns, start=1):
        if col in missing:
            # ‖W‖, ‖V‖ of the nets: finite, and the weights learn
            assert np.all(np.isfinite(rows[:, j])) and np.ptp(rows[:, j]) > 0, col
            continue
        err = np.max(np.abs(rows[:, j] - ref[col]))
        # bit for bit: trajectory.csv writes every value in its shortest round-trip form
        assert err == 0.0, f"{stem} {col}: max |FMU - simulate| = {err}"


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("pair", PAIRS, ids=PAIR_IDS)
def test_state_round_trip_continues_bit_for_bit(generic_dirs, pair, version):
    loop = GenericLoop(version, generic_dirs, pair[1])
    h = float(period_of(loop.c))
    loop.run(300, h)
    saved = []
    for s in (loop.c, loop.p):
        get, _, _, ser, _ = s.state_api()
        st = get()
        saved.append((st, ser(st)))
    first = loop.run(200, h, k0=300)
    for s, (st, _) in zip((loop.c, loop.p), saved):
        _, set_, _, _, _ = s.state_api()
        set_(st)
    again = loop.run(200, h, k0=300)
    assert np.array_equal(first, again)
    # a serialized state into fresh instances of the same FMUs
    fresh = GenericLoop(version, generic_dirs, pair[1])
    for s, (_, blob) in zip((fresh.c, fresh.p), saved):
        _, set_, free, _, deser = s.state_api()
        st = deser(blob)
        set_(st)
        free(st)
    assert np.array_equal(fresh.run(200, h, k0=300), first)
    for s, (st, _) in zip((loop.c, loop.p), saved):
        s.state_api()[2](st)
    loop.free()
    fresh.free()


def raises_error(fn, *args, **kw):
    with pytest.raises(FMICallException) as e:
        fn(*args, **kw)
    assert e.value.status == ERROR, e.value


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("pair", PAIRS, ids=PAIR_IDS)
def test_bad_input_is_refused_with_a_logged_reason(generic_dirs, pair, version):
    loop = GenericLoop(version, generic_dirs, pair[1])
    c, p = loop.c, loop.p

    def logged(needle):
        # fmpy's FMI 2.0 logger proxy calls the last wrapped logger (conftest.fmi2_callbacks):
        # with two instances the controller's messages may land in the plant's log
        return c.log.has(needle, status=ERROR) or p.log.has(needle, status=ERROR)

    raises_error(c.set_reals, [loop.cin_vrs[0]], [float("nan")])
    assert logged("is not a finite number: refused, nothing was set"), c.log.text() + p.log.text()
    n_u0 = 1 if version == 2 else len(loop.p_in[0][1])
    raises_error(p.set_reals, [loop.pin_vrs[0]], [float("inf")] * n_u0)
    raises_error(c.get_reals, [99999], 1)
    assert logged("unknown value reference 99999"), c.log.text() + p.log.text()
    raises_error(p.set_reals, [99999], [1.0])
    # the refused calls set nothing: the loop runs on and equals an undisturbed one
    h = float(period_of(c))
    rows = loop.run(20, h)
    loop.free()
    clean = GenericLoop(version, generic_dirs, pair[1])
    assert np.array_equal(rows, clean.run(20, h))
    clean.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_no_reference_inputs_and_the_token_guards_the_resources(generic_dirs, version, tmp_path):
    """The generic controller owns its reference (no qd inputs, so fmpy reports no missing
    inputs), and an FMU whose packaged scenario was swapped after packaging is refused."""
    c = Slave(version, generic_dirs[(version, "RledBacksteppingController")], instantiate=False)
    names = {v.name for v in c.md.modelVariables}
    assert not names & {"qd", "dqd", "ddqd", "qd[1]"}
    assert {"ue1", "ue2", "r_norm", "Z1_norm", "Z2_norm", "scenario"} <= names
    # swap the packaged scenario for one with other signals: the table no longer matches the token
    d = tmp_path / "swapped"
    shutil.copytree(generic_dirs[(version, "RledBacksteppingController")], d)
    (d / "resources" / "generic_scenario.txt").write_text("ex4_3_1_two_layer_nn\n")
    s = Slave(version, d, instantiate=False)
    with pytest.raises(Exception):
        s.instantiate()
    assert s.log.has("does not match the variable table"), s.log.text()


def test_fmu_package_generic_writes_any_scenario(tmp_path):
    """`--scenario FILE --generic` for a scenario with no hand-written FMU and none in the
    default list: the DC motor (two outputs, one input) gets a pair that validates."""
    exe = TARGET / "release" / "fmu-package"
    r = subprocess.run([str(exe), "--scenario", str(ROOT / "scenarios" / "ex5_2_2_dc_motor_flexible.toml"),
                        "--generic", "--name", "Motor", "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for f in ("MotorController.fmu", "MotorController_fmi3.fmu", "MotorPlant.fmu", "MotorPlant_fmi3.fmu"):
        assert (tmp_path / f).is_file(), r.stdout
        assert validate_fmu(str(tmp_path / f)) == [], f
    r = subprocess.run([str(exe), "--scenario", str(ROOT / "scenarios" / "nope.toml"), "--generic",
                        "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 1 and "nope.toml" in r.stderr, r.stderr
