"""The MuJoCo plant process (examples/python/nncontrol_plant, iceoryx2's Python bindings) under
the real, unchanged `controller-service`, and the fmpy example closing the loop between the
NnController FMU and MuJoCo.

The arm is the book's two-link arm: the scenario is Ex 4.3.1 with `[plant] kind = "urdf"` on
robots/two_link.urdf, the MuJoCo model its twin robots/two_link.xml. Both plants integrate with
classical RK4 over `run.substeps` sub-steps of a held torque (MuJoCo's RK4 integrator, its
timestep set to h/substeps), so the runs differ only by rounding (another dynamics algorithm)
and by the twin's 1e-12 kg m² stand-in inertias (M off by ~2e-13 relative): over 10 s the
states of the two agree to ~2e-13 rad and ~4e-12 rad/s (measured), the torques to ~2e-10 N m.
The bounds below (1e-9 rad, 1e-8 rad/s, 1e-6 N m) leave three orders of magnitude for other
summation orders, and are still far below anything a controller or a model error would make.
"""

import csv
import ctypes
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from itertools import count
from pathlib import Path

import iceoryx2 as iox
import pytest

from conftest import ROOT, TARGET

PLANT_SERVICE = TARGET / "release" / "plant-service"
CONTROLLER = TARGET / "release" / "controller-service"
EXAMPLES = ROOT / "examples" / "python"
ROBOTS = ROOT / "robots"
FMU = TARGET / "fmu" / "NnController.fmu"

Q_TOL, DQ_TOL, TAU_TOL = 1e-9, 1e-8, 1e-6
# Ex 4.3.1's own late error on this arm (plant-service simulate: 0.016 / 0.040 rad over
# t >= 5 s of the 10 s run) is what the MuJoCo plant must reproduce; 0.05 rad is the level the
# book's Fig. 4.3.x run settles to and a regression of the loop would exceed it.
LATE_BOUND = 0.05
_ids = count()


def run_id(tag):
    return f"mj-{tag}-{os.getpid()}-{next(_ids)}"


def env():
    e = dict(os.environ)
    e["PYTHONPATH"] = str(EXAMPLES) + os.pathsep + e.get("PYTHONPATH", "")
    e["NNCONTROL_PLANT_SERVICE"] = str(PLANT_SERVICE)
    return e


def urdf_scenario(tmp_path, joints_file="two_link.urdf", tweak=None):
    """Ex 4.3.1 with its plant replaced by the URDF arm (absolute path: the file lies in tmp)."""
    text = (ROOT / "scenarios" / "ex4_3_1_two_layer_nn.toml").read_text()
    start, end = text.index("[plant]"), text.index("[reference]")
    plant = (f'[plant]\nkind = "urdf"\nfile = "{ROBOTS / joints_file}"\n'
             "gravity = [0.0, -9.8, 0.0]\nq0 = [0.0, 0.0]\ndq0 = [0.0, 0.0]\n\n")
    text = text[:start] + plant + text[end:]
    if tweak:
        text = tweak(text)
    path = tmp_path / ("ex4_3_1_urdf.toml" if tweak is None else "ex4_3_1_urdf_variant.toml")
    path.write_text(text)
    return path


