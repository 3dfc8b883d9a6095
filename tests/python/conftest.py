"""Shared pieces of the tests of the Python package nncontrol.

They run against the installed package (tests/run-all.sh builds the wheel once with maturin
and installs it into .venv) and compare with the already built
`<target>/release/plant-service simulate`, where <target> is $CARGO_TARGET_DIR or the
workspace's `target/`.
"""

import json
import os
import subprocess
from pathlib import Path

import mcap.reader
import pytest

ROOT = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
if not TARGET.is_absolute():
    TARGET = ROOT / TARGET
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
EX431 = ROOT / "scenarios" / "ex4_3_1_two_layer_nn.toml"
PLANT_SERVICE = TARGET / "release" / "plant-service"


def rust_simulate(scenario, out, *args):
    """summary.json of `plant-service simulate SCENARIO --out OUT ARGS` (exit 0, or 3 for a run
    that diverged: its summary is written all the same)."""
    assert PLANT_SERVICE.is_file(), f"{PLANT_SERVICE} is missing (the workspace build makes it)"
    r = subprocess.run([str(PLANT_SERVICE), "simulate", str(scenario), "--out", str(out), *args],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode in (0, 3), f"{scenario.name}: {r.stdout}\n{r.stderr}"
    return json.loads((Path(out) / "summary.json").read_text())


@pytest.fixture(scope="session")
def rust_summaries(tmp_path_factory):
    """{scenario stem: summary.json of plant-service simulate} for every scenario."""
    base = tmp_path_factory.mktemp("rust")
    return {s.stem: rust_simulate(s, base / s.stem) for s in SCENARIOS}


def without_files(summary):
    """A summary without its `files` entry: that entry lists the output files written beside
    summary.json (the command line writes trajectory.csv and tracking.png; nc.simulate without
    `out=` writes none, so its `files` is empty). Everything else must be the same."""
    assert "files" in summary, sorted(summary)
    return {k: v for k, v in summary.items() if k != "files"}


def read_mcap(path):
    """An MCAP log read by the standard `mcap` reader (the indexed one, for a file on disk):
    {topic: [(log_time_ns, message as JSON)]} in file order; every channel JSON with a JSON
    schema."""
    topics = {}
    with open(path, "rb") as f:
        messages = mcap.reader.make_reader(f).iter_messages(log_time_order=False)
        for schema, channel, message in messages:
            assert channel.message_encoding == "json", channel
            assert schema is not None and schema.encoding == "jsonschema", channel.topic
            topics.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
    return topics
