"""The nncontrol wire contract (docs/reference/wire-contract.md) in Python with iceoryx2's own
Python bindings: the two messages as ctypes structures, the four services of a run id, and the
waits of the plant side. Nothing here knows MuJoCo: any Python plant can use it.

The layout must stay byte for byte the Rust `#[repr(C)]` one (shared-io/src/messages.rs):
iceoryx2 compares type name, size and alignment when a service is opened, and a module-level
check below refuses to import if ctypes lays the structures out otherwise.
"""

from __future__ import annotations

import ctypes
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import iceoryx2 as iox

MAX_STATE_DIM = 24
MAX_INPUT_DIM = 12
MAX_DIAG = 4

STATE_END = 1
ABORT = 2
COMMAND_REJECTED_STATE = 4

WAIT_CODES = {"spin": 0, "spin-yield": 1, "event": 2}
WAIT_NAMES = {v: k for k, v in WAIT_CODES.items()}

# How often a waiting side looks whether its peer's node is dead (as the Rust side).
LIVENESS_CHECK_NS = 5_000_000


class Reason:
    """Abort reason codes (the `reason` field)."""
    NONE = 0
    INTERRUPTED = 1
    PEER_LOST = 2
    FAULT = 3
    MISMATCH = 4
    DIVERGED = 5
    MISMATCH_PERIOD = 6
    MISMATCH_SUBSTEPS = 7
    MISMATCH_WAIT = 8

    MISMATCHES = (MISMATCH, MISMATCH_PERIOD, MISMATCH_SUBSTEPS, MISMATCH_WAIT)

    @staticmethod
    def describe(code: int) -> str:
        return {
            1: "interrupted (SIGINT/SIGTERM)",
            2: "lost its peer",
            3: "hit an error",
            4: "found a configuration mismatch (another scenario)",
            5: "diverged (a non-finite value)",
            6: "found a configuration mismatch (another run.period)",
            7: "found a configuration mismatch (another run.substeps)",
            8: "found a configuration mismatch (another --wait)",
        }.get(code, "stopped")


