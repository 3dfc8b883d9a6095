"""nncontrol: the neural-network robot controllers of Lewis, Jagannathan & Yesildirek (1999),
their plants and the closed-loop runner, from the project's Rust core.

>>> import nncontrol as nc
>>> run = nc.simulate("scenarios/ex4_3_1_two_layer_nn.toml", duration=5.0)
>>> run.summary["max_abs_error_late"], run.t, run.q, run.tau

``simulate`` / ``simulate_many`` run a scenario exactly as ``plant-service simulate`` does
(the same ``trajectory_digest``), with the GIL released. ``Controller`` and ``Plant`` step
one control period at a time from a Python loop. A scenario is a file path, a TOML string
(text holding a newline) or a dict of its tables.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Iterable, Optional, Union

from ._errors import (ConfigError, Diverged, InputError, InternalError, NncontrolError,
                      OutputError, StateError)
from ._nncontrol import Controller, Plant, _simulate_batch
from ._run import Run

__all__ = [
    "simulate", "simulate_many", "Run", "Controller", "Plant", "NncontrolError", "ConfigError",
    "InputError", "StateError", "OutputError", "Diverged", "InternalError",
]

Scenario = Union[str, "os.PathLike[str]", dict]

_ON_DIVERGED = ("raise", "return")


def _check_on_diverged(on_diverged: str) -> None:
    if on_diverged not in _ON_DIVERGED:
        raise ValueError(f"on_diverged is one of {_ON_DIVERGED}, not {on_diverged!r}")


def _finish(raw: Any, on_diverged: str) -> Run:
    if isinstance(raw, BaseException):
        raise raw
    run = Run(raw)
    if run.diverged is not None and on_diverged == "raise":
        run.diverged.run = run
        raise run.diverged
    return run


def simulate(scenario: Scenario, duration: Optional[float] = None, period: Optional[float] = None,
             *, out: Union[str, "os.PathLike[str]", None] = None, on_diverged: str = "raise",
             initial_state: Union[str, "os.PathLike[str]", None] = None) -> Run:
    """Runs ``scenario`` in process, as ``plant-service simulate`` does, and returns a
    :class:`Run` (summary dict + numpy arrays of every sample).

    ``duration`` / ``period`` override run.duration / run.period (seconds). ``out``: also
    write trajectory.csv, summary.json, tracking.png and controller_state.bin to that folder.
    ``initial_state``: a controller_state.bin to start the controller from (the warm start of
    ``--initial-state``); one of another scenario, kind or size, a damaged one or one holding
    a NaN raises :class:`StateError` naming the file and what differs. A run that
    diverges raises :class:`Diverged` (its ``run`` holds the samples before it) unless
    ``on_diverged="return"``. Ctrl-C stops the run (KeyboardInterrupt). The GIL is released
    while it runs.
    """
    _check_on_diverged(on_diverged)
    outs = None if out is None else [os.fspath(out)]
    state = None if initial_state is None else os.fspath(initial_state)
    (raw,) = _simulate_batch([scenario], duration, period, outs, 1, None, state)
    return _finish(raw, on_diverged)


def _tqdm_progress(total: int) -> tuple[Optional[Callable[[int], None]], Callable[[], None]]:
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None, lambda: None
    bar = tqdm(total=total, unit="run")

    def update(done: int) -> None:
        bar.update(done - bar.n)

    return update, bar.close


def simulate_many(scenarios: Iterable[Scenario], workers: Optional[int] = None,
                  duration: Optional[float] = None, period: Optional[float] = None, *,
                  progress: Union[bool, Callable[[int], None], None] = None,
                  on_diverged: str = "return") -> list[Run]:
    """Runs every scenario (paths, TOML strings, dicts; e.g. variants of one for a parameter
    study) on ``workers`` threads (default: one per core), the GIL released, and returns the
    runs in order. Each run is the same as :func:`simulate`'s.

    ``progress``: None shows a tqdm bar when tqdm is installed, False none, or a callable
    taking the number of finished runs. A scenario that does not load raises
    :class:`ConfigError` (with ``index``) before anything runs. Diverged runs are returned
    (``run.diverged``) unless ``on_diverged="raise"``, which raises the first one's
    :class:`Diverged` after all runs finished.
    """
    _check_on_diverged(on_diverged)
    scenarios = list(scenarios)
    close: Callable[[], None] = lambda: None
    callback: Optional[Callable[[int], None]]
    if progress is None or progress is True:
        callback, close = _tqdm_progress(len(scenarios)) if scenarios else (None, close)
    elif progress is False:
        callback = None
    else:
        callback = progress
    try:
        raws = _simulate_batch(scenarios, duration, period, None, workers, callback)
    finally:
        close()
    runs = []
    for raw in raws:
        if isinstance(raw, BaseException):
            raise raw
        runs.append(Run(raw))
    if on_diverged == "raise":
        for run in runs:
            if run.diverged is not None:
                run.diverged.run = run
                raise run.diverged
    return runs
