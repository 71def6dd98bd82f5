"""`rafsmc study FILE.toml` / `python -m rafsmc_rs.study_cli`: a study from a file, its report, and
clear errors before any run."""
import csv
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import rafsmc_rs
from rafsmc_rs import study

ROOT = pathlib.Path(__file__).resolve().parents[2]
STUDY = """
n = 3
seed = 1
threads = 2
experiment = "tracking"
laws = ["smc", "rasmc"]
spec = 0.05
[uncertainty]
"plant.link_mass[0]" = { scale = { uniform = [0.8, 1.2] } }
"uncertainty.onset.time" = { uniform = [0.5, 3.0] }
"uncertainty.friction.viscous[1]" = { choice = [2.0, 8.0], p = [0.25, 0.75] }
"""


def cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "rafsmc_rs.study_cli", *map(str, args)],
                          capture_output=True, text=True, timeout=600, **kw)


def test_a_study_file_gives_the_report_of_monte_carlo(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(STUDY)
    p = cli(f, "--out", tmp_path / "out")
    assert p.returncode == 0, p.stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert sorted(report["laws"]) == ["rasmc", "smc"] and report["settings"]["n"] == 3
    space = {"plant.link_mass[0]": study.Scale(study.Uniform(0.8, 1.2)),
             "uncertainty.onset.time": study.Uniform(0.5, 3.0),
             "uncertainty.friction.viscous[1]": study.Choice([2.0, 8.0], [0.25, 0.75])}
    want = study.monte_carlo(rafsmc_rs.paper_scenario("tracking", "rasmc"), 3, uncertainty=space, seed=1)
    got = report["laws"]["rasmc"]
    assert got["mean"] == want.summary()["mean"] and got["exceed"]["spec"] == 0.05
    assert got["worst"]["drawn"]["uncertainty.onset.time"] == want.params["uncertainty.onset.time"][got["worst"]["index"]]
    rows = list(csv.DictReader(open(tmp_path / "out" / "runs.csv")))
    assert len(rows) == 6 and {r["law"] for r in rows} == {"smc", "rasmc"}
    r = [r for r in rows if r["law"] == "rasmc"][2]
    assert float(r["iae_total"]) == want.metrics["iae"][2].sum()
    assert (tmp_path / "out" / "iae.png").stat().st_size > 1000
    assert "rasmc: mean total IAE" in p.stdout


def test_the_rafsmc_binary_runs_it(tmp_path):
    exe = ROOT / "target" / "release" / "rafsmc"
    if not exe.exists():
        pytest.skip("target/release/rafsmc not built")
    f = tmp_path / "s.json"
    base = rafsmc_rs.paper_scenario("tracking", "ctc")
    base["sim"]["duration"] = 0.2
    (tmp_path / "base.json").write_text(json.dumps(base))
    f.write_text(json.dumps({"n": 2, "seed": 3, "base": "base.json", "uncertainty": "paper"}))
    p = subprocess.run([str(exe), "study", str(f), "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       timeout=600, env=dict(os.environ, RAFSMC_PYTHON=sys.executable))
    assert p.returncode == 0, p.stderr
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    want = study.monte_carlo(base, 2, seed=3)
    assert report["laws"]["ctc"]["mean"] == want.summary()["mean"]
    bad = subprocess.run([str(exe), "study", str(f)], capture_output=True, text=True, timeout=60,
                         env=dict(os.environ, RAFSMC_PYTHON=str(tmp_path / "no-python")))
    assert bad.returncode == 2 and "RAFSMC_PYTHON" in bad.stderr


@pytest.mark.parametrize("text, message", [
    ("n = 2\nexperiment = \"tracking\"\nbogus = 1\n", "unknown key(s) ['bogus']"),
    ("n = 2\nexperiment = \"walking\"\n", "experiment = 'walking'"),
    ("n = 2\nexperiment = \"tracking\"\n[uncertainty]\n\"plant.link_mass[0]\" = { uniform = [2.0, 1.0] }\n", "lo = 2.0 > hi = 1.0"),
    ("n = 2\nexperiment = \"tracking\"\n[uncertainty]\n\"plant.nope\" = { uniform = [1.0, 2.0] }\n", "plant.nope does not exist"),
    ("n = 2\nexperiment = \"tracking\"\n[uncertainty]\n\"plant.link_mass[0]\" = { triangle = [1, 2] }\n", "give exactly one of"),
    ("n = 2\nexperiment = \"tracking\"\nbase = \"x.toml\"\n", "not both"),
])
def test_bad_study_files_are_errors_before_any_run(tmp_path, text, message):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    p = cli(f, "--out", tmp_path / "out")
    assert p.returncode == 2, p.stdout + p.stderr
    assert message in p.stderr and str(f) in p.stderr
    assert not (tmp_path / "out").exists()


def test_a_base_scenario_table_gets_its_defaults(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('n = 2\nseed = 4\nuncertainty = "paper"\n[base.controller]\nkind = "ctc"\n[base.sim]\nduration = 0.1\n')
    p = cli(f, "--out", tmp_path / "out")
    assert p.returncode == 0, p.stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    (tmp_path / "base.toml").write_text('[controller]\nkind = "ctc"\n[sim]\nduration = 0.1\n')
    base = rafsmc_rs.load_scenario(tmp_path / "base.toml")  # what the same scenario file gives
    want = study.monte_carlo(base, 2, seed=4)
    assert list(report["laws"]) == ["ctc"] and report["laws"]["ctc"]["mean"] == want.summary()["mean"]
