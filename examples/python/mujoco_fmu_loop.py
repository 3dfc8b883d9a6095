"""The NnController FMU (FMI 2.0, fmpy) closing the loop around a MuJoCo arm in one Python loop.

The master keeps the sampled-data contract of docs/semantics.md: at t_k it sets the
controller's inputs q[i], dq[i] from MuJoCo's state, reads tau_k (direct feed-through), steps
MuJoCo over one period with tau_k held (MuJoCo's RK4, `--substeps` steps of h/substeps), then
DoSteps the controller. The arm starts at the model's qpos0, at rest. The joint count comes from the MJCF model and must be the FMU's (its
inputs q[1..n]). With robots/two_link.xml (the twin of the book's arm) and the FMU of
ex4_3_1_two_layer_nn this is Ex 4.3.1 on MuJoCo: its trajectory equals
`plant-service simulate scenarios/ex4_3_1_two_layer_nn.toml` to the integrators' rounding.

    PYTHONPATH=examples/python .venv/bin/python examples/python/mujoco_fmu_loop.py \\
        robots/two_link.xml [--fmu target/fmu/NnController.fmu] [--duration 10] [--csv FILE]

Prints the steps, the largest ‖r‖ (the filtered tracking error r = ė + Λe the controller
reports) over the second half and |W|, |V| at the end. Exit 2 for a bad model or FMU.
"""

import argparse
import csv
import sys
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from nncontrol_plant.arm import ModelError, MujocoArm

ROOT = Path(__file__).resolve().parents[2]


def fmu_joints(variables):
    """n of an arm controller FMU: its inputs q[1..n]."""
    n = 0
    while f"q[{n + 1}]" in variables:
        n += 1
    return n


def run(model, fmu_path, duration, substeps=1, csv_path=None):
    """The closed loop for `duration` s at the FMU's step size; returns (steps, largest ‖r‖
    over the second half, [|W|, |V|] at the end)."""
    md = read_model_description(str(fmu_path))
    variables = {v.name: v.valueReference for v in md.modelVariables}
    n = fmu_joints(variables)
    arm = MujocoArm(model, "rk4")
    if n != arm.n:
        raise ModelError(f"the MuJoCo model {model} has {arm.n} joints "
                         f"({', '.join(arm.joint_names)}), the FMU {fmu_path} {n} (q[1..{n}])")
    h = float(md.defaultExperiment.stepSize)
    ctrl = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path)),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName="controller")
    ctrl.instantiate()
    ctrl.setupExperiment(startTime=0.0)
    ctrl.enterInitializationMode()
    ctrl.exitInitializationMode()
    x_refs = [variables[f"q[{i}]"] for i in range(1, n + 1)] + \
             [variables[f"dq[{i}]"] for i in range(1, n + 1)]
    tau_refs = [variables[f"tau[{i}]"] for i in range(1, n + 1)]
    arm.start(arm.initial_state(), h, substeps)
    steps = round(duration / h)
    worst_r = 0.0
    writer = None
    out = open(csv_path, "w", newline="") if csv_path else None
    if out:
        writer = csv.writer(out)
        writer.writerow(["t", *[f"q{i}" for i in range(1, n + 1)],
                         *[f"dq{i}" for i in range(1, n + 1)],
                         *[f"tau{i}" for i in range(1, n + 1)]])
    try:
        for k in range(steps + 1):
            t = k * h
            x = arm.state()
            ctrl.setReal(x_refs, x)
            tau = ctrl.getReal(tau_refs)
            if writer:
                writer.writerow([repr(t), *map(repr, x), *map(repr, tau)])
            if t >= duration / 2:
                worst_r = max(worst_r, ctrl.getReal([variables["r_norm"]])[0])
            if k == steps:
                break
            arm.step(tau)
            ctrl.doStep(t, h)
        w = ctrl.getReal([variables["W_norm"], variables["V_norm"]])
    finally:
        if out:
            out.close()
        ctrl.terminate()
        ctrl.freeInstance()
    return steps, worst_r, w


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", help="MJCF model, e.g. robots/two_link.xml")
    ap.add_argument("--fmu", type=Path, default=ROOT / "target" / "fmu" / "NnController.fmu")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--substeps", type=int, default=1,
                    help="MuJoCo RK4 steps per control period (the scenario's run.substeps)")
    ap.add_argument("--csv", help="write t, q, dq, tau of every sample here")
    a = ap.parse_args()
    try:
        steps, worst_r, (w, v) = run(a.model, a.fmu, a.duration, a.substeps, a.csv)
    except ModelError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{steps} steps; largest ||r|| over the second half: {worst_r:.4f}; "
          f"|W| = {w:.3f}, |V| = {v:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
