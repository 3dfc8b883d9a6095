"""A MuJoCo arm as the plant process of an nncontrol run.

    python -m nncontrol_plant.mujoco robots/two_link.xml --scenario SCENARIO.toml --run-id ID

takes the place of `plant-service serve SCENARIO --run-id ID`: the unchanged
`controller-service SCENARIO --run-id ID` drives the MuJoCo model over iceoryx2 (wire contract:
docs/reference/wire-contract.md; guide: docs/guide/foreign-plant.md). The run's numbers (the
scenario fingerprint, period, sub-steps, steps, initial state) come from
`plant-service contract SCENARIO`, so no TOML is read here.

The model is stepped as `nncontrol_plant.arm` says: MuJoCo's RK4 with `run.substeps` steps of
h / substeps per period, the Rust plant's own scheme.

Exit codes as plant-service serve: 0 completed, 1 controller lost or an iceoryx2 failure,
2 bad input or a mismatch refused, 3 diverged, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Optional

from . import wire
from .arm import ModelError, MujocoArm
from .wire import (ABORT, COMMAND_REJECTED_STATE, MAX_INPUT_DIM, STATE_END,
                   CommandMsg, Reason, StateMsg, WireError)

EXIT_COMPLETED, EXIT_LOST, EXIT_REFUSED, EXIT_DIVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class PlantError(Exception):
    """Bad input (model, contract, arguments): exit 2 with this message."""


# -- the run's contract ----------------------------------------------------------------------

def find_plant_service(given: Optional[str]) -> str:
    """`--plant-service`, else $NNCONTROL_PLANT_SERVICE, else `plant-service` on PATH, else
    the workspace's target/release/plant-service (this file lies in examples/python/)."""
    for candidate in (given, os.environ.get("NNCONTROL_PLANT_SERVICE"),
                      shutil.which("plant-service")):
        if candidate:
            return candidate
    root = Path(__file__).resolve().parents[3]
    target = Path(os.environ.get("CARGO_TARGET_DIR", root / "target"))
    built = (target if target.is_absolute() else root / target) / "release" / "plant-service"
    if built.is_file():
        return str(built)
    raise PlantError("cannot find plant-service (for the run's contract): pass --plant-service "
                     "PATH, set NNCONTROL_PLANT_SERVICE, put it on PATH, or pass --contract FILE")


def load_contract(args) -> dict:
    """The contract JSON of `plant-service contract` (run now, or read from --contract)."""
    if args.contract:
        try:
            text = Path(args.contract).read_text()
        except OSError as e:
            raise PlantError(f"cannot read the contract {args.contract}: {e.strerror}") from e
        origin = args.contract
    else:
        exe = find_plant_service(args.plant_service)
        cmd = [exe, "contract", str(args.scenario)]
        if args.period is not None:
            cmd += ["--period", args.period]
        if args.duration is not None:
            cmd += ["--duration", args.duration]
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        except OSError as e:
            raise PlantError(f"cannot run {exe}: {e.strerror}") from e
        if r.returncode != 0:
            why = r.stderr.strip().removeprefix("error: ")
            raise PlantError(why or f"{' '.join(cmd)} exited with {r.returncode}")
        text, origin = r.stdout, " ".join(cmd)
    try:
        contract = json.loads(text)
        contract["fingerprint_value"] = int(contract["fingerprint"], 16)
        for key in ("scenario", "period", "substeps", "steps", "mode", "state_names",
                    "input_names", "initial_state", "messages"):
            contract[key]
    except (ValueError, KeyError, TypeError) as e:
        raise PlantError(f"{origin}: not a run contract ({e!r})") from e
    h, substeps, steps = contract["period"], contract["substeps"], contract["steps"]
    x0 = contract["initial_state"]
    bad = None
    if not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
        bad = f"period = {h!r} (a finite number of seconds > 0)"
    elif not (isinstance(substeps, int) and substeps >= 1):
        bad = f"substeps = {substeps!r} (an integer >= 1)"
    elif not (isinstance(steps, int) and steps >= 0):
        bad = f"steps = {steps!r} (an integer >= 0)"
    elif len(x0) != len(contract["state_names"]) or not all(
            isinstance(v, (int, float)) and math.isfinite(v) for v in x0):
        bad = f"initial_state = {x0!r} ({len(contract['state_names'])} finite numbers)"
    if bad:
        raise PlantError(f"{origin}: {bad}")
    ours = {"state": (StateMsg.type_name(), 264), "command": (CommandMsg.type_name(), 176)}
    for side, (name, size) in ours.items():
        theirs = contract["messages"][side]
        if (theirs["type_name"], theirs["size"]) != (name, size):
            raise PlantError(
                f"schema version mismatch: this plant speaks {name} ({size} bytes), the "
                f"scenario's binaries {theirs['type_name']} ({theirs['size']} bytes); use the "
                "nncontrol_plant of the same version")
    return contract


