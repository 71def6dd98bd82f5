"""rafsmc_rs.Simulation, Run and rollouts: step/run agreement, shapes, determinism, errors."""
import json

import numpy as np
import pytest

import rafsmc_rs
from conftest import short

FIELDS_3 = ("q", "qd", "q_ref", "qd_ref", "e", "s", "u", "k", "lam", "d_est")


def test_module_surface():
    assert rafsmc_rs.CONTROLLERS == ("smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda")
    assert isinstance(rafsmc_rs.__version__, str) and rafsmc_rs.__version__.count(".") == 2
    s = rafsmc_rs.paper_scenario("pick-and-place", "rafsmc-k-lambda")
    assert set(s) == {"arm", "uncertainty", "reference", "controller", "sim", "initial"}
    assert s["controller"]["kind"] == "rafsmc-k-lambda"
    assert list(s["controller"]["gain_range"]) == [25000.0, 50000.0]
    assert s["sim"]["duration"] == 12.0 and s["uncertainty"]["onset"]["time"] == 4.0
    json.dumps(s)  # a plain, JSON-able dict


def ctc_torque(arm, obs, lam, k):
    """The computed-torque law in Python: u = B (q̈d − (λ+k) ė − kλ e) + C q̇ + g."""
    e = obs["q"] - obs["q_ref"]
    ed = obs["qd"] - obs["qd_ref"]
    v = obs["qdd_ref"] - (lam + k) * ed - k * lam * e
    return arm.mass_matrix(obs["q"]) @ v + arm.bias(obs["q"], obs["qd"])


def test_step_with_ctc_torque_reproduces_run():
    scenario = short(rafsmc_rs.paper_scenario("tracking", "ctc"), 0.2)
    scenario["controller"] = {"kind": "ctc", "slope": [20.0, 30.0, 40.0], "gain": [50.0, 60.0, 70.0]}
    lam, k = np.array([20.0, 30.0, 40.0]), np.array([50.0, 60.0, 70.0])
    reference = rafsmc_rs.Simulation(scenario).run()
    sim = rafsmc_rs.Simulation(scenario)
    arm = rafsmc_rs.Arm()
    obs = sim.reset()
    every = scenario["sim"]["log_every"]
    q, u = [], []
    step = 0
    while not obs["done"]:
        if step % every == 0:
            q.append(obs["q"])
        tau = ctc_torque(arm, obs, lam, k)
        if step % every == 0:
            u.append(tau)
        obs = sim.step(tau)
        step += 1
    assert step == sim.n_steps == 10000
    # run() also records the final state at t = duration, with the law evaluated there.
    q.append(obs["q"])
    u.append(ctc_torque(arm, obs, lam, k))
    assert reference.t[-1] == obs["t"] == 0.2
    np.testing.assert_allclose(np.array(q), reference.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array(u), reference.u, rtol=1e-12, atol=1e-9)
    # The scenario's own controller through step() gives the same bits as run().
    scenario["sim"]["log_every"] = 1
    every_step = rafsmc_rs.Simulation(scenario).run()
    sim = rafsmc_rs.Simulation(scenario)
    sim.reset()
    own = np.array([sim.step()["u"] for _ in range(100)])
    np.testing.assert_array_equal(own, every_step.u[:100])


