"""NnController + TwoLinkArm (FMI 2.0) as one FMI 3.0 container FMU, built with fmpy 0.3.32's
container API and run with fmpy.simulate_fmu: Ex 4.3.1 in a single FMU.

    .venv/bin/python fmi-wrapper/examples/python/container.py [--fmu-dir target/fmu] [--out DIR] [--duration 10]
"""

import argparse
import copy
import math
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

ROOT = Path(__file__).resolve().parents[3]


def build_container(controller_fmu, plant_fmu, out_dir, h=0.001):
    """FMI 3.0 container FMU (fmpy.container_fmu): plant.q/dq -> controller.q/dq,
    controller.tau -> plant.tau; outputs q1, q2, tau1, tau2. The connections from the plant
    come first so that the controller's tau is read after its inputs are set."""
    from fmpy.container_fmu import Configuration
    from fmpy.container_fmu.cli import create_container_fmu
    from fmpy.container_fmu.config import Component, Connection
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable, Unknown

    cmd, pmd = read_model_description(str(controller_fmu)), read_model_description(str(plant_fmu))
    assert cmd.fmiVersion == pmd.fmiVersion == "2.0"
    ctrl = Component(name="controller", filename=controller_fmu, modelDescription=cmd)
    plant = Component(name="plant", filename=plant_fmu, modelDescription=pmd)
    cv = {v.name: v for v in cmd.modelVariables}
    pv = {v.name: v for v in pmd.modelVariables}

    md = ModelDescription()
    md.fmiVersion = "3.0"
    md.modelName = "NnArmLoop"
    md.instantiationToken = "{6d1f3a8e-2b7c-4e0a-9c5d-1f2e3a4b5c6d}"
    md.coSimulation = CoSimulation()
    md.coSimulation.modelIdentifier = "container_fmu"
    md.coSimulation.fixedInternalStepSize = h
    md.defaultExperiment = DefaultExperiment()
    md.defaultExperiment.startTime = "0.0"
    md.defaultExperiment.stopTime = "10.0"
    md.defaultExperiment.stepSize = str(h)

    def output(name):
        v = ModelVariable(type="Float64", variability="continuous", causality="output", name=name)
        v.initial = "calculated"
        md.modelVariables.append(v)
        u = Unknown(variable=v)
        u.dependencies, u.dependenciesKind = [], []
        md.outputs.append(u)
        md.initialUnknowns.append(Unknown(variable=v))
        return v

    md.modelVariables.append(ModelVariable(type="Float64", variability="continuous", causality="independent", name="time"))
    outs = {n: output(n) for n in ["q1", "q2", "tau1", "tau2"]}

    def f64(v):
        # fmpy quirk: write_configuration() maps "Real" -> "Float64" for variable mappings but
        # not for connections, and the container binary rejects "Real": pass a retyped copy.
        c = copy.copy(v)
        c.type = "Float64"
        return c

    connections = [
        Connection(startElement=plant, startConnectors=[f64(pv[n])], endElement=ctrl, endConnectors=[cv[n]])
        for n in ["q[1]", "q[2]", "dq[1]", "dq[2]"]
    ] + [
        Connection(startElement=ctrl, startConnectors=[f64(cv[n])], endElement=plant, endConnectors=[pv[n]])
        for n in ["tau[1]", "tau[2]"]
    ]
    config = Configuration(
        parallelDoStep=False,
        modelDescription=md,
        components=[ctrl, plant],
        connections=connections,
        variableMappings={
            outs["q1"]: [(plant, pv["q[1]"])], outs["q2"]: [(plant, pv["q[2]"])],
            outs["tau1"]: [(ctrl, cv["tau[1]"])], outs["tau2"]: [(ctrl, cv["tau[2]"])],
        },
    )
    unzipdir = Path(out_dir) / "container_build"
    unzipdir.mkdir()
    filename = Path(out_dir) / "NnArmLoop.fmu"
    create_container_fmu(config, unzipdir, filename)
    return filename


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "target" / "fmu")
    ap.add_argument("--out", type=Path, default=Path("."))
    ap.add_argument("--duration", type=float, default=10.0)
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    fmu = build_container(a.fmu_dir / "NnController.fmu", a.fmu_dir / "TwoLinkArm.fmu", a.out)
    res = simulate_fmu(str(fmu), stop_time=a.duration, step_size=0.001, output_interval=0.001,
                       output=["q1", "q2", "tau1", "tau2"])
    late = res["time"] >= a.duration / 2
    t = res["time"][late]
    e1 = np.max(np.abs(np.sin(t) - res["q1"][late]))
    e2 = np.max(np.abs(np.cos(t) - res["q2"][late]))
    print(f"{fmu}: {len(res)} rows; max |e| over the second half: {e1:.4f} / {e2:.4f} rad")
    assert math.isfinite(e1) and math.isfinite(e2)


if __name__ == "__main__":
    main()