def start_plant(model, rid, out, *args, scenario=None, contract=None):
    for exe in (PLANT_SERVICE, CONTROLLER):
        assert exe.is_file(), f"{exe} is missing (the workspace build makes it)"
    source = ["--scenario", str(scenario)] if contract is None else ["--contract", str(contract)]
    return subprocess.Popen(
        [sys.executable, "-m", "nncontrol_plant.mujoco", str(model), *source, "--run-id", rid,
         "--out", str(out), "--connect-timeout", "20", *args],
        env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def start_controller(scenario, rid, out, *args):
    return subprocess.Popen(
        [str(CONTROLLER), str(scenario), "--run-id", rid, "--out", str(out),
         "--connect-timeout", "20", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc, timeout=120):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"{proc.args[:3]} hung: {out}\n{err}")
    return proc.returncode, out + err


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def largest_difference(a, b, keys):
    assert len(a) == len(b), (len(a), len(b))
    return {k: max(abs(float(x[k]) - float(y[k])) for x, y in zip(a, b)) for k in keys}


def simulate(scenario, out, *args):
    r = subprocess.run([str(PLANT_SERVICE), "simulate", str(scenario), "--out", str(out), *args],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads((Path(out) / "summary.json").read_text())


def co_simulate(tmp_path, scenario, model, mode, wait, *args, plant_args=()):
    """Both processes with `args` (flags both take), the plant also with `plant_args`."""
    rid = run_id(mode)
    plant = start_plant(model, rid, tmp_path / "plant", "--mode", mode, "--wait", wait, *args,
                        *plant_args, scenario=scenario)
    ctrl = start_controller(scenario, rid, tmp_path / "controller", "--wait", wait, *args)
    (pc, plog), (cc, clog) = finish(plant), finish(ctrl)
    assert (pc, cc) == (0, 0), f"plant {pc}: {plog}\ncontroller {cc}: {clog}"
    plant_summary = json.loads((tmp_path / "plant" / "summary.json").read_text())
    ctrl_summary = json.loads((tmp_path / "controller" / "summary.json").read_text())
    return plant_summary, ctrl_summary


def test_lockstep_mujoco_plant_tracks_and_equals_simulate_on_the_urdf_twin(tmp_path):
    """The full 10 s of Ex 4.3.1 (late = t >= 5 s), `--wait event` (both processes block
    instead of polling, so a loaded machine slows the run least)."""
    scenario = urdf_scenario(tmp_path)
    plant, ctrl = co_simulate(tmp_path, scenario, ROBOTS / "two_link.xml", "lockstep", "event")
    assert plant["ended"] == "completed" and ctrl["ended"] == "completed"
    assert plant["samples"] == ctrl["samples"] == 10_001
    assert plant["stale_messages"] == plant["rejected_messages"] == 0
    assert plant["joints"] == ["shoulder", "elbow"] and plant["integrator"] == "RK4"
    sim = simulate(scenario, tmp_path / "sim")
    d = largest_difference(rows(tmp_path / "sim" / "trajectory.csv"),
                           rows(tmp_path / "controller" / "trajectory.csv"),
                           ["q1", "q2", "dq1", "dq2", "tau1", "tau2"])
    assert max(d["q1"], d["q2"]) < Q_TOL, d
    assert max(d["dq1"], d["dq2"]) < DQ_TOL, d
    assert max(d["tau1"], d["tau2"]) < TAU_TOL, d
    # the plant's own record is the same trajectory (states it sent, torques it applied)
    mine = largest_difference(rows(tmp_path / "sim" / "trajectory.csv"),
                              rows(tmp_path / "plant" / "trajectory.csv"), ["q1", "q2", "tau1"])
    assert max(mine["q1"], mine["q2"]) < Q_TOL and mine["tau1"] < TAU_TOL, mine
    for late, reference in zip(ctrl["max_abs_error_late"], sim["max_abs_error_late"]):
        assert late < LATE_BOUND, ctrl["max_abs_error_late"]
        assert abs(late - reference) < Q_TOL, (ctrl["max_abs_error_late"], sim["max_abs_error_late"])


def test_the_models_own_euler_integrator_differs_by_order_h(tmp_path):
    """`--integrator model` keeps the MJCF's integrator: with MuJoCo's semi-implicit Euler the
    run still tracks but leaves simulate's RK4 trajectory by O(h) (1.7e-3 rad over 10 s,
    measured), ten orders of magnitude above the RK4 runs' difference: why RK4 is the default."""
    scenario = urdf_scenario(tmp_path)
    euler = tmp_path / "two_link_euler.xml"
    text = (ROBOTS / "two_link.xml").read_text()
    assert 'integrator="RK4"' in text
    euler.write_text(text.replace('integrator="RK4"', 'integrator="Euler"'))
    plant, ctrl = co_simulate(tmp_path, scenario, euler, "lockstep", "event",
                              plant_args=["--integrator", "model"])
    assert plant["integrator"] == "the model's" and plant["ended"] == "completed"
    simulate(scenario, tmp_path / "sim")
    d = largest_difference(rows(tmp_path / "sim" / "trajectory.csv"),
                           rows(tmp_path / "controller" / "trajectory.csv"), ["q1", "q2"])
    assert 1e-4 < max(d.values()) < 1e-2, d
    assert max(ctrl["max_abs_error_late"]) < LATE_BOUND, ctrl["max_abs_error_late"]


@pytest.mark.parametrize("wait, duration", [("spin", "0.3"), ("spin-yield", "2")])
def test_lockstep_polling_wait_strategies_give_the_same_trajectory(tmp_path, wait, duration):
    """The polling strategies, on short runs: two processes polling on a loaded 2-core machine
    are slow (2000 steps with `spin` took 28 s at load 10), the numbers are the same."""
    scenario = urdf_scenario(tmp_path)
    plant, ctrl = co_simulate(tmp_path, scenario, ROBOTS / "two_link.xml", "lockstep", wait,
                              "--duration", duration)
    assert plant["ended"] == ctrl["ended"] == "completed" and plant["wait"] == wait
    simulate(scenario, tmp_path / "sim", "--duration", duration)
    d = largest_difference(rows(tmp_path / "sim" / "trajectory.csv"),
                           rows(tmp_path / "controller" / "trajectory.csv"), ["q1", "q2", "tau1"])
    assert max(d["q1"], d["q2"]) < Q_TOL and d["tau1"] < TAU_TOL, d


def test_realtime_mujoco_plant_keeps_the_period_and_tracks(tmp_path):
    """Realtime: deadlines may be missed under load (counted, the torque held, then zero), so
    the trajectory is not simulate's. The period is 5 ms (both sides' --period): at the
    scenario's 1 ms a Python plant sharing a loaded 2-core machine misses a large share of its
    deadlines (40 % at load 7, measured). The run must be paced by the clock and account for
    every period. The tracking is asserted when the machine let the loop keep 3 of 4 deadlines
    (at load 12 it kept a third): over 4 s the late half (t >= 2 s) is still converging, so
    simulate's own late error at 5 ms is the reference, and a few held or zeroed periods may
    add at most a little to it."""
    scenario = urdf_scenario(tmp_path)
    plant, ctrl = co_simulate(tmp_path, scenario, ROBOTS / "two_link.xml", "realtime", "event",
                              "--duration", "4", "--period", "5ms")
    assert plant["ended"] == "completed" and ctrl["ended"] == "completed"
    assert plant["mode"] == "realtime" and plant["samples"] == 801
    assert ctrl["samples"] <= 801
    assert plant["loop_s"] > 3.9, plant["loop_s"]  # paced by the clock, not as fast as possible
    assert plant["safe_torque_steps"] <= plant["missed_deadlines"] <= plant["samples"], plant
    assert plant["rejected_messages"] == 0, plant
    if plant["missed_deadlines"] < plant["samples"] // 4:
        sim = simulate(scenario, tmp_path / "sim", "--duration", "4", "--period", "5ms")
        for late, reference in zip(ctrl["max_abs_error_late"], sim["max_abs_error_late"]):
            assert late < reference + LATE_BOUND, (ctrl["max_abs_error_late"],
                                                   sim["max_abs_error_late"], plant)


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
@pytest.mark.parametrize("victim", ["plant", "controller"])
def test_kill_9_of_either_side_is_survived(tmp_path, mode, victim):
    """The survivor sees the dead iceoryx2 node, stops with "peer lost" (exit 1, as
    docs/reliability.md says) and writes its summary, within seconds, no hang."""
    scenario = urdf_scenario(tmp_path)
    rid = run_id(f"kill-{victim}-{mode}")
    plant = start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "plant", "--mode", mode,
                        "--duration", "120", scenario=scenario)
    ctrl = start_controller(scenario, rid, tmp_path / "controller", "--duration", "120")
    # running: the plant's trajectory.csv has its first buffer (~100 samples) on disk
    csv_file, deadline = tmp_path / "plant" / "trajectory.csv", time.monotonic() + 60
    while not (csv_file.is_file() and csv_file.stat().st_size > 0):
        assert time.monotonic() < deadline and plant.poll() is None and ctrl.poll() is None, \
            (finish(plant), finish(ctrl))
        time.sleep(0.05)
    time.sleep(0.3)
    assert plant.poll() is None and ctrl.poll() is None, (finish(plant), finish(ctrl))
    killed, survivor = (plant, ctrl) if victim == "plant" else (ctrl, plant)
    killed.send_signal(signal.SIGKILL)
    killed.wait()
    t0 = time.monotonic()
    code, log = finish(survivor, timeout=30)
    took = time.monotonic() - t0
    assert code == 1, log
    assert took < 10, took
    side = "controller" if victim == "plant" else "plant"
    summary = json.loads((tmp_path / side / "summary.json").read_text())
    assert f"the {victim} process died" in summary["ended"], summary["ended"]
    assert summary["samples"] > 20, summary["samples"]  # it ran before the kill


def test_a_run_id_whose_two_processes_were_killed_runs_again(tmp_path):
    """kill -9 of both sides leaves their ports on the run id's services; the next MuJoCo
    plant removes them (a dead holder's slot) and the run completes, no /dev/shm touched."""
    scenario = urdf_scenario(tmp_path)
    rid = run_id("restart")
    plant = start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p1", "--duration", "120",
                        scenario=scenario)
    ctrl = start_controller(scenario, rid, tmp_path / "c1", "--duration", "120")
    csv_file, deadline = tmp_path / "p1" / "trajectory.csv", time.monotonic() + 60
    while not (csv_file.is_file() and csv_file.stat().st_size > 0):
        assert time.monotonic() < deadline and plant.poll() is None, finish(plant)
        time.sleep(0.05)
    for p in (plant, ctrl):
        p.send_signal(signal.SIGKILL)
        p.wait()
    plant = start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p2", "--duration", "1",
                        scenario=scenario)
    ctrl = start_controller(scenario, rid, tmp_path / "c2", "--duration", "1")
    (pc, plog), (cc, clog) = finish(plant, timeout=60), finish(ctrl, timeout=60)
    assert (pc, cc) == (0, 0), (plog, clog)