def test_run_shapes_dtypes_and_metrics():
    run = rafsmc_rs.Simulation(short(rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda"), 0.5)).run()
    assert len(run) == 501  # every 1 ms, and the final state at t = duration
    assert run.t.shape == (501,) and run.t.dtype == np.float64 and run.t[-1] == 0.5
    for f in FIELDS_3:
        a = getattr(run, f)
        assert a.shape == (501, 3) and a.dtype == np.float64, f
    assert run.outcome == {"status": "completed"}
    for key in ("iae", "itae", "iae_sum", "itae_sum", "ise", "max_abs_e", "rms_u", "chattering"):
        assert len(run.metrics[key]) == 3
    assert np.all((run.k >= 5000.0 - 1e-9) & (run.k <= 15000.0 + 1e-9))


def test_step_dict_done_and_stepping_after_done():
    sim = rafsmc_rs.Simulation(short(rafsmc_rs.paper_scenario("tracking", "smc"), 1e-3))
    obs = sim.reset()
    assert set(obs) == {"t", "q", "qd", "q_ref", "qd_ref", "qdd_ref", "e", "s", "u", "k", "lam", "d_est", "done", "diverged"}
    assert obs["t"] == 0.0 and not obs["done"] and obs["q"].shape == (3,)
    n = 0
    while not obs["done"]:
        obs = sim.step()
        n += 1
    assert n == 50 and sim.done and abs(obs["t"] - 1e-3) < 1e-15
    assert np.all(obs["k"] == 15000.0)
    with pytest.raises(RuntimeError, match="ended"):
        sim.step()
    assert not sim.reset()["done"]


def eight_scenarios():
    out = []
    for i, c in enumerate(rafsmc_rs.CONTROLLERS + ("ctc", "rafsmc-k")):
        s = short(rafsmc_rs.paper_scenario("tracking" if i % 2 == 0 else "pick-and-place", c), 0.3)
        s["initial"] = {"kind": "given", "q": [0.01 * i, 0.0, -0.01 * i], "qd": [0.0, 0.0, 0.0]}
        out.append(s)
    return out


def test_rollouts_equal_separate_runs_bit_for_bit():
    scenarios = eight_scenarios()
    singles = [rafsmc_rs.Simulation(s).run() for s in scenarios]
    for threads in (1, 2):
        batch = rafsmc_rs.rollouts(scenarios, threads=threads)
        assert batch["q"].shape == (8, 301, 3) and batch["t"].shape == (8, 301)
        assert list(batch["n_samples"]) == [301] * 8 and (batch["t"][:, -1] == 0.3).all() and not batch["diverged"].any()
        for i, run in enumerate(singles):
            for f in FIELDS_3:
                np.testing.assert_array_equal(batch[f][i], getattr(run, f))
            np.testing.assert_array_equal(batch["metrics"]["iae"][i], run.metrics["iae"])
    default = rafsmc_rs.rollouts(scenarios)
    np.testing.assert_array_equal(default["u"], rafsmc_rs.rollouts(scenarios, threads=1)["u"])


def _random_mixed(rng, n):
    """Mixed scenarios for the lane-batched loop: all laws, both experiments, random plants, initial
    states, dt, substeps, durations, onsets, log rates; about one in eight diverges."""
    ids = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"]
    out = []
    for _ in range(n):
        s = rafsmc_rs.paper_scenario(str(rng.choice(["tracking", "pick-and-place"])), str(rng.choice(ids)))
        s["sim"].update(dt=float(rng.choice([2e-5, 5e-5, 1e-4])), substeps=int(rng.integers(1, 4)),
                        duration=float(rng.uniform(0.002, 0.02)), log_every=int(rng.integers(1, 30)))
        s["uncertainty"]["onset"]["time"] = float(rng.uniform(0.0, s["sim"]["duration"]))
        plant = dict(s["arm"])
        plant["link_mass"] = [m * float(rng.uniform(0.8, 1.2)) for m in plant["link_mass"]]
        s["plant"] = plant
        if rng.random() < 0.5:
            s["initial"] = {"kind": "given", "q": rng.uniform(-0.5, 0.5, 3).tolist(), "qd": rng.uniform(-0.5, 0.5, 3).tolist()}
        if rng.random() < 0.125:
            s["sim"]["dt"] = 2e-3  # far above the sampled loop's stability bound: diverges
        out.append(s)
    return out


@pytest.mark.filterwarnings("ignore:sim.dt")
def test_rollouts_of_mixed_batches_equal_separate_runs_at_any_size_and_thread_count():
    rng = np.random.default_rng(5)
    pool = _random_mixed(rng, 67)
    singles = [rafsmc_rs.Simulation(s).run() for s in pool]
    assert 3 <= sum(r.outcome["status"] == "diverged" for r in singles) < 30
    for size in (1, 3, 4, 9, 33, 67):
        picks = rng.choice(len(pool), size=size, replace=False)
        for threads in (1, 2):
            batch = rafsmc_rs.rollouts([pool[i] for i in picks], threads=threads)
            for row, i in enumerate(picks):
                run = singles[i]
                n = len(run)
                assert batch["n_samples"][row] == n
                assert batch["diverged"][row] == (run.outcome["status"] == "diverged")
                np.testing.assert_array_equal(batch["t"][row, :n], run.t)
                assert np.isnan(batch["t"][row, n:]).all()
                for f in FIELDS_3:
                    np.testing.assert_array_equal(batch[f][row, :n], getattr(run, f))
                    # The arrays start uninitialised: every padded element must have been written.
                    assert np.isnan(batch[f][row, n:]).all(), f
                for m in ("iae", "ise", "rms_u", "chattering", "max_abs_e"):
                    np.testing.assert_array_equal(batch["metrics"][m][row], run.metrics[m])


def _as_general(x):
    """`x` with every float a `numpy.float64` and every dict an `OrderedDict`: the same values, but
    not plain data, so the binding reads it with pythonize instead of its plain-data reader."""
    from collections import OrderedDict

    if isinstance(x, dict):
        return OrderedDict((k, _as_general(v)) for k, v in x.items())
    if isinstance(x, (list, tuple)):
        return [_as_general(v) for v in x]
    return np.float64(x) if type(x) is float else x


@pytest.mark.filterwarnings("ignore:sim.dt")
def test_the_plain_data_reader_and_pythonize_read_the_same_scenarios():
    import pathlib
    import tomllib

    rng = np.random.default_rng(11)
    pool = _random_mixed(rng, 24)
    root = pathlib.Path(__file__).resolve().parents[2]
    tuned = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
    tuned["controller"] = tomllib.loads((root / "studies" / "tuned" / "tuned.toml").read_text())["controller"]
    table = short(rafsmc_rs.paper_scenario("pick-and-place", "rafsmc-k"), 0.01)
    table["controller"]["gain_tuner"] = {"table": {"inputs": [[-0.05, 0.05], [-0.04, 0.06]], "centres": [float(c) for c in range(7)]}}
    for s in pool + [tuned, table]:
        a, b = rafsmc_rs.Simulation(s), rafsmc_rs.Simulation(_as_general(s))
        assert a.scenario() == b.scenario()
        if s is not tuned:
            ra, rb = a.run(), b.run()
            for f in ("q", "u", "k", "lam"):
                np.testing.assert_array_equal(getattr(ra, f), getattr(rb, f))
    # Integers where floats go, tuples where lists go: read as pythonize reads them.
    s = rafsmc_rs.paper_scenario("tracking", "smc")
    s["arm"]["link_mass"] = (10, 10, 20)
    got = rafsmc_rs.Simulation(s).scenario()["arm"]["link_mass"]
    assert list(got) == [10.0, 10.0, 20.0] and all(type(m) is float for m in got)


@pytest.mark.parametrize("mutate, needle", [
    (lambda s: s.update(sim=list(s["sim"].values())), "scenario.sim"),  # a struct as a list
    (lambda s: s["arm"].update(link_mass=(10.0, 10.0, 10.0, 10.0)), "arm.link_mass"),  # too long
    (lambda s: s["arm"].update(link_mass=[10.0, None, 10.0]), "arm.link_mass"),
    (lambda s: s["sim"].update(log_every=2.0), "sim.log_every"),
    (lambda s: s["sim"].update({1: 2}), "scenario.sim"),
    (lambda s: s["uncertainty"]["onset"].update(mode="later"), "uncertainty.onset.mode"),
])
def test_what_pythonize_refuses_the_plain_data_reader_refuses(mutate, needle):
    """Where the plain-data reader would be laxer than pythonize (a struct as a list, a tuple too
    long), it refuses, and pythonize's error, naming the field, is what the user sees."""
    s = rafsmc_rs.paper_scenario("tracking", "rasmc")
    mutate(s)
    for obj in (s, _as_general(s)):
        with pytest.raises(ValueError) as e:
            rafsmc_rs.Simulation(obj)
        assert needle in str(e.value)


@pytest.mark.parametrize("mutate, exc, needle", [
    (lambda s: s["sim"].update(dt=-1e-3), ValueError, "sim.dt"),
    (lambda s: s["sim"].update(dt=float("nan")), ValueError, "sim.dt"),
    (lambda s: s["sim"].update(substeps=0), ValueError, "sim.substeps"),
    (lambda s: s.update(colour="red"), ValueError, "colour"),
    (lambda s: s["sim"].update(step=1), ValueError, "step"),
    (lambda s: s["controller"].update(kind="pid"), ValueError, "controller"),
    (lambda s: s["arm"].update(link_mass=[10.0, 0.0, 10.0]), ValueError, "arm.link_mass[1]"),
    (lambda s: s["arm"].update(link_mass=[10.0, 10.0]), ValueError, "link_mass"),
    (lambda s: s["controller"].update(gain_range=[9.0, 1.0]), ValueError, "controller.gain_range[1]"),
    (lambda s: s["sim"].update(duration="long"), ValueError, "duration"),
])
def test_bad_scenarios_name_the_field(mutate, exc, needle):
    s = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
    mutate(s)
    with pytest.raises(exc) as e:
        rafsmc_rs.Simulation(s)
    assert needle in str(e.value)
    with pytest.raises(exc) as e:
        rafsmc_rs.rollouts([rafsmc_rs.paper_scenario("tracking", "smc"), s])
    assert "scenarios[1]" in str(e.value) and needle in str(e.value)


def _overflowing_start(joint):
    """A scenario that reads and validates but fails when built: its reference's start overflows,
    in `initial.q[0]` (joint 0) or `initial.qd[1]` (joint 1)."""
    s = rafsmc_rs.paper_scenario("tracking", "smc")
    s["sim"]["duration"] = 0.002
    term = {"amplitude": [1e308, 0.0, 0.0], "omega": [1.0, 1.0, 1.0], "phase": [np.pi / 2, 0.0, 0.0]}
    if joint == 1:
        term = {"amplitude": [0.0, 1e300, 0.0], "omega": [1.0, 1e10, 1.0], "phase": [0.0, 0.0, 0.0]}
    s["reference"] = {"kind": "sinusoids", "offset": [1e308 * (joint == 0), 0.0, 0.0], "terms": [term]}
    return s


def test_rollouts_reports_the_first_scenario_that_fails_to_build_on_any_thread_count():
    # The simulations are built on the threads, each thread a share of the batch: the error is
    # still the first failing scenario's, named by its index.
    good = rafsmc_rs.paper_scenario("tracking", "rasmc")
    good["sim"]["duration"] = 0.002
    for first, second, needle in ((0, 1, "initial.q[0]"), (1, 0, "initial.qd[1]")):
        batch = [good] * 40
        batch[29], batch[35] = _overflowing_start(second), _overflowing_start(first)
        batch[7] = _overflowing_start(first)
        for threads in (1, 2, 3):
            with pytest.raises(ValueError) as e:
                rafsmc_rs.rollouts(batch, threads=threads)
            assert str(e.value).startswith(f"scenarios[7]: invalid {needle}"), (threads, str(e.value))
    with pytest.raises(ValueError, match=r"^scenarios\[1\]: invalid initial.qd\[1\] = inf"):
        rafsmc_rs.rollouts([good, _overflowing_start(1)], threads=2)


def test_rollouts_reports_a_bad_reading_before_any_build_error_on_any_thread_count():
    # The helpers build while the caller reads: a scenario that cannot be read still wins over an
    # earlier one that reads but cannot be built, and the helpers stop without hanging.
    good = rafsmc_rs.paper_scenario("tracking", "rasmc")
    good["sim"]["duration"] = 0.002
    unreadable = rafsmc_rs.paper_scenario("tracking", "rasmc")
    unreadable["sim"]["dt"] = -1e-3
    for at in (1, 25, 39):
        batch = [good] * 40
        batch[0] = _overflowing_start(0)
        batch[at] = unreadable
        for threads in (1, 2, 3):
            with pytest.raises(ValueError) as e:
                rafsmc_rs.rollouts(batch, threads=threads)
            assert str(e.value).startswith(f"scenarios[{at}]: ") and "sim.dt" in str(e.value), (threads, str(e.value))
    assert rafsmc_rs.rollouts([good] * 9, threads=2)["n_samples"].tolist() == [3] * 9


NESTED_CHILD = """
import collections.abc, json, rafsmc_rs

class Sim(collections.abc.Mapping):
    # A mapping read through Python code: each read of it runs a whole batch of its own.
    def __init__(self, d):
        self.d, self.calls = d, 0
    def __getitem__(self, k):
        if k == "dt":
            self.calls += 1
            inner = [rafsmc_rs.paper_scenario("tracking", "smc") for _ in range(3)]
            for s in inner:
                s["sim"]["duration"] = 0.002
            assert rafsmc_rs.rollouts(inner, threads=2)["n_samples"].tolist() == [3, 3, 3]
        return self.d[k]
    def __iter__(self):
        return iter(self.d)
    def __len__(self):
        return len(self.d)

batch, sims = [], []
for i in range(12):
    s = rafsmc_rs.paper_scenario("tracking", "rasmc")
    s["sim"]["duration"] = 0.002
    if i % 4 == 3:
        s["sim"] = Sim(s["sim"])
        sims.append(s["sim"])
    batch.append(s)
out = rafsmc_rs.rollouts(batch, threads=2)
print(json.dumps({"n_samples": out["n_samples"].tolist(), "nested": sum(m.calls >= 1 for m in sims)}))
"""


def test_rollouts_called_while_a_batch_is_read_runs_and_returns():
    # Reading a scenario may run Python code, and that code may call `rollouts`: the inner call
    # must not wait for helpers that wait for the outer reading (a deadlock, caught by the timeout).
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", NESTED_CHILD], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    # Every outer run whole, and each of the three `Sim` mappings ran a batch while being read.
    assert json.loads(done.stdout) == {"n_samples": [3] * 12, "nested": 3}


def test_bad_step_inputs():
    sim = rafsmc_rs.Simulation(short(rafsmc_rs.paper_scenario("tracking", "smc"), 0.01))
    sim.reset()
    for bad, needle in [(np.zeros(2), "shape (3,)"), (np.zeros((3, 1)), "shape (3,)"),
                        (np.array([0.0, np.nan, 0.0]), "tau[1]")]:
        with pytest.raises(ValueError) as e:
            sim.step(bad)
        assert needle in str(e.value) and "tau" in str(e.value)
    with pytest.raises(TypeError):
        rafsmc_rs.Simulation("tracking")
    with pytest.raises(ValueError, match="threads"):
        rafsmc_rs.rollouts([], threads=0)
    with pytest.raises(ValueError, match="juggling"):
        rafsmc_rs.paper_scenario("juggling", "smc")
    with pytest.raises(ValueError, match="controller.kind"):
        rafsmc_rs.paper_scenario("tracking", "pid")


def test_divergence_is_flagged_and_padded():
    good = short(rafsmc_rs.paper_scenario("tracking", "rasmc"), 0.5)
    bad = json.loads(json.dumps(good))
    bad["controller"]["gain"] = [50000.0] * 3
    bad["controller"]["slope"] = [5.0] * 3
    bad["sim"]["dt"] = 4.2e-5
    with pytest.warns(RuntimeWarning, match="stability bound"):
        sim = rafsmc_rs.Simulation(bad)
    run = sim.run()
    assert run.outcome["status"] == "diverged" and 0.0 < run.outcome["t"] < 0.5
    assert np.isfinite(run.q).all()


def test_load_scenario_reads_toml_and_json_with_defaults_and_clear_errors(tmp_path):
    toml_path = tmp_path / "s.toml"
    toml_path.write_text('[controller]\nkind = "rasmc"\n[sim]\nduration = 0.01\n[plant]\nlink_mass = [12.0, 12.0, 12.0]\n')
    s = rafsmc_rs.load_scenario(toml_path)
    assert s["controller"]["kind"] == "rasmc" and s["sim"]["duration"] == 0.01
    assert list(s["plant"]["link_mass"]) == [12.0] * 3 and list(s["arm"]["link_mass"]) == [10.0] * 3
    assert list(s["controller"]["gain"]) == [5000.0] * 3  # defaults filled in
    json_path = tmp_path / "s.json"
    json_path.write_text(__import__("json").dumps(s))
    assert rafsmc_rs.load_scenario(str(json_path)) == s
    # The true plant differs from the nominal arm: the run differs from the same scenario without it.
    run = rafsmc_rs.Simulation(s).run()
    nominal = dict(s)
    del nominal["plant"]
    assert not np.array_equal(run.q, rafsmc_rs.Simulation(nominal).run().q)
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant]\nlink_mass = [1.0, -1.0, 1.0]\n")
    with pytest.raises(ValueError, match=r"plant\.link_mass\[1\]"):
        rafsmc_rs.load_scenario(bad)
    with pytest.raises(OSError, match="missing.toml"):
        rafsmc_rs.load_scenario(tmp_path / "missing.toml")
