"""Shared helpers of the rafsmc_rs tests."""
import json
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def arm_fixture():
    """Rust values of B, C, g and forward dynamics (tests/data/arm_fixture.json, checked by tests/fixture.rs)."""
    return json.loads((ROOT / "tests" / "data" / "arm_fixture.json").read_text())


def short(scenario, duration):
    """A copy of a scenario dict with another duration [s]."""
    s = json.loads(json.dumps(scenario))
    s["sim"]["duration"] = duration
    return s