def test_a_model_of_another_joint_count_is_refused_naming_both(tmp_path):
    scenario = urdf_scenario(tmp_path)
    code, log = finish(start_plant(ROBOTS / "planar3.xml", run_id("joints"), tmp_path / "p",
                                   scenario=scenario))
    assert code == 2, log
    assert "has 3 joints (joint1, joint2, joint3)" in log and "plant 2 (tau1, tau2" in log, log
    # a twin whose gravity is not the scenario's: the trajectories would differ, silently
    sideways = urdf_scenario(tmp_path, tweak=lambda t: t.replace(
        "gravity = [0.0, -9.8, 0.0]", "gravity = [0.0, 0.0, -9.8]", 1))
    code, log = finish(start_plant(ROBOTS / "two_link.xml", run_id("gravity"), tmp_path / "p",
                                   scenario=sideways))
    assert code == 2, log
    assert "has gravity [0.0, -9.8, 0.0]" in log and "plant [0.0, 0.0, -9.8]" in log, log


class OldStateMsg(ctypes.Structure):
    """The state message of schema 2 (before the messages carried n joints): 8 state entries."""
    _fields_ = [("seq", ctypes.c_uint64), ("t", ctypes.c_double), ("steps", ctypes.c_uint64),
                ("scenario_fingerprint", ctypes.c_uint64), ("wait_strategy", ctypes.c_uint32),
                ("flags", ctypes.c_uint32), ("reason", ctypes.c_uint32), ("dim", ctypes.c_uint32),
                ("x", ctypes.c_double * 8), ("send_time_ns", ctypes.c_uint64),
                ("period", ctypes.c_double), ("substeps", ctypes.c_uint32),
                ("reserved", ctypes.c_uint32)]

    @staticmethod
    def type_name():
        return "nncontrol.StateMsg.v2"


