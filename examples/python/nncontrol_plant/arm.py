"""A MuJoCo model as an arm plant: x = [q1..qn, q̇1..q̇n], u = the n joint torques, one
control period at a time (used by the plant process `nncontrol_plant.mujoco` and by the fmpy
example examples/python/mujoco_fmu_loop.py). Needs only `mujoco`.

Each period h the torque is held (zero-order hold) over `substeps` MuJoCo steps of h/substeps;
with `integrator="rk4"` that is MuJoCo's classical RK4, the Rust plant's own scheme
(`run.substeps` RK4 sub-steps of a held input), so the two differ by rounding and by the
models' differences only, not by the integrator.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco

# the most joints a message carries (MAX_INPUT_DIM of docs/reference/wire-contract.md)
MAX_JOINTS = 12


class ModelError(Exception):
    """An MJCF model that cannot be an arm plant (missing, unreadable, unsupported)."""


def _warning_to_stderr(message: str) -> None:
    # MuJoCo's default handler appends its warnings to MUJOCO_LOG.TXT in the working directory;
    # here they go to stderr, and the divergence they announce is acted on in MujocoArm.step.
    print(f"mujoco: {message}", file=sys.stderr)


class MujocoArm:
    """The MJCF model as the plant: x = [q1..qn, q̇1..q̇n] over its n hinge/slide joints in
    model order, u = the n joint torques (forces), applied through one motor per joint when the
    model has actuators (their gear and ctrlrange apply: the twins' effort limits) or as
    generalized forces when it has none."""

    def __init__(self, path: str, integrator: str):
        self.mj = mujoco
        mujoco.set_mju_user_warning(_warning_to_stderr)
        p = Path(path)
        if not p.is_file():
            raise ModelError(f"MJCF model {path}: no such file")
        try:
            self.model = mujoco.MjModel.from_xml_path(str(p))
        except Exception as e:  # mujoco raises ValueError with the parser's message
            raise ModelError(f"MJCF model {path}: {e}") from e
        m = self.model
        self.path = str(p)
        names = []
        for j in range(m.njnt):
            kind = int(m.jnt_type[j])
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint #{j}"
            if kind not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise ModelError(f"MJCF model {path}: joint {name!r} is a "
                                 f"{mujoco.mjtJoint(kind).name.removeprefix('mjJNT_').lower()} joint; an arm plant has hinge and "
                                 "slide joints only")
            names.append(name)
        self.joint_names = names
        self.n = len(names)
        if self.n == 0:
            raise ModelError(f"MJCF model {path}: no joints")
        if self.n > MAX_JOINTS:
            raise ModelError(f"MJCF model {path}: {self.n} joints, more than a message carries "
                             f"({MAX_JOINTS})")
        self.qpos = [int(m.jnt_qposadr[j]) for j in range(self.n)]
        self.dof = [int(m.jnt_dofadr[j]) for j in range(self.n)]
        # actuator a drives joint self.act_joint[a]
        self.act = None
        if m.nu:
            act = [None] * self.n
            for a in range(m.nu):
                aname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"actuator #{a}"
                motor = (int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)
                         and int(m.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE)
                         and int(m.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
                         and int(m.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_NONE))
                if not motor:
                    raise ModelError(f"MJCF model {path}: actuator {aname!r} is not a <motor> "
                                     "on a joint; give one motor per joint, or none")
                j = int(m.actuator_trnid[a, 0])
                if act[j] is not None:
                    raise ModelError(f"MJCF model {path}: joint {names[j]!r} has two motors")
                act[j] = (a, float(m.actuator_gear[a, 0]) * float(m.actuator_gainprm[a, 0]))
            missing = [names[j] for j in range(self.n) if act[j] is None]
            if missing:
                raise ModelError(f"MJCF model {path}: no motor on joint(s) {', '.join(missing)}; "
                                 "give one motor per joint, or none")
            self.act = act
        if integrator == "rk4":
            m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        self.data = mujoco.MjData(m)
        w = mujoco.mjtWarning
        self.bad_warnings = [int(w.mjWARN_BADQPOS), int(w.mjWARN_BADQVEL), int(w.mjWARN_BADQACC)]
        self.bad_count = 0
        # set when MuJoCo reset a diverged state (see step)
        self.diverged = False

    def initial_state(self) -> list[float]:
        """The model's own start: its reference configuration qpos0, at rest."""
        return [float(self.model.qpos0[a]) for a in self.qpos] + [0.0] * self.n

    def start(self, x0, h: float, substeps: int) -> None:
        self.model.opt.timestep = h / substeps
        self.substeps = substeps
        for i in range(self.n):
            self.data.qpos[self.qpos[i]] = x0[i]
            self.data.qvel[self.dof[i]] = x0[self.n + i]
        self.mj.mj_forward(self.model, self.data)

    def state(self) -> list[float]:
        d = self.data
        return [float(d.qpos[a]) for a in self.qpos] + [float(d.qvel[a]) for a in self.dof]

    def step(self, u) -> None:
        d = self.data
        if self.act is None:
            for i in range(self.n):
                d.qfrc_applied[self.dof[i]] = u[i]
        else:
            for i, (a, gain) in enumerate(self.act):
                d.ctrl[a] = u[i] / gain
        self.mj.mj_step(self.model, d, nstep=self.substeps)
        # MuJoCo answers a non-finite or huge (> 1e10) position, velocity or acceleration by
        # resetting the state to qpos0 (warnings mjWARN_BADQPOS/BADQVEL/BADQACC), which would
        # pass for a valid state: it is a divergence.
        bad = sum(d.warning[w].number for w in self.bad_warnings)
        if bad > self.bad_count:
            self.bad_count = bad
            self.diverged = True
