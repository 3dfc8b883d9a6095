"""Type stubs of nncontrol."""

from os import PathLike
from typing import Any, Callable, Iterable, Optional, Union

from ._errors import (ConfigError as ConfigError, Diverged as Diverged, InputError as InputError,
                      InternalError as InternalError, NncontrolError as NncontrolError,
                      OutputError as OutputError, StateError as StateError)
from ._nncontrol import Controller as Controller, Plant as Plant
from ._run import Run as Run

Scenario = Union[str, PathLike[str], dict[str, Any]]

def simulate(scenario: Scenario, duration: Optional[float] = None, period: Optional[float] = None, *,
             out: Union[str, PathLike[str], None] = None, on_diverged: str = "raise",
             initial_state: Union[str, PathLike[str], None] = None) -> Run: ...
def simulate_many(scenarios: Iterable[Scenario], workers: Optional[int] = None,
                  duration: Optional[float] = None, period: Optional[float] = None, *,
                  progress: Union[bool, Callable[[int], None], None] = None,
                  on_diverged: str = "return") -> list[Run]: ...
