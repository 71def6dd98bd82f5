"""The README's Python quickstart runs as written."""
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_quickstart_runs(capsys):
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python quickstart", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert 8 <= len(code.strip().splitlines()) <= 14
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "IAE per joint" in out
    assert "(4, 4001, 3) 95.53" in out


def test_gymnasium_snippet_runs(capsys):
    import pytest
    pytest.importorskip("gymnasium")
    text = (ROOT / "README.md").read_text()
    section = text.split("## Gymnasium (RL and residual RL)", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "(256, 22) float64 [0.001 0.001]" in out


def test_study_snippet_runs(capsys):
    text = (ROOT / "README.md").read_text()
    section = text.split("## Studies (Monte-Carlo and sweeps)", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert out.splitlines()[0] == "(16, 3) ['diverged', 'exceed', 'mean', 'median', 'metric', 'n', 'p95', 'p99', 'worst']"
    assert "[ 8. 10. 12.] (3,)" in out


def test_bring_your_own_fuzzy_system_snippet_runs(capsys):
    text = (ROOT / "README.md").read_text()
    section = text.split("## Bring your own fuzzy system", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("['e', 'ed'] ['k'] [")
    assert out[1] == "Name='k_tuner' | True"
    assert out[2] == "True True"
