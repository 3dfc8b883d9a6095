"""Packaging, modelDescription.xml, fmpy validation and exported symbols of the four FMUs."""

import inspect
import subprocess
import tomllib
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3ScheduledExecution, FMU3Slave
from fmpy.validation import validate_fmu

from conftest import MODELS, ROOT, TARGET, VERSIONS

# Function lists of the official headers (fmi2Functions.h: 44, fmi3Functions.h: 75)
FMI2_HEADER = """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment
EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean GetString SetReal
SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate SerializedFMUstateSize SerializeFMUstate
DeSerializeFMUstate GetDirectionalDerivative EnterEventMode NewDiscreteStates EnterContinuousTimeMode
CompletedIntegratorStep SetTime SetContinuousStates GetDerivatives GetEventIndicators GetContinuousStates
GetNominalsOfContinuousStates SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus
GetRealStatus GetIntegerStatus GetBooleanStatus GetStringStatus""".split()
FMI3_HEADER = """GetVersion SetDebugLogging InstantiateModelExchange InstantiateCoSimulation
InstantiateScheduledExecution FreeInstance EnterInitializationMode ExitInitializationMode EnterEventMode Terminate
Reset GetFloat32 GetFloat64 GetInt8 GetUInt8 GetInt16 GetUInt16 GetInt32 GetUInt32 GetInt64 GetUInt64 GetBoolean
GetString GetBinary GetClock SetFloat32 SetFloat64 SetInt8 SetUInt8 SetInt16 SetUInt16 SetInt32 SetUInt32 SetInt64
SetUInt64 SetBoolean SetString SetBinary SetClock GetNumberOfVariableDependencies GetVariableDependencies
GetFMUState SetFMUState FreeFMUState SerializedFMUStateSize SerializeFMUState DeserializeFMUState
GetDirectionalDerivative GetAdjointDerivative EnterConfigurationMode ExitConfigurationMode GetIntervalDecimal
GetIntervalFraction GetShiftDecimal GetShiftFraction SetIntervalDecimal SetIntervalFraction SetShiftDecimal
SetShiftFraction EvaluateDiscreteStates UpdateDiscreteStates EnterContinuousTimeMode CompletedIntegratorStep
SetTime SetContinuousStates GetContinuousStateDerivatives GetEventIndicators GetContinuousStates
GetNominalsOfContinuousStates GetNumberOfEventIndicators GetNumberOfContinuousStates EnterStepMode
GetOutputDerivatives DoStep ActivateModelPartition""".split()


def fmpy_bound(cls, prefix):
    """The C functions fmpy binds for a class: every method named fmi2*/fmi3*
    (fmpy's _FMU._loadFunctions does getattr(dll, name) for each of them)."""
    return sorted(n for n, _ in inspect.getmembers(cls) if n.startswith(prefix))