def test_a_peer_of_another_schema_is_refused_naming_both(tmp_path):
    """A run whose state service a schema-2 peer holds: both the MuJoCo plant and the Rust
    controller refuse it (exit 2), naming their own type and the peer's."""
    scenario = urdf_scenario(tmp_path)
    rid = run_id("schema")
    sys.path.insert(0, str(EXAMPLES))
    try:
        from nncontrol_plant import wire
    finally:
        sys.path.remove(str(EXAMPLES))
    # the binaries' iceoryx2 namespace, as their contract says
    namespace = json.loads(subprocess.run([str(PLANT_SERVICE), "contract", str(scenario)],
                                          capture_output=True, text=True, check=True,
                                          timeout=60).stdout)["iceoryx2"]
    wire.use_namespace(namespace["root_path"], namespace["prefix"])
    node = wire.create_node("nncontrol test pid=0 run=schema mode=lockstep scenario=old")
    old = (node.service_builder(iox.ServiceName.new(f"nncontrol/{rid}/state"))
           .publish_subscribe(OldStateMsg).max_publishers(1).max_subscribers(1).max_nodes(4)
           .history_size(0).subscriber_max_buffer_size(256).enable_safe_overflow(True)
           .open_or_create())
    size = ctypes.sizeof(OldStateMsg)
    code, log = finish(start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p",
                                   scenario=scenario))
    assert code == 2, log
    assert "this plant uses nncontrol.StateMsg.v3 (264 bytes)" in log, log
    assert f"the running peer uses nncontrol.StateMsg.v2 ({size} bytes)" in log, log
    code, log = finish(start_controller(scenario, rid, tmp_path / "c"))
    assert code == 2, log
    assert "nncontrol.StateMsg.v3 (264 bytes)" in log and "nncontrol.StateMsg.v2" in log, log
    del old, node


