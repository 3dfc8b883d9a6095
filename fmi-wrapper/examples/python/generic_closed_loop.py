"""A generic FMU pair (any scenario, variables computed from it): Ex 5.4.1's RLED arm with the
NN backstepping controller, RledBacksteppingController + RledBacksteppingPlant (FMI 2.0). The
plant's outputs and the controller's inputs have the same names, and back; the period is the
FMU's DefaultExperiment step (0.2 ms).

    .venv/bin/python fmi-wrapper/examples/python/generic_closed_loop.py [--fmu-dir target/fmu] [--duration 1]
"""

import argparse
from pathlib import Path

# [readme: generic]
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def load(path, name):
    md, d = read_model_description(str(path)), extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, md, {v.name: v.valueReference for v in md.modelVariables}


def run(fmu_dir, duration):
    """The closed loop for `duration` s: {name: value} of the plant's outputs at the end."""
    ctrl, cmd, cv = load(fmu_dir / "RledBacksteppingController.fmu", "controller")
    plant, pmd, pv = load(fmu_dir / "RledBacksteppingPlant.fmu", "plant")
    x_names = [v.name for v in pmd.modelVariables if v.causality == "output"]  # q1 … i2
    u_names = [v.name for v in pmd.modelVariables if v.causality == "input"]  # ue1, ue2
    h = float(cmd.defaultExperiment.stepSize)  # 0.2 ms
    for k in range(round(duration / h)):
        t = k * h
        ctrl.setReal([cv[n] for n in x_names], plant.getReal([pv[n] for n in x_names]))
        plant.setReal([pv[n] for n in u_names], ctrl.getReal([cv[n] for n in u_names]))
        plant.doStep(t, h)
        ctrl.doStep(t, h)
    x = dict(zip(x_names, plant.getReal([pv[n] for n in x_names])))
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()
    return x
# [/readme: generic]


ROOT = Path(__file__).resolve().parents[3]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "target" / "fmu")
    ap.add_argument("--duration", type=float, default=1.0)
    a = ap.parse_args()
    x = run(a.fmu_dir, a.duration)
    print(f"after {a.duration:g} s: " + ", ".join(f"{n} = {v:.4f}" for n, v in x.items()))


if __name__ == "__main__":
    main()
