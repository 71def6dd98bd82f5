"""Bad input never crashes the process; results are bit-identical across threads and processes."""
import json
import pathlib
import subprocess
import sys
import warnings

import numpy as np
import pytest

import rafsmc_rs

HERE = pathlib.Path(__file__).resolve().parent


def test_battery_of_bad_inputs_in_a_subprocess():
    proc = subprocess.run([sys.executable, str(HERE / "battery.py")], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"the child crashed ({proc.returncode}):\n{proc.stderr[-3000:]}"
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["failures"] == [], "\n".join(report["failures"])
    assert report["checked"] >= 200, report["checked"]


def sixteen():
    out = []
    for i in range(16):
        s = rafsmc_rs.paper_scenario("tracking" if i % 2 == 0 else "pick-and-place",
                                     (rafsmc_rs.CONTROLLERS + ("ctc", "rafsmc-k"))[i % 8])
        s["sim"]["duration"] = 0.3
        s["uncertainty"]["onset"]["time"] = 0.1
        out.append(s)
    return out


def test_rollouts_bit_identical_at_1_2_4_threads():
    runs = {t: rafsmc_rs.rollouts(sixteen(), threads=t) for t in (1, 2, 4)}
    for t in (2, 4):
        for key in ("q", "qd", "u", "s", "k", "lam", "d_est"):
            np.testing.assert_array_equal(runs[1][key], runs[t][key])


CHILD = """
import hashlib, json, sys
sys.path.insert(0, {here!r})
import rafsmc_rs
from test_hardening import sixteen
out = rafsmc_rs.rollouts(sixteen(), threads=2)
h = hashlib.sha256()
for key in ("t", "q", "qd", "u", "s", "k", "lam", "d_est"):
    h.update(out[key].tobytes())
print(h.hexdigest())
"""


def test_rollouts_bit_identical_across_processes():
    digests = []
    for _ in range(2):
        proc = subprocess.run([sys.executable, "-c", CHILD.format(here=str(HERE))], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        digests.append(proc.stdout.strip())
    assert digests[0] == digests[1] and len(digests[0]) == 64


def test_divergence_is_flagged_per_scenario_and_masked():
    good = rafsmc_rs.paper_scenario("tracking", "ctc")
    good["sim"]["duration"] = 1.0
    good["uncertainty"] = {"friction": {"enabled": False}, "disturbance": {"enabled": False},
                           "link3_change": {"enabled": False}}
    bad = json.loads(json.dumps(good))
    bad["sim"]["max_abs_q"] = 1.5  # the reference reaches 1.5 rad at t = 2/3 s
    out = rafsmc_rs.rollouts([good, bad], threads=2)
    assert out["diverged"].tolist() == [False, True]
    n = out["n_samples"]
    assert n[0] == 1001 and 660 <= n[1] <= 667
    assert np.isnan(out["q"][1, n[1]:]).all() and np.isfinite(out["q"][1, :n[1]]).all()
    run = rafsmc_rs.Simulation(bad).run()
    assert run.outcome["status"] == "diverged"
    assert abs(run.outcome["t"] - 2.0 / 3.0) <= bad["sim"]["dt"] and run.outcome["joint"] == 0


def test_stability_bound_warns_with_its_value():
    s = rafsmc_rs.paper_scenario("pick-and-place", "rafsmc-k-lambda")
    s["sim"]["dt"] = 5e-5
    s["sim"]["duration"] = 0.01
    with pytest.warns(RuntimeWarning, match=r"sim.dt.*3.9994e-5"):
        rafsmc_rs.Simulation(s)
    s["sim"]["dt"] = 2e-5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rafsmc_rs.Simulation(s)
