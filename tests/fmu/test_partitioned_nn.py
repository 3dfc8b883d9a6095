"""§4.4: the NnController FMU runs the partitioned NN when `scenario = "ex4_4_partitioned_nn"`;
the Python-master closed loop with the TwoLinkArm FMU equals `plant-service simulate`."""

import subprocess

import numpy as np
import pytest

from conftest import ROOT, TARGET, VERSIONS, ClosedLoop, read_trajectory

H = 0.001
STEPS = 2_000  # the first 2 s of the 10 s scenario


@pytest.fixture(scope="module")
def partitioned_trajectory(tmp_path_factory):
    exe = TARGET / "release" / "plant-service"
    if not exe.is_file():
        pytest.fail(f"{exe} not built (run `cargo build --release --workspace --bins`)")
    out = tmp_path_factory.mktemp("simulate-partitioned")
    scenario = ROOT / "scenarios" / "ex4_4_partitioned_nn.toml"
    subprocess.run([str(exe), "simulate", str(scenario), "--out", str(out), "--duration", str(STEPS * H)],
                   check=True, capture_output=True)
    return read_trajectory(out / "trajectory.csv")


@pytest.mark.parametrize("version", VERSIONS)
def test_partitioned_nn_closed_loop_equals_simulate(unzipped, partitioned_trajectory, version):
    loop = ClosedLoop(version, unzipped, controller_params={"scenario": "ex4_4_partitioned_nn"})
    got = loop.run(STEPS, H)
    loop.free()
    ref = partitioned_trajectory
    assert got.shape[0] == len(ref["t"]) == STEPS + 1
    for i, name in enumerate(["t", "q1", "q2", "dq1", "dq2", "tau1", "tau2", "r_norm", "W_norm"]):
        err = np.max(np.abs(got[:, i] - ref[name]))
        assert err <= 1e-12, f"{name}: max |FMU - simulate| = {err:.3e}"
    # the partitioned NN has no hidden layer V: V_norm is 0
    assert np.all(got[:, 9] == 0.0)