class StateMsg(ctypes.Structure):
    """Plant -> controller: the state x_k at t_k."""
    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("steps", ctypes.c_uint64),
        ("scenario_fingerprint", ctypes.c_uint64),
        ("wait_strategy", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("reason", ctypes.c_uint32),
        ("dim", ctypes.c_uint32),
        ("x", ctypes.c_double * MAX_STATE_DIM),
        ("send_time_ns", ctypes.c_uint64),
        ("period", ctypes.c_double),
        ("substeps", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        return "nncontrol.StateMsg.v3"


class CommandMsg(ctypes.Structure):
    """Controller -> plant: u_k answering state k."""
    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("flags", ctypes.c_uint32),
        ("reason", ctypes.c_uint32),
        ("dim", ctypes.c_uint32),
        ("n_state_values", ctypes.c_uint32),
        ("u", ctypes.c_double * MAX_INPUT_DIM),
        ("r_norm", ctypes.c_double),
        ("state_values", ctypes.c_double * MAX_DIAG),
        ("recv_time_ns", ctypes.c_uint64),
        ("send_time_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "nncontrol.CommandMsg.v3"


if (ctypes.sizeof(StateMsg), ctypes.alignment(StateMsg)) != (264, 8) or \
        (ctypes.sizeof(CommandMsg), ctypes.alignment(CommandMsg)) != (176, 8):
    raise ImportError("ctypes does not lay out StateMsg/CommandMsg as the wire contract says "
                      f"({ctypes.sizeof(StateMsg)}, {ctypes.sizeof(CommandMsg)} bytes)")


class WireError(Exception):
    """A refusal or failure of the link; `exit_code` is what the process should exit with
    (2: refused, bad input; 1: iceoryx2 failed)."""

    def __init__(self, message: str, exit_code: int = 2):
        super().__init__(message)
        self.exit_code = exit_code


@dataclass(frozen=True)
class ServiceNames:
    state: str
    command: str
    state_event: str
    command_event: str

    @staticmethod
    def of(run_id: str) -> "ServiceNames":
        ok = 0 < len(run_id) <= 64 and all(c.isascii() and (c.isalnum() or c in "_-")
                                           for c in run_id)
        if not ok:
            raise WireError(f"invalid run id {run_id!r}: use ASCII letters, digits, '_' or '-' "
                            "(at most 64)")
        base = f"nncontrol/{run_id}"
        return ServiceNames(f"{base}/state", f"{base}/command", f"{base}/state_event",
                            f"{base}/command_event")


def node_name(role: str, run_id: str, mode: str, scenario: str, pid: int) -> str:
    """`nncontrol <role> pid=<pid> run=<run id> mode=<mode> scenario=<name>`, cut to iceoryx2's
    node-name limit at a character boundary (what `plant-service list` reads back)."""
    name = f"nncontrol {role} pid={pid} run={run_id} mode={mode} scenario={scenario}"
    raw = name.encode()
    limit = iox.NodeName.max_len()
    return raw[:limit].decode(errors="ignore") if len(raw) > limit else name


# The iceoryx2 namespace (root path, prefix) of this process: the binaries' as their run
# contract says (`plant-service contract`: "iceoryx2"), set by `use_namespace`.
_namespace: Optional[tuple[str, str]] = None


def use_namespace(root_path: str, prefix: str) -> None:
    """Makes every node of this process live in the binaries' iceoryx2 namespace. The root path
    is created owner-only (0700) where missing: it holds the run's node and service files."""
    if not (root_path.startswith("/") and root_path.endswith("/")) or not prefix \
            or "/" in prefix:
        raise WireError(f"invalid iceoryx2 namespace: root path {root_path!r} (absolute, ending "
                        f"in '/'), prefix {prefix!r} (a file-name prefix)")
    missing = []
    path = Path(root_path)
    while not path.exists():
        missing.append(path)
        path = path.parent
    try:
        for d in reversed(missing):
            d.mkdir(mode=0o700)
    except OSError as e:
        raise WireError(f"cannot create the iceoryx2 root path {root_path}: {e.strerror}") from e
    global _namespace
    _namespace = (root_path, prefix)


def iceoryx2_config():
    """The iceoryx2 configuration of every node of this process, the one place it is made: the
    binaries' root path and prefix (`use_namespace`; iceoryx2's defaults until then); both sides
    of a run must use the same, or they never see each other.

    The cleanups of dead nodes are switched off as in the Rust processes: iceoryx2 0.10's can
    wait without a bound on what a process killed during start-up left half-created. A port a
    dead process still holds is removed when opening it needs the slot (see `PlantLink`)."""
    config = iox.config.global_config()
    if _namespace is not None:
        config.global_cfg.root_path = iox.Path.new(_namespace[0])
        config.global_cfg.prefix = iox.FileName.new(_namespace[1])
    config.global_cfg.node.cleanup_dead_nodes_on_creation = False
    config.global_cfg.node.cleanup_dead_nodes_on_destruction = False
    config.global_cfg.service.cleanup_dead_nodes_on_open = False
    return config


def create_node(name: str):
    """This process's iceoryx2 node. Signals stay Python's (the caller installs handlers)."""
    iox.set_log_level_from_env_or(iox.LogLevel.Error)
    try:
        return (iox.NodeBuilder.new()
                .name(iox.NodeName.new(name))
                .config(iceoryx2_config())
                .signal_handling_mode(iox.SignalHandlingMode.Disabled)
                .create(iox.ServiceType.Ipc))
    except Exception as e:  # the bindings raise their own exception classes
        raise WireError(f"iceoryx2 failed to create the node {name!r}: {e!r}", 1) from e


# Removes the resources of every dead node; run in a child process (see DeadNodeCleanup).
_CLEANUP = """
import sys
sys.path.insert(0, sys.argv[1])
from nncontrol_plant import wire
if len(sys.argv) > 3:
    wire.use_namespace(sys.argv[2], sys.argv[3])
wire.create_node("nncontrol cleanup").try_cleanup_dead_nodes()
"""


class DeadNodeCleanup:
    """The resources a dead process left (ports holding a slot, a dead node the peer would be
    mistaken for) removed without ever holding up the plant: iceoryx2 0.10's cleanup can wait
    without a bound on a service a process killed during start-up left half-created, so it runs
    in a child process that is given `timeout_s` and then abandoned (killed), one at a time."""

    def __init__(self):
        self.child = None

    def start(self) -> None:
        if self.child is not None and self.child.poll() is None:
            return
        package_dir = str(Path(__file__).resolve().parents[1])
        namespace = list(_namespace) if _namespace is not None else []
        self.child = subprocess.Popen([sys.executable, "-c", _CLEANUP, package_dir, *namespace],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def wait(self, timeout_s: float) -> None:
        self.start()
        try:
            self.child.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.stop()

    def stop(self) -> None:
        if self.child is not None and self.child.poll() is None:
            self.child.kill()
            self.child.wait()


class Interrupt:
    """SIGINT/SIGTERM as a flag the loops look at (the run then ends with INTERRUPTED)."""

    def __init__(self):
        self.requested = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handle)

    def _handle(self, _signum, _frame):
        self.requested = True


# What a wait ends with.
MESSAGE, TIMED_OUT, PEER_DIED, PEER_LEFT, INTERRUPTED = (
    "message", "timed out", "peer died", "peer left", "interrupted")


def _node_label(state) -> str:
    """A node as a message names it: `plant process 4242 (scenario NAME)` for a node named by
    `node_name`, `process NAME` for any other."""
    details = state._0.details if hasattr(state, "_0") else None
    if details is None:
        return "a process whose node details are unreadable"
    name = details.name
    name = name.as_str() if hasattr(name, "as_str") else str(name)
    parts = name.split(" ", 5)
    if len(parts) == 6 and parts[0] == "nncontrol" and parts[2].startswith("pid=") \
            and parts[5].startswith("scenario="):
        return f"{parts[1]} process {parts[2][4:]} ({parts[5].replace('=', ' ', 1)})"
    return f"process {name}"


def _half_created(e) -> str:
    """What to do about a service a process killed while creating it left behind."""
    if any(k in repr(e) for k in ("HangsInCreation", "CorruptedState", "MarkedForDestruction")):
        return (" (left half-created by a process killed while creating it: start the "
                "controller-service of the run first, it repairs the run id, or choose another "
                "--run-id)")
    return ""


class PlantLink:
    """The plant side of run `run_id`: publishes StateMsg on `…/state` (notifying
    `…/state_event` under `event`), subscribes to CommandMsg on `…/command` (listening on
    `…/command_event`). Every service is opened with `open_or_create` and the settings both
    sides must share, so either side may start first."""

    def __init__(self, node, run_id: str, wait: str):
        if wait not in WAIT_CODES:
            raise WireError(f"unknown wait strategy {wait!r} (expected spin, spin-yield or event)")
        self.node, self.run_id, self.wait = node, run_id, wait
        self.cleanup = DeadNodeCleanup()
        self.names = ServiceNames.of(run_id)
        self.state_service = self._open_pubsub(self.names.state, StateMsg)
        self.command_service = self._open_pubsub(self.names.command, CommandMsg)
        self.state_event = self._open_event(self.names.state_event)
        self.command_event = self._open_event(self.names.command_event)
        self.publisher = self._port(self.state_service, "publisher", self.names.state)
        self.subscriber = self._port(self.command_service, "subscriber", self.names.command)
        try:
            self.notifier = self.state_event.notifier_builder().create()
            self.listener = self.command_event.listener_builder().create()
        except Exception as e:
            raise WireError(f"iceoryx2 failed to open the event ports of run {run_id}: {e!r}",
                            1) from e

    def _open_pubsub(self, name: str, payload):
        service_name = iox.ServiceName.new(name)
        try:
            return (self.node.service_builder(service_name)
                    .publish_subscribe(payload)
                    .max_publishers(1)
                    .max_subscribers(1)
                    .max_nodes(4)
                    .history_size(0)
                    .subscriber_max_buffer_size(256)
                    .enable_safe_overflow(True)
                    .open_or_create())
        except Exception as e:
            if "IncompatibleTypes" in repr(e):
                raise WireError(
                    f"schema version mismatch on service {name}: this plant uses "
                    f"{payload.type_name()} ({ctypes.sizeof(payload)} bytes), the running peer "
                    f"uses {self._existing_payload(service_name)}; use the same schema version "
                    "on both sides") from e
            raise WireError(f"iceoryx2 failed to open service {name}: {e!r}{_half_created(e)}",
                            1) from e

    def _existing_payload(self, service_name) -> str:
        try:
            details = iox.Service.details(service_name, iceoryx2_config(),
                                          iox.MessagingPattern.PublishSubscribe,
                                          iox.ServiceType.Ipc)
        except Exception as e:
            return f"an unreadable service ({e!r})"
        if details is None:
            return "a service that has disappeared"
        # The bindings expose the static config only through its debug text.
        text = str(details)
        try:
            payload = text[text.index("payload: TypeDetail"):]
            name = payload.split('data: "', 1)[1].split('"', 1)[0]
            size = payload.split("size: ", 1)[1].split(",", 1)[0]
            return f"{name} ({size} bytes)"
        except (ValueError, IndexError):
            return "a payload type this plant cannot read"

    def _open_event(self, name: str):
        try:
            return (self.node.service_builder(iox.ServiceName.new(name)).event()
                    .max_notifiers(2).max_listeners(2).max_nodes(4).open_or_create())
        except Exception as e:
            raise WireError(f"iceoryx2 failed to open service {name}: {e!r}{_half_created(e)}",
                            1) from e

    def _holders(self, service) -> list[str]:
        """The live nodes of other processes attached to `service`."""
        own = self.node.id.value
        found = []
        for state in service.nodes:
            if isinstance(state, iox.NodeState.Alive):
                if state._0.id.value != own:
                    found.append(_node_label(state))
        return found

    def _port(self, service, kind: str, name: str):
        builder = service.publisher_builder if kind == "publisher" else service.subscriber_builder
        for attempt in (1, 2):
            try:
                return builder().create()
            except Exception as e:
                if "ExceedsMaxSupported" not in repr(e):
                    raise WireError(f"iceoryx2 failed to create a {kind} on {name}: {e!r}",
                                    1) from e
                # the peer's node is on the service too; only another plant holds this slot
                holders = [h for h in self._holders(service) if not h.startswith("controller ")]
                if holders or attempt == 2:
                    raise WireError(
                        f"run id {self.run_id} already has a plant: "
                        f"{', '.join(holders) or 'a process that died without its resources being removable'} "
                        f"holds {name}; a run id has exactly one plant and one controller (stop "
                        "that process or choose another --run-id)") from e
                # The slot is held by a dead process: remove what it left and try again.
                self.cleanup.wait(2.0)
        raise AssertionError("unreachable")

    # -- the peer --------------------------------------------------------------------------

    def peer_present(self) -> bool:
        ok = (self.state_service.dynamic_config.number_of_subscribers >= 1
              and self.command_service.dynamic_config.number_of_publishers >= 1)
        if ok and self.wait == "event":
            ok = self.state_event.dynamic_config.number_of_listeners >= 1
        return ok

    def peer_left(self) -> bool:
        return self.command_service.dynamic_config.number_of_publishers == 0

    def peer_dead(self) -> bool:
        return any(isinstance(s, iox.NodeState.Dead) for s in self.command_service.nodes)

    def dead_peer(self) -> str:
        """The dead node(s) on the command service, for the message."""
        dead = [_node_label(s) for s in self.command_service.nodes
                if isinstance(s, iox.NodeState.Dead)]
        return f"dead iceoryx2 node: {', '.join(dead)}" if dead else "its ports are gone"

    def wait_for_peer(self, timeout_s: float, interrupt: Interrupt) -> str:
        end = time.monotonic() + timeout_s
        while True:
            if self.peer_dead():
                # A dead earlier controller's ports are no peer: remove them, keep waiting.
                self.cleanup.start()
            elif self.peer_present():
                self.cleanup.stop()
                return MESSAGE
            if interrupt.requested or time.monotonic() >= end:
                self.cleanup.stop()
                return INTERRUPTED if interrupt.requested else TIMED_OUT
            time.sleep(0.001)

    # -- messages --------------------------------------------------------------------------

    def send(self, msg: StateMsg) -> None:
        self.publisher.send_copy(msg)
        if self.wait == "event":
            self.notifier.notify()

    def try_receive(self) -> Optional[CommandMsg]:
        sample = self.subscriber.receive()
        if sample is None:
            return None
        msg = CommandMsg()
        ctypes.memmove(ctypes.byref(msg), sample.payload_ptr, ctypes.sizeof(CommandMsg))
        sample.delete()
        return msg

    def wait_for(self, deadline_ns: Optional[int], accept: Callable[[CommandMsg], bool],
                 interrupt: Interrupt, silence_s: Optional[float] = None):
        """Waits for a command `accept` takes (others are dropped), until `deadline_ns`
        (CLOCK_MONOTONIC) passes, the peer dies or leaves, a signal arrives, or (with
        `silence_s`, lockstep) the peer has been silent that long. Returns (outcome, message)."""
        now = time.monotonic_ns()
        next_check = now + LIVENESS_CHECK_NS
        give_up = None if silence_s is None else now + int(silence_s * 1e9)
        while True:
            msg = self.try_receive()
            while msg is not None:
                if accept(msg):
                    return MESSAGE, msg
                msg = self.try_receive()
            now = time.monotonic_ns()
            if self.wait == "event":
                until = next_check if deadline_ns is None else min(deadline_ns, next_check)
                if until > now:
                    self.listener.timed_wait(iox.Duration.from_nanos(until - now))
                    now = time.monotonic_ns()
            elif self.wait == "spin-yield":
                time.sleep(0)
            if now >= next_check:
                next_check = now + LIVENESS_CHECK_NS
                if interrupt.requested:
                    return INTERRUPTED, None
                dead = self.peer_dead()
                if dead or self.peer_left():
                    # its last message may have come just before it went
                    msg = self.try_receive()
                    while msg is not None:
                        if accept(msg):
                            return MESSAGE, msg
                        msg = self.try_receive()
                    return (PEER_DIED if dead else PEER_LEFT), None
                if give_up is not None and now >= give_up:
                    return TIMED_OUT, None
            if deadline_ns is not None and now >= deadline_ns:
                msg = self.try_receive()
                while msg is not None:
                    if accept(msg):
                        return MESSAGE, msg
                    msg = self.try_receive()
                return TIMED_OUT, None
