"""`python -m nncontrol_plant.mujoco` without setting PYTHONPATH: run this file from anywhere,
e.g. `.venv/bin/python examples/python/mujoco_plant.py robots/two_link.xml --scenario FILE
--run-id ID` (docs/guide/foreign-plant.md)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from nncontrol_plant.mujoco import main  # noqa: E402  (after the path it is found on)

if __name__ == "__main__":
    sys.exit(main())