# -- the run ---------------------------------------------------------------------------------

class Stats:
    def __init__(self):
        self.stale = self.rejected = self.seq_gaps = 0
        self.missed_deadlines = self.safe_torque_steps = 0


def run(args) -> int:
    try:
        arm = MujocoArm(args.model, args.integrator)
        contract = load_contract(args)
    except (ModelError, PlantError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_REFUSED
    n = arm.n
    n_x, n_u = len(contract["state_names"]), len(contract["input_names"])
    if (n_x, n_u) != (2 * n, n):
        print(f"error: the MuJoCo model {args.model} has {n} joints "
              f"({', '.join(arm.joint_names)}), the scenario {contract['scenario']}'s plant "
              f"{n_u} ({', '.join(contract['input_names'])}; {n_x} states): give the MJCF "
              "twin of the scenario's arm", file=sys.stderr)
        return EXIT_REFUSED
    gravity = contract.get("gravity")
    if gravity is not None:
        ours = [float(g) for g in arm.model.opt.gravity]
        if any(abs(a - b) > 1e-12 * max(1.0, abs(b)) for a, b in zip(ours, gravity)):
            print(f"error: the MuJoCo model {args.model} has gravity {ours}, the scenario "
                  f"{contract['scenario']}'s plant {gravity} (plant.gravity): make them the "
                  "same", file=sys.stderr)
            return EXIT_REFUSED
    mode = args.mode or contract["mode"]
    h, substeps, steps = float(contract["period"]), int(contract["substeps"]), int(contract["steps"])
    run_id = args.run_id or contract["scenario"]
    peer_timeout = args.peer_timeout if args.peer_timeout is not None else (
        5.0 if mode == "realtime" else 2.0)
    out = Path(args.out) if args.out else Path("results") / run_id / "plant"
    arm.start(contract["initial_state"], h, substeps)
    interrupt = wire.Interrupt()
    try:
        namespace = contract.get("iceoryx2")
        if namespace is not None:
            wire.use_namespace(namespace["root_path"], namespace["prefix"])
        node = wire.create_node(wire.node_name("plant", run_id, mode, contract["scenario"],
                                               os.getpid()))
        link = wire.PlantLink(node, run_id, args.wait)
    except WireError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    try:
        out.mkdir(parents=True, exist_ok=True)
        csv = open(out / "trajectory.csv", "w")
    except OSError as e:
        print(f"error: cannot write {out}: {e.strerror}", file=sys.stderr)
        return EXIT_REFUSED
    csv.write(",".join(["k", "t", *contract["state_names"], *contract["input_names"]]) + "\n")
    stats = Stats()
    print(f"mujoco plant: {arm.path} ({n} joints) for {contract['scenario']}, run {run_id}, "
          f"{mode}, --wait {args.wait}; waiting for the controller", file=sys.stderr)
    samples = 0
    outcome = link.wait_for_peer(args.connect_timeout, interrupt)
    started = time.monotonic()
    if outcome == wire.MESSAGE:
        try:
            end, samples = loop(link, arm, contract, mode, args.wait, peer_timeout, interrupt,
                                stats, csv)
        except Exception as e:  # iceoryx2 or MuJoCo failed: end as a fault, outputs written
            end = (EXIT_LOST, Reason.FAULT, f"fault: {e!r}")
    elif outcome == wire.INTERRUPTED:
        end = (EXIT_INTERRUPTED, Reason.INTERRUPTED, "interrupted (SIGINT/SIGTERM)")
    else:
        end = (EXIT_LOST, Reason.PEER_LOST, f"no controller connected to run {run_id} over "
               f"iceoryx2 within {args.connect_timeout:.1f} s")
    code, reason, ended = end
    last = StateMsg(seq=samples, t=samples * h, steps=steps,
                    scenario_fingerprint=contract["fingerprint_value"],
                    wait_strategy=wire.WAIT_CODES[args.wait],
                    flags=STATE_END if code == EXIT_COMPLETED else ABORT, reason=reason)
    try:
        link.send(last)
    except Exception as e:
        print(f"mujoco plant: could not send the final state: {e!r}", file=sys.stderr)
    loop_s = time.monotonic() - started
    csv.close()
    summary = {
        "side": "plant", "plant": "mujoco", "model": arm.path, "joints": arm.joint_names,
        "scenario": contract["scenario"], "run_id": run_id, "mode": mode, "wait": args.wait,
        "transport": "iceoryx2", "ended": ended, "exit_code": code, "samples": samples,
        "steps": steps, "period_s": h, "substeps": substeps,
        "integrator": "RK4" if args.integrator == "rk4" else "the model's",
        "stale_messages": stats.stale, "rejected_messages": stats.rejected,
        "seq_gaps": stats.seq_gaps, "missed_deadlines": stats.missed_deadlines,
        "safe_torque_steps": stats.safe_torque_steps, "loop_s": loop_s,
    }
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    tmp.replace(out / "summary.json")
    if code != EXIT_COMPLETED:
        print(f"mujoco plant: applying the safe torque (zero) and stopping: {ended}",
              file=sys.stderr)
    return code


def peer_abort(c: CommandMsg, k: int, contract: dict):
    """How the run ends when the controller sends ABORT before answering state k."""
    if c.reason == Reason.MISMATCH_PERIOD:
        return (EXIT_REFUSED, Reason.MISMATCH, "the controller runs another control period than "
                f"this plant's run.period = {contract['period']} s: pass the same --period to "
                "both sides (or to neither)")
    if c.reason == Reason.MISMATCH_SUBSTEPS:
        return (EXIT_REFUSED, Reason.MISMATCH, "the controller runs another run.substeps than "
                f"this plant's {contract['substeps']}: use the same scenario on both sides")
    if c.reason == Reason.MISMATCH_WAIT:
        return (EXIT_REFUSED, Reason.MISMATCH, "the controller uses another --wait strategy: "
                "use the same on both sides")
    if c.reason in Reason.MISMATCHES:
        return (EXIT_REFUSED, Reason.MISMATCH, "the controller runs a different scenario than "
                f"this plant's {contract['scenario']} (fingerprint {contract['fingerprint']}): "
                "use the same scenario on both sides")
    if c.reason == Reason.DIVERGED:
        return (EXIT_DIVERGED, Reason.DIVERGED, f"diverged at t = {k * contract['period']}: a "
                "value the controller computed became non-finite")
    return (EXIT_LOST, Reason.PEER_LOST, f"the controller {Reason.describe(c.reason)} and "
            f"stopped before answering state {k}")


def loop(link, arm, contract, mode, wait, peer_timeout, interrupt, stats, csv):
    """The sampled-data loop of plant-service serve (docs/reference/wire-contract.md,
    "Handshake"); returns ((exit code, reason, ended), samples recorded)."""
    h, substeps, steps = float(contract["period"]), int(contract["substeps"]), int(contract["steps"])
    fingerprint = contract["fingerprint_value"]
    n, n_x = arm.n, 2 * arm.n
    realtime = mode == "realtime"
    wait_code = wire.WAIT_CODES[wait]
    u = [0.0] * n
    t_start = time.monotonic_ns() + 2_000_000
    period_ns = h * 1e9

    def deadline(k):
        return t_start + int(round(k * period_ns))

    def publish(k, x):
        bad = next((i for i, v in enumerate(x) if not math.isfinite(v)), None)
        if bad is not None:
            return (EXIT_DIVERGED, Reason.DIVERGED, f"diverged at t = {k * h}: "
                    f"{contract['state_names'][bad]} = {x[bad]} (the MuJoCo state)")
        msg = StateMsg(seq=k, t=k * h, steps=steps, scenario_fingerprint=fingerprint,
                       wait_strategy=wait_code, dim=n_x, period=h, substeps=substeps)
        msg.x[:n_x] = x
        msg.send_time_ns = time.monotonic_ns()
        link.send(msg)
        return None

    missed_in_a_row = 0
    silent_since = None
    last_death_check = time.monotonic()
    x = arm.state()
    for k in range(steps + 1):
        if interrupt.requested:
            return (EXIT_INTERRUPTED, Reason.INTERRUPTED, "interrupted (SIGINT/SIGTERM)"), k
        if realtime:
            woke = wait_until(deadline(k), wait)
        if realtime or k == 0:
            fault = publish(k, x)
            if fault:
                return fault, k
        counts = {"stale": 0, "ahead": 0}

        def accept(c):
            ok = c.seq == k or c.flags & ABORT != 0
            if c.seq < k:
                counts["stale"] += 1
            elif not ok:
                counts["ahead"] += 1
            return ok

        if realtime:
            outcome, c = link.wait_for(deadline(k + 1), accept, interrupt)
            # a command held only after the step's deadline is a missed deadline: dropped
            if outcome == wire.MESSAGE and not c.flags & ABORT and (
                    time.monotonic_ns() > deadline(k + 1) or woke > deadline(k + 1)):
                counts["stale"] += 1
                outcome = wire.TIMED_OUT
        else:
            outcome, c = link.wait_for(None, accept, interrupt, silence_s=peer_timeout)
        stats.stale += counts["stale"]
        stats.seq_gaps += counts["ahead"]
        if outcome == wire.MESSAGE and c.flags & ABORT:
            return peer_abort(c, k, contract), k
        if outcome == wire.MESSAGE:
            silent_since = None
            missed_in_a_row = 0
            finite = c.dim <= MAX_INPUT_DIM and all(math.isfinite(c.u[i]) for i in range(c.dim))
            if c.flags & COMMAND_REJECTED_STATE or not finite or c.dim != n:
                stats.rejected += 1
                print(f"mujoco plant: rejected a command at k = {k} (non-finite or dim "
                      f"{c.dim}, not {n}); holding the previous one", file=sys.stderr)
            else:
                u = list(c.u[:n])
        elif outcome == wire.TIMED_OUT and realtime:
            stats.missed_deadlines += 1
            missed_in_a_row += 1
            if missed_in_a_row >= 2:
                u = [0.0] * n
                stats.safe_torque_steps += 1
            now = time.monotonic()
            silent_since = silent_since or now
            # the death check reads iceoryx2's node files: at most every LIVENESS_CHECK, or a
            # plant that fell behind would never catch up
            look = now - last_death_check >= wire.LIVENESS_CHECK_NS / 1e9
            if look:
                last_death_check = now
            if look and link.peer_dead():
                return (EXIT_LOST, Reason.PEER_LOST, "the controller process died "
                        f"({link.dead_peer()}) before answering state {k}"), k
            if now - silent_since >= peer_timeout:
                return (EXIT_LOST, Reason.PEER_LOST, "the controller stopped answering: no "
                        f"command for {peer_timeout * 1e3:.0f} ms (from state {k})"), k
        elif outcome == wire.TIMED_OUT:
            return (EXIT_LOST, Reason.PEER_LOST, "the controller stopped answering: no command "
                    f"for state {k} within {peer_timeout * 1e3:.0f} ms"), k
        elif outcome == wire.PEER_DIED:
            return (EXIT_LOST, Reason.PEER_LOST, "the controller process died "
                    f"({link.dead_peer()}) before answering state {k}"), k
        elif outcome == wire.PEER_LEFT:
            return (EXIT_LOST, Reason.PEER_LOST, "the controller closed its connection before "
                    f"answering state {k}"), k
        else:
            return (EXIT_INTERRUPTED, Reason.INTERRUPTED, "interrupted (SIGINT/SIGTERM)"), k
        csv.write(f"{k},{k * h!r}," + ",".join(repr(v) for v in x) + ","
                  + ",".join(repr(v) for v in u) + "\n")
        if k < steps:
            arm.step(u)
            if arm.diverged:
                return (EXIT_DIVERGED, Reason.DIVERGED, f"diverged at t = {(k + 1) * h}: MuJoCo "
                        "found a non-finite or huge position, velocity or acceleration "
                        "(mjWARN_BADQPOS/BADQVEL/BADQACC) and reset its state"), k + 1
            x = arm.state()
            if not realtime:
                fault = publish(k + 1, x)
                if fault:
                    return fault, k + 1
    return (EXIT_COMPLETED, Reason.NONE, "completed"), steps + 1


def wait_until(deadline_ns: int, wait: str) -> int:
    """Waits until `deadline_ns` (CLOCK_MONOTONIC); returns when it woke (ns)."""
    while True:
        now = time.monotonic_ns()
        left = deadline_ns - now
        if left <= 0:
            return now
        if wait == "event" and left > 200_000:
            time.sleep((left - 150_000) / 1e9)
        elif wait != "spin":
            time.sleep(0)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m nncontrol_plant.mujoco",
        description="A MuJoCo model as the plant process of an nncontrol run: the unchanged "
                    "`controller-service SCENARIO --run-id ID` drives it over iceoryx2 "
                    "(docs/guide/foreign-plant.md). Exit codes: 0 completed, 1 controller lost, "
                    "2 bad input or mismatch, 3 diverged, 130 interrupted.")
    p.add_argument("model", help="MJCF model (e.g. robots/two_link.xml): its hinge/slide joints "
                                 "in model order are q1..qn")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--scenario", help="the controller's scenario file; its contract "
                                        "(fingerprint, period, steps, initial state) comes from "
                                        "`plant-service contract`")
    src.add_argument("--contract", help="a JSON file written by `plant-service contract "
                                        "SCENARIO` (no plant-service needed at run time)")
    p.add_argument("--run-id", help="run id naming the iceoryx2 services (nncontrol/<ID>/...); "
                                    "default: the scenario name")
    p.add_argument("--mode", choices=["lockstep", "realtime"],
                   help="timing mode; default: the scenario's run.mode")
    p.add_argument("--wait", choices=list(wire.WAIT_CODES), default="spin-yield",
                   help="wait strategy, the controller's (default spin-yield)")
    p.add_argument("--period", help="override run.period (as plant-service's --period; the "
                                     "controller needs the same)")
    p.add_argument("--duration", help="override run.duration (as plant-service's --duration)")
    p.add_argument("--connect-timeout", type=float, default=30.0,
                   help="seconds to wait for the controller (default 30)")
    p.add_argument("--peer-timeout", type=float,
                   help="seconds the controller may stay silent (default 2 lockstep, 5 realtime)")
    p.add_argument("--integrator", choices=["rk4", "model"], default="rk4",
                   help="rk4 (default): MuJoCo's RK4 with run.substeps steps of h/substeps per "
                        "period, the Rust plant's scheme; model: the MJCF's own integrator")
    p.add_argument("--plant-service", help="the plant-service binary that prints the contract")
    p.add_argument("--out", help="output folder (trajectory.csv, summary.json); default "
                                 "results/<run id>/plant")
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