def test_a_plant_of_another_scenario_or_period_is_refused_by_the_controller(tmp_path):
    scenario = urdf_scenario(tmp_path)
    variant = urdf_scenario(tmp_path, tweak=lambda t: t.replace("kv = 20.0", "kv = 25.0", 1))
    assert variant.read_text() != scenario.read_text(), "the tweak must change the controller"
    rid = run_id("fingerprint")
    plant = start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p", scenario=variant)
    ctrl = start_controller(scenario, rid, tmp_path / "c")
    (pc, plog), (cc, clog) = finish(plant), finish(ctrl)
    assert (pc, cc) == (2, 2), (plog, clog)
    assert "the plant runs a different scenario" in clog and "fingerprint" in clog, clog
    assert "the controller runs a different scenario" in plog, plog

    rid = run_id("period")
    plant = start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p2", "--period", "2ms",
                        scenario=scenario)
    ctrl = start_controller(scenario, rid, tmp_path / "c2")
    (pc, plog), (cc, clog) = finish(plant), finish(ctrl)
    assert (pc, cc) == (2, 2), (plog, clog)
    assert "run.period = 0.002 s, this controller 0.001 s" in clog, clog
    assert "another control period" in plog, plog


def listed_row(rid):
    """`plant-service list`'s row of run `rid` (split), or None."""
    listed = subprocess.run([str(PLANT_SERVICE), "list"], capture_output=True, text=True,
                            timeout=60).stdout
    return next((line.split() for line in listed.splitlines() if line.startswith(rid)), None)


def test_a_second_plant_of_a_run_id_is_refused_naming_the_first(tmp_path):
    scenario = urdf_scenario(tmp_path)
    rid = run_id("twice")
    first = start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p1", scenario=scenario)
    try:
        # until the first one holds the run id; its node name is the binaries', so
        # plant-service list shows it
        deadline, row = time.monotonic() + 30, None
        while row is None:
            assert time.monotonic() < deadline and first.poll() is None, finish(first)
            time.sleep(0.1)
            row = listed_row(rid)
        assert row[1:4] == ["ex4_3_1_urdf", "lockstep", str(first.pid)], row
        code, log = finish(start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p2",
                                       scenario=scenario))
        assert code == 2, log
        assert f"already has a plant: plant process {first.pid} (scenario ex4_3_1_urdf)" in log, log
    finally:
        first.send_signal(signal.SIGINT)
        code, log = finish(first)
    assert code == 130, log  # interrupted while waiting for a controller


