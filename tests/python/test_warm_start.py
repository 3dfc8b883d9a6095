"""nc.simulate(..., initial_state=FILE): the warm start of `--initial-state` in the Python
package — the same run as `plant-service simulate --initial-state` bit for bit, and the same
refusals (StateError naming the file and what differs)."""

import pytest

import nncontrol as nc
from conftest import ROOT, rust_simulate

CSTR = ROOT / "scenarios" / "ex6_3_3_cstr_case1.toml"


def test_warm_start_equals_the_cli_and_learns(tmp_path):
    cold = nc.simulate(CSTR, duration=20, out=tmp_path / "cold")
    state = tmp_path / "cold" / "controller_state.bin"
    assert cold.summary["files"]["controller_state.bin"] == "written"
    warm = nc.simulate(CSTR, duration=2, initial_state=state)
    assert warm.summary["initial_state"] == str(state)
    rust = rust_simulate(CSTR, tmp_path / "rust", "--duration", "2", "--initial-state", str(state))
    assert warm.trajectory_digest == rust["trajectory_digest"]
    short = nc.simulate(CSTR, duration=2)
    assert warm.trajectory_digest != short.trajectory_digest
    # The learned state starts where the first run ended: its weights, not the initial ones.
    assert warm.controller_state[0].tolist() != short.controller_state[0].tolist()


def test_a_state_of_another_scenario_or_a_damaged_one_is_refused(tmp_path):
    nc.simulate(CSTR, duration=1, out=tmp_path / "cold")
    state = tmp_path / "cold" / "controller_state.bin"
    other = ROOT / "scenarios" / "ex6_3_3_cstr_case2.toml"
    with pytest.raises(nc.StateError, match="plant.b = 7.0 in the file, 8.0 here") as e:
        nc.simulate(other, duration=0.1, initial_state=state)
    assert str(state) in str(e.value)
    damaged = tmp_path / "damaged.bin"
    damaged.write_bytes(state.read_bytes()[:-3])
    with pytest.raises(nc.StateError, match="truncated"):
        nc.simulate(CSTR, duration=0.1, initial_state=damaged)
