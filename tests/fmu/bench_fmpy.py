"""Benchmark (not a test): microseconds per 1 ms control period of
  1. the closed loop NnController + TwoLinkArm driven by a Python master (FMU2Slave / FMU3Slave),
  2. simulate_fmu of the fmpy container FMU of the same two FMUs.

Usage (after `cargo run --release -p fmi-wrapper --bin fmu-package`):
    .venv/bin/python tests/fmu/bench_fmpy.py [--steps N]
"""

import argparse
import sys
import tempfile
import time
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from conftest import ClosedLoop, fmu_path  # noqa: E402
from test_simulation import _container  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=10_000, help="control periods per run (default 10000 = 10 s)")
    args = ap.parse_args()
    h = 0.001
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        unzipped = {}
        for v in (2, 3):
            for m in ("NnController", "TwoLinkArm"):
                d = tmp / f"{m}{v}"
                with zipfile.ZipFile(fmu_path(v, m)) as z:
                    z.extractall(d)
                unzipped[(v, m)] = d
        for v in (2, 3):
            loop = ClosedLoop(v, unzipped)
            t0 = time.perf_counter()
            loop.run(args.steps, h, record=False)
            dt = time.perf_counter() - t0
            loop.free()
            print(f"Python master, FMI {v}.0, closed loop: {dt / args.steps * 1e6:8.2f} us/step  ({args.steps} steps, {dt:.3f} s)")
        from fmpy import simulate_fmu

        container = _container(tmp, fmu_path(2, "NnController"), fmu_path(2, "TwoLinkArm"))
        stop = args.steps * h
        t0 = time.perf_counter()
        simulate_fmu(str(container), output=["q1", "q2"], stop_time=stop, step_size=h, output_interval=0.01)
        dt = time.perf_counter() - t0
        print(f"simulate_fmu of the container FMU:      {dt / args.steps * 1e6:8.2f} us/step  ({args.steps} steps, {dt:.3f} s, incl. unpack/instantiate)")


if __name__ == "__main__":
    main()