def test_bad_input_is_refused_with_its_cause(tmp_path):
    scenario = urdf_scenario(tmp_path)
    cases = {
        tmp_path / "missing.xml": "missing.xml: no such file",
        tmp_path / "broken.xml": "broken.xml: XML parse error",
        tmp_path / "ball.xml": "joint 'knee' is a ball joint",
    }
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody>")
    (tmp_path / "ball.xml").write_text(
        '<mujoco><worldbody><body><joint name="knee" type="ball"/><geom size="0.1"/></body>'
        "</worldbody></mujoco>")
    for model, expected in cases.items():
        code, log = finish(start_plant(model, run_id("bad"), tmp_path / "p", scenario=scenario))
        assert code == 2 and expected in log, log
    code, log = finish(start_plant(ROBOTS / "two_link.xml", run_id("bad"), tmp_path / "p",
                                   scenario=tmp_path / "nope.toml"))
    assert code == 2 and "nope.toml" in log, log
    r = subprocess.run([sys.executable, "-m", "nncontrol_plant.mujoco", "--help"], env=env(),
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "--run-id" in r.stdout and "--scenario" in r.stdout, r.stdout
    # the script form needs no PYTHONPATH
    r = subprocess.run([sys.executable, str(EXAMPLES / "mujoco_plant.py"), "--help"],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 0 and "--run-id" in r.stdout, r.stdout + r.stderr


def test_the_plant_lives_in_the_contracts_iceoryx2_namespace(tmp_path):
    """The contract names the binaries' iceoryx2 root path and prefix; the plant's node and
    services go there (created owner-only where missing), so a contract of another namespace
    never meets this one's controller."""
    scenario = urdf_scenario(tmp_path)
    # short: iceoryx2's event sockets live under the root path (108-byte socket paths)
    private = Path(f"/tmp/mjt-{os.getpid()}-{next(_ids)}")
    root = private / "iceoryx2"
    path = saved_contract(tmp_path, scenario, "ns.json", change=lambda c: c.update(
        # one fixed prefix: iceoryx2 keeps a 16-byte node counter per prefix in /dev/shm
        iceoryx2={"root_path": f"{root}/", "prefix": "nncmjtest_"}))
    try:
        code, log = finish(start_plant(ROBOTS / "two_link.xml", run_id("ns"), tmp_path / "p",
                                       "--connect-timeout", "1", contract=path))
        assert code == 1 and "no controller connected" in log, log
        assert (root.stat().st_mode & 0o777, private.stat().st_mode & 0o777) == (0o700, 0o700)
        assert any(root.rglob("*")), "iceoryx2 wrote nothing under the contract's root path"
    finally:
        shutil.rmtree(private, ignore_errors=True)


def test_the_contract_is_what_the_controller_checks(tmp_path):
    """`plant-service contract` gives the fingerprint the controller compares: a plant run from
    a saved contract file (no plant-service at run time) completes."""
    scenario = urdf_scenario(tmp_path)
    r = subprocess.run([str(PLANT_SERVICE), "contract", str(scenario), "--duration", "0.5"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    contract = json.loads(r.stdout)
    assert contract["steps"] == 500 and contract["state_names"] == ["q1", "q2", "dq1", "dq2"]
    assert contract["messages"]["state"] == {"type_name": "nncontrol.StateMsg.v3", "size": 264,
                                             "alignment": 8}
    (tmp_path / "contract.json").write_text(r.stdout)
    rid = run_id("contract")
    plant = start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p",
                        contract=tmp_path / "contract.json")
    ctrl = start_controller(scenario, rid, tmp_path / "c", "--duration", "0.5")
    (pc, plog), (cc, clog) = finish(plant), finish(ctrl)
    assert (pc, cc) == (0, 0), (plog, clog)


def saved_contract(tmp_path, scenario, name, *args, change=None):
    r = subprocess.run([str(PLANT_SERVICE), "contract", str(scenario), *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    contract = json.loads(r.stdout)
    if change:
        change(contract)
    path = tmp_path / name
    path.write_text(json.dumps(contract))
    return path


def test_a_bad_contract_is_refused_naming_the_key(tmp_path):
    scenario = urdf_scenario(tmp_path)
    cases = {
        "period = -1.0": lambda c: c.update(period=-1.0),
        "substeps = 0": lambda c: c.update(substeps=0),
        "initial_state = [nan,": lambda c: c["initial_state"].__setitem__(0, float("nan")),
        "nncontrol.StateMsg.v2": lambda c: c["messages"]["state"].update(
            type_name="nncontrol.StateMsg.v2"),
    }
    for i, (expected, change) in enumerate(cases.items()):
        path = saved_contract(tmp_path, scenario, f"c{i}.json", change=change)
        code, log = finish(start_plant(ROBOTS / "two_link.xml", run_id("contract"),
                                       tmp_path / "p", contract=path))
        assert code == 2 and expected in log, log


def test_a_mujoco_divergence_ends_both_sides_with_exit_3(tmp_path):
    """MuJoCo resets a state whose velocity or acceleration passes 1e10 to qpos0 and only warns;
    the plant reports that as a divergence instead of sending the reset state."""
    scenario = urdf_scenario(tmp_path)
    path = saved_contract(tmp_path, scenario, "fast.json", "--duration", "1",
                          change=lambda c: c["initial_state"].__setitem__(2, 1e6))
    rid = run_id("diverge")
    plant = start_plant(ROBOTS / "two_link.xml", rid, tmp_path / "p", contract=path)
    ctrl = start_controller(scenario, rid, tmp_path / "c", "--duration", "1")
    (pc, plog), (cc, clog) = finish(plant), finish(ctrl)
    assert (pc, cc) == (3, 3), (plog, clog)
    assert "MuJoCo found a non-finite or huge" in plog, plog
    summary = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert summary["ended"].startswith("diverged at t = "), summary


ARM3 = ROOT / "scenarios" / "arm3_two_layer_nn.toml"


@pytest.mark.skipif(not ARM3.is_file(), reason="scenarios/arm3_two_layer_nn.toml (the n-joint "
                    "arm controllers on robots/planar3.urdf) is not in this tree yet")
def test_lockstep_mujoco_plant_tracks_the_three_link_arm(tmp_path):
    """The three-link arm, 30 s. MuJoCo's frictionloss is a constraint force (dry friction that
    can hold a joint still), not the URDF plant's sgn(q̇) Coulomb term (see robots/planar3.xml),
    so here the trajectories differ by more than rounding: 8e-5 rad in q, 5e-3 rad/s in q̇,
    0.12 N m in τ, and the late errors by 2e-6 rad (measured against the n-joint controller).
    The bounds allow ten times that; the loop must track as simulate's does."""
    plant, ctrl = co_simulate(tmp_path, ARM3, ROBOTS / "planar3.xml", "lockstep", "event")
    assert plant["ended"] == ctrl["ended"] == "completed" and len(plant["joints"]) == 3
    sim = simulate(ARM3, tmp_path / "sim")
    d = largest_difference(rows(tmp_path / "sim" / "trajectory.csv"),
                           rows(tmp_path / "controller" / "trajectory.csv"),
                           ["q1", "q2", "q3", "tau1", "tau2", "tau3"])
    assert max(d["q1"], d["q2"], d["q3"]) < 1e-3, d
    assert max(d["tau1"], d["tau2"], d["tau3"]) < 1.5, d
    for late, reference in zip(ctrl["max_abs_error_late"], sim["max_abs_error_late"]):
        assert abs(late - reference) < 1e-4, (ctrl["max_abs_error_late"], sim["max_abs_error_late"])
        assert late < LATE_BOUND, ctrl["max_abs_error_late"]


def test_fmpy_example_closes_the_loop_with_mujoco_as_simulate_does(tmp_path):
    """examples/python/mujoco_fmu_loop.py: the NnController FMU (Ex 4.3.1) on the MuJoCo twin of
    the book's arm gives simulate's closed-form Ex 4.3.1 trajectory (the URDF twin reproduces
    the closed form to 1e-9, tests/tests/urdf_plant.rs), to the bounds above."""
    assert FMU.is_file(), f"{FMU} is missing (tests/run-all.sh packs it)"
    script = EXAMPLES / "mujoco_fmu_loop.py"
    out = tmp_path / "fmu.csv"
    r = subprocess.run([sys.executable, str(script), str(ROBOTS / "two_link.xml"), "--fmu",
                        str(FMU), "--csv", str(out)], env=env(), capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "10000 steps; largest ||r|| over the second half" in r.stdout, r.stdout
    simulate(ROOT / "scenarios" / "ex4_3_1_two_layer_nn.toml", tmp_path / "sim")
    d = largest_difference(rows(tmp_path / "sim" / "trajectory.csv"), rows(out),
                           ["q1", "q2", "dq1", "dq2", "tau1", "tau2"])
    assert max(d["q1"], d["q2"]) < Q_TOL and max(d["tau1"], d["tau2"]) < TAU_TOL, d
    r = subprocess.run([sys.executable, str(script), str(ROBOTS / "planar3.xml"), "--fmu",
                        str(FMU), "--duration", "0.1"], env=env(), capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 2 and "has 3 joints" in r.stderr and "2 (q[1..2])" in r.stderr, r.stderr
