"""Shared fixtures of the FMU tests.

The FMUs are NOT built here: tests/run-all.sh builds once (`cargo build --release --workspace
--all-targets`) and runs `<target>/release/fmu-package`, and the tests read
`<target>/fmu/*.fmu`, where <target> is $CARGO_TARGET_DIR or the workspace's `target/`.
The reference trajectory comes from the already built `<target>/release/plant-service simulate`.
"""

import csv
import os
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Slave

ROOT = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
if not TARGET.is_absolute():
    TARGET = ROOT / TARGET
FMU_DIR = TARGET / "fmu"
MODELS = ["NnController", "TwoLinkArm"]
VERSIONS = [2, 3]
SCENARIO = ROOT / "scenarios" / "ex4_3_1_two_layer_nn.toml"


def fmu_path(version, model):
    return FMU_DIR / (f"{model}.fmu" if version == 2 else f"{model}_fmi3.fmu")


def packaged(models):
    """{(version, model): path of the packaged .fmu} for `models`; fails if any is missing."""
    paths = {(v, m): fmu_path(v, m) for v in VERSIONS for m in models}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        pytest.fail("FMUs not built (run `cargo run --release -p fmi-wrapper --bin fmu-package`): "
                    + ", ".join(missing))
    return paths


def extract_all(paths, base):
    """{(version, model): directory} with each .fmu of `paths` extracted below `base`."""
    out = {}
    for key, path in paths.items():
        d = base / f"fmi{key[0]}_{key[1]}"
        with zipfile.ZipFile(path) as z:
            z.extractall(d)
        out[key] = d
    return out


@pytest.fixture(scope="session")
def fmus():
    """{(version, model): path of the packaged .fmu}"""
    return packaged(MODELS)


@pytest.fixture(scope="session")
def unzipped(fmus, tmp_path_factory):
    """{(version, model): extracted directory}"""
    return extract_all(fmus, tmp_path_factory.mktemp("unzipped"))


