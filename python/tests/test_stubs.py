"""The type stubs are the module: `mypy.stubtest` finds no difference between
`python/rafsmc_rs/_rafsmc_rs.pyi` and the compiled module (allowlist: only what the stub cannot
say the way the runtime does, each line with its reason), and the runtime signatures are the
documented ones (keyword names, defaults that `inspect` can show)."""
import inspect
import pathlib
import subprocess
import sys

import pytest

import rafsmc_rs

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_stubtest_finds_no_difference():
    pytest.importorskip("mypy", reason="mypy is not installed: pip install mypy")
    allow = ROOT / "python" / "tests" / "stubtest_allowlist.txt"
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "rafsmc_rs._rafsmc_rs", "--allowlist", str(allow)],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]


def test_runtime_signatures_are_the_documented_ones():
    sc = rafsmc_rs.paper_scenario("tracking", "smc")
    sc["sim"]["duration"] = 0.01
    assert len(rafsmc_rs.Simulation(scenario=sc).run().metrics["iae"]) == 3
    fs = rafsmc_rs.FuzzySystem.fsmc()
    assert rafsmc_rs.FuzzySystem.from_dict(d=fs.to_dict()).evaluate(0.3, -0.2) == fs.evaluate(0.3, -0.2)
    assert rafsmc_rs.Arm(params=None).dof == 3
    run = inspect.signature(rafsmc_rs.Simulation.run)
    assert run.parameters["chunk_seconds"].default == 1.0 and run.parameters["log"].default is None
    assert list(inspect.signature(rafsmc_rs.Simulation).parameters) == ["scenario"]
    for cls in (rafsmc_rs.Arm, rafsmc_rs.FuzzySystem, rafsmc_rs.Simulation, rafsmc_rs.Run):
        with pytest.raises(TypeError):
            type("Sub", (cls,), {})


def test_readme_python_and_examples_type_check(tmp_path):
    """mypy (with the stubs) on every ```python block of the README and on python/examples/."""
    import re

    pytest.importorskip("mypy", reason="mypy is not installed: pip install mypy")
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) >= 5, "the README's Python examples"
    for i, block in enumerate(blocks):
        (tmp_path / f"readme_block_{i:02d}.py").write_text(block)
    out = subprocess.run([sys.executable, "-m", "mypy", "--ignore-missing-imports", "--check-untyped-defs",
                          "--no-incremental", str(ROOT / "python" / "examples"), str(tmp_path)],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert out.stdout.startswith("Success: no issues found in ")