def dynamic_symbols(so_path):
    out = subprocess.run(["nm", "-D", "--defined-only", str(so_path)], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def so_of(unzipdir, version, model):
    plat = "linux64" if version == 2 else "x86_64-linux"
    return unzipdir / "binaries" / plat / f"{model}.so"


def test_header_lists_are_complete():
    assert len(FMI2_HEADER) == len(set(FMI2_HEADER)) == 44
    assert len(FMI3_HEADER) == len(set(FMI3_HEADER)) == 75


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_validate_fmu_has_no_problems(fmus, version, model):
    problems = validate_fmu(str(fmus[(version, model)]))
    assert problems == [], problems


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_fmu_layout(fmus, version, model):
    with zipfile.ZipFile(fmus[(version, model)]) as z:
        names = set(z.namelist())
        assert z.testzip() is None  # CRCs of our own zip writer are right
    plat = "linux64" if version == 2 else "x86_64-linux"
    assert "modelDescription.xml" in names
    assert f"binaries/{plat}/{model}.so" in names
    if model == "NnController":
        # NnController drives the two-link arm: it packs every arm scenario, and only those.
        shipped = {
            p.name
            for p in (ROOT / "scenarios").glob("*.toml")
            if tomllib.loads(p.read_text())["plant"]["kind"] == "two_link_arm"
        }
        packed = {n[len("resources/"):] for n in names if n.startswith("resources/")}
        assert shipped and shipped == packed
    md = read_model_description(str(fmus[(version, model)]))
    assert md.fmiVersion == f"{version}.0"
    assert md.coSimulation.modelIdentifier == model
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_exports_every_function_fmpy_binds(unzipped, version, model):
    syms = dynamic_symbols(so_of(unzipped[(version, model)], version, model))
    if version == 2:
        wanted = set(fmpy_bound(FMU2Slave, "fmi2")) | set(fmpy_bound(FMU2Model, "fmi2"))
        header = {"fmi2" + n for n in FMI2_HEADER}
    else:
        wanted = set(fmpy_bound(FMU3Slave, "fmi3")) | set(fmpy_bound(FMU3Model, "fmi3")) | set(fmpy_bound(FMU3ScheduledExecution, "fmi3"))
        header = {"fmi3" + n for n in FMI3_HEADER}
    assert wanted, "introspection of fmpy found nothing"
    assert not sorted(wanted - syms), f"not exported: {sorted(wanted - syms)}"
    assert not sorted(header - syms), f"header functions not exported: {sorted(header - syms)}"
    assert wanted <= header, sorted(wanted - header)
    # one library exports both APIs
    assert {"fmi2" + n for n in FMI2_HEADER} | {"fmi3" + n for n in FMI3_HEADER} <= syms


@pytest.mark.parametrize("version", VERSIONS)
def test_controller_description(fmus, version):
    """Names, units, causalities and the direct feed-through of tau, from the same table in both versions."""
    md = read_model_description(str(fmus[(version, "NnController")]))
    v = {x.name: x for x in md.modelVariables}
    el = (lambda n: [f"{n}[1]", f"{n}[2]"]) if version == 2 else (lambda n: [n])
    for name, unit in [("q", "rad"), ("dq", "rad/s"), ("qd", "rad"), ("dqd", "rad/s"), ("ddqd", "rad/s2")]:
        for e in el(name):
            assert v[e].causality == "input" and v[e].unit == unit, e
    for e in el("tau"):
        assert v[e].causality == "output" and v[e].unit == "N.m"
    for name in ["r_norm", "W_norm", "V_norm"]:
        assert v[name].causality == "output"
    for name in ["Kv", "lambda", "F", "G", "kappa", "Kz", "Zb", "Gamma", "Kp", "Kd", "m1", "m2", "a1", "a2", "g"]:
        assert v[name].causality == "parameter" and v[name].type in ("Real", "Float64"), name
    assert v["scenario"].type == "String" and v["scenario"].start == "ex4_3_1_two_layer_nn"
    assert v["controller"].type == "String"
    assert v["use_external_reference"].type == "Boolean" and v["use_external_reference"].start in ("false", False)
    assert v["hidden"].type in ("Integer", "Int32")
    assert v["hidden"].causality == ("parameter" if version == 2 else "structuralParameter")
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    inputs = sorted(e for n in ["q", "dq", "qd", "dqd", "ddqd"] for e in el(n))
    assert deps[el("tau")[0]] == inputs
    assert deps["W_norm"] == []
    assert md.defaultExperiment.stepSize in ("0.001", 0.001)


@pytest.mark.parametrize("version", VERSIONS)
def test_plant_description(fmus, version):
    md = read_model_description(str(fmus[(version, "TwoLinkArm")]))
    v = {x.name: x for x in md.modelVariables}
    el = (lambda n: [f"{n}[1]", f"{n}[2]"]) if version == 2 else (lambda n: [n])
    for e in el("tau"):
        assert v[e].causality == "input" and v[e].unit == "N.m"
    for e in el("q") + el("dq"):
        assert v[e].causality == "output"
    for e in el("q0") + el("dq0") + ["m1", "m2", "a1", "a2", "g", "substeps"]:
        assert v[e].causality == "parameter", e
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert deps[el("q")[0]] == []  # no direct feed-through: the plant integrates


def test_packager_lists_both_models():
    exe = TARGET / "release" / "fmu-package"
    out = subprocess.run([str(exe), "--lib", str(TARGET / "release" / "libfmi_wrapper.so"), "--list"],
                         capture_output=True, text=True, check=True).stdout
    assert "NnController\t{" in out and "TwoLinkArm\t{" in out
    assert "NnBrunovsky\t{" in out and "VanDerPol\t{" in out
