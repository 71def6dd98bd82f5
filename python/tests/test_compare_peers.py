"""compare_peers.py checks a peer's version and answer before timing it: a stub peer that is too
old, gives another answer, or is missing stops the run with a message and exit status 2."""
import os
import pathlib
import subprocess
import sys
import textwrap

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "python" / "benchmarks" / "compare_peers.py"

# Enough of pyfuzzylite's API for compare_peers' Table-1 engine; every output is 0.25.
WRONG_FUZZYLITE = '''
import numpy as np
__version__ = "8.0.6"
class _Any:
    def __init__(self, *a, **k):
        self.value = 0.0
class Ramp(_Any): pass
class Triangle(_Any): pass
class Constant(_Any): pass
class WeightedAverage(_Any): pass
class Minimum(_Any): pass
class General(_Any): pass
class InputVariable(_Any): pass
class OutputVariable(_Any): pass
class RuleBlock(_Any): pass
class Rule:
    @staticmethod
    def create(text):
        return text
class Engine:
    def __init__(self, input_variables, output_variables, rule_blocks):
        self.inputs = {"s": input_variables[0], "sd": input_variables[1]}
        self.out = output_variables[0]
    def input_variable(self, name):
        return self.inputs[name]
    def output_variable(self, name):
        return self.out
    def process(self):
        self.out.value = np.full(np.shape(self.inputs["s"].value), 0.25)
'''


def run(tmp_path, stub, *args):
    pkg = tmp_path / "fuzzylite"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(textwrap.dedent(stub))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run(
        [sys.executable, str(SCRIPT), "--only", "fuzzy", "--no-write", *args],
        capture_output=True, text=True, env=env, timeout=300,
    )


def test_an_old_peer_version_fails_with_a_message(tmp_path):
    p = run(tmp_path, '__version__ = "7.1.1"\n')
    assert p.returncode == 2, p.stdout + p.stderr
    assert "fuzzylite 7.1.1 is older than 8.0" in p.stderr
    assert "faster" not in p.stdout  # nothing was timed or printed as a result


def test_a_peer_with_another_answer_fails_with_a_message(tmp_path):
    p = run(tmp_path, WRONG_FUZZYLITE)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "fuzzylite gives another answer than rafsmc" in p.stderr
    assert "not timed" in p.stderr


def test_a_missing_peer_fails_unless_skipped(tmp_path):
    p = run(tmp_path, 'raise ImportError("simulated: not installed")\n')
    assert p.returncode == 2, p.stdout + p.stderr
    assert "fuzzylite: not installed" in p.stderr and "--skip-missing" in p.stderr
    skipped = subprocess.run(
        [sys.executable, str(SCRIPT), "--only", "fuzzy", "--no-write", "--skip-missing"],
        capture_output=True, text=True, timeout=300,
        env=dict(os.environ, PYTHONPATH=str(tmp_path)),
    )
    assert skipped.returncode == 0, skipped.stderr
    assert "pyfuzzylite not installed (skipped)" in skipped.stdout


@pytest.mark.parametrize("text, want", [("8.0.6", (8, 0, 6)), ("2.7.0rc1", (2, 7, 0)), ("3", (3,)), ("dev", ())])
def test_version_parsing(text, want):
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        import compare_peers
    finally:
        sys.path.pop(0)
    assert compare_peers.version_tuple(text) == want


def test_a_partial_run_keeps_the_rows_it_did_not_measure():
    """`--only` rewrites its own rows of RESULTS.md (named by their first cell, which may itself
    hold a `|`) in place and keeps every other row: a run of one section once wiped the rest."""
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        import compare_peers
    finally:
        sys.path.pop(0)
    old_text = "\n".join([
        "intro", "", "| what | measured | target | note |", "|---|---|---|---|",
        "| forward_dynamics: |rafsmc − Pinocchio| | 1.9e-14 |  |  |",
        "| 7×7 inference: rafsmc | 19.3 ns |  | old |",
        "| lanes | 1.6× | ≥ 2.5× |  |",
        "", "## Rust", "", "| bench | median | 95 % interval |", "|---|---|---|",
        "| fuzzy/a | 1 ns | 1 – 1 |", "| lanes/b | 2 ms | 2 – 2 |", "",
    ])
    old = compare_peers.table_lines(old_text, "| what | measured | target | note |")
    assert len(old) == 3 and old[0].startswith("| forward_dynamics")
    merged = compare_peers.merge_rows(old, ["| 7×7 inference: rafsmc | 18.0 ns |  | new |", "| brand new | 1 |  |  |"],
                                      ["| 7×7 inference: rafsmc |", "| brand new |"])
    assert merged == [old[0], "| 7×7 inference: rafsmc | 18.0 ns |  | new |", old[2], "| brand new | 1 |  |  |"]
    crit = compare_peers.table_lines(old_text, "| bench | median | 95 % interval |")
    assert compare_peers.merge_rows(crit, ["| lanes/b | 3 ms | 3 – 3 |"], ["| lanes/b |"]) == [
        "| fuzzy/a | 1 ns | 1 – 1 |", "| lanes/b | 3 ms | 3 – 3 |"]
    assert compare_peers.table_lines("no table", "| bench | median | 95 % interval |") == []