def read_trajectory(path):
    """trajectory.csv as {column: np.array} (the CSV is in shortest round-trip form: exact)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    return {name: data[:, i] for i, name in enumerate(header)}


@pytest.fixture(scope="session")
def reference_trajectory(tmp_path_factory):
    """`plant-service simulate` of Ex 4.3.1 (10 s at 1 ms): the trajectory every FMU run must match."""
    exe = TARGET / "release" / "plant-service"
    if not exe.is_file():
        pytest.fail(f"{exe} not built (run `cargo build --release --workspace --bins`)")
    out = tmp_path_factory.mktemp("simulate")
    subprocess.run([str(exe), "simulate", str(SCENARIO), "--out", str(out)], check=True, capture_output=True)
    return read_trajectory(out / "trajectory.csv")


class Log:
    """Collects log messages: list of (status, category, message)."""

    def __init__(self):
        self.messages = []

    def text(self):
        return "\n".join(f"[{s}] {c}: {m}" for s, c, m in self.messages)

    def has(self, needle, status=None):
        return any(needle in m and (status is None or s == status) for s, _, m in self.messages)


_PROXIED_LOGGERS = []


def fmi2_callbacks(log):
    from ctypes import byref

    from fmpy.fmi1 import calloc, free
    from fmpy.logging import addLoggerProxy

    def logger(env, name, status, category, message):
        log.messages.append((status, category.decode(), message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    # fmpy's native proxy keeps the last wrapped logger in a global that every proxied callback
    # struct (fmpy's own default ones too) calls: it must outlive this Slave, or the next FMU
    # that logs through fmpy's defaults calls freed memory.
    _PROXIED_LOGGERS.append(cb.logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    # fmpy's native proxy formats the variadic message (format "%s") before calling Python
    addLoggerProxy(byref(cb))
    cb._keep = logger
    return cb


class Slave:
    """Thin version-independent driver around FMU2Slave / FMU3Slave.

    Arrays: FMI 2.0 structured scalars `q[1]`, `q[2]`; FMI 3.0 one variable `q` with 2 values.
    `set_array("q", [..])` / `get_array("tau")` hide the difference."""

    def __init__(self, version, unzipdir, name="inst", logging_on=False, instantiate=True):
        self.version = version
        self.md = read_model_description(str(unzipdir))
        self.log = Log()
        self.vars = {v.name: v for v in self.md.modelVariables}
        cls = FMU2Slave if version == 2 else FMU3Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=str(unzipdir),
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        if instantiate:
            self.instantiate(logging_on)

    def instantiate(self, logging_on=False):
        if self.version == 2:
            self.callbacks = fmi2_callbacks(self.log)
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)
        else:
            def log_message(env, status, category, message):
                self.log.messages.append((status, category.decode(), message.decode()))

            self._cb = log_message
            self.fmu.instantiate(loggingOn=logging_on, logMessage=log_message)

    def vr(self, name):
        return self.vars[name].valueReference

    def vrs(self, *names):
        """Value references of arrays/scalars by base name, in element order."""
        out = []
        for n in names:
            if self.version == 3 or n in self.vars:
                out.append(self.vr(n))
            else:
                out.extend(self.vr(f"{n}[{i}]") for i in (1, 2))
        return out

    def init(self, start=0.0, stop=None, params=None):
        if self.version == 2:
            self.fmu.setupExperiment(startTime=start, stopTime=stop)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=start, stopTime=stop)
        for k, v in (params or {}).items():
            self.set(k, v)
        self.fmu.exitInitializationMode()

    def set_reals(self, vrs, values):
        (self.fmu.setReal if self.version == 2 else self.fmu.setFloat64)(vrs, values)

    def get_reals(self, vrs, n):
        if self.version == 2:
            return list(self.fmu.getReal(vrs))
        return list(self.fmu.getFloat64(vrs, nValues=n))

    def set_array(self, name, values):
        self.set_reals(self.vrs(name), list(values))

    def get_array(self, name, n=2):
        return self.get_reals(self.vrs(name), n)

    def get_scalar(self, name):
        return self.get_reals([self.vr(name)], 1)[0]

    def set(self, name, value):
        if isinstance(value, (list, tuple)):
            return self.set_array(name, value)
        v = self.vars[name]
        if v.type in ("Real", "Float64"):
            self.set_reals([v.valueReference], [float(value)])
        elif v.type in ("Integer", "Int32"):
            (self.fmu.setInteger if self.version == 2 else self.fmu.setInt32)([v.valueReference], [value])
        elif v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [value])
        elif v.type == "String":
            self.fmu.setString([v.valueReference], [value])

    def do_step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def state_api(self):
        f = self.fmu
        if self.version == 2:
            return f.getFMUstate, f.setFMUstate, f.freeFMUstate, f.serializeFMUstate, f.deSerializeFMUstate
        return f.getFMUState, f.setFMUState, f.freeFMUState, f.serializeFMUState, f.deserializeFMUState

    def free(self):
        self.fmu.freeInstance()  # also unloads the library


class ClosedLoop:
    """The Python master of docs/semantics.md: at t_k = k*h set the controller's inputs
    (q_k, dq_k), read tau_k (direct feed-through), step the plant with tau_k held, then
    DoStep(t_k, h) on the controller."""

    def __init__(self, version, unzipped, controller_params=None, plant_params=None):
        self.c = Slave(version, unzipped[(version, "NnController")], name="controller")
        self.p = Slave(version, unzipped[(version, "TwoLinkArm")], name="plant")
        self.c.init(params=controller_params)
        self.p.init(params=plant_params)
        self.c_in = self.c.vrs("q", "dq")
        self.c_out = self.c.vrs("tau")
        self.c_diag = [self.c.vr("r_norm"), self.c.vr("W_norm"), self.c.vr("V_norm")]
        self.p_out = self.p.vrs("q", "dq")
        self.p_in = self.p.vrs("tau")

    def sample(self):
        """(x_k, tau_k, [r_norm, W_norm, V_norm]) at the current communication point."""
        x = self.p.get_reals(self.p_out, 4)
        self.c.set_reals(self.c_in, x)
        tau = self.c.get_reals(self.c_out, 2)
        diag = self.c.get_reals(self.c_diag, 3)
        return x, tau, diag

    def step(self, t, h, tau):
        self.p.set_reals(self.p_in, tau)
        self.p.do_step(t, h)
        self.c.do_step(t, h)

    def run(self, steps, h, k0=0, record=True):
        rows = []
        for k in range(k0, k0 + steps + 1):
            t = k * h
            x, tau, diag = self.sample()
            if record:
                rows.append([t, *x, *tau, *diag])
            if k < k0 + steps:
                self.step(t, h, tau)
        return np.array(rows)

    def free(self):
        for s in (self.c, self.p):
            s.fmu.terminate()
            s.free()
