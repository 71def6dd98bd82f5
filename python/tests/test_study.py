"""rafsmc_rs.study: Monte-Carlo and sweeps over scenario fields, deterministic, checked up front."""
import math

import numpy as np
import pytest

import rafsmc_rs
from rafsmc_rs import study


def short(exp="tracking", law="rafsmc-k-lambda", duration=0.05):
    s = rafsmc_rs.paper_scenario(exp, law)
    s["sim"]["duration"] = duration
    return s


def test_paper_uncertainty_draws_every_field_in_its_range():
    u = study.paper_uncertainty()
    assert len(u) == 6 + 3 * 4 + 12
    s = study.monte_carlo(short(), 40, seed=3)
    p = s.params
    base_arm = rafsmc_rs.paper_arm()
    for j in range(2):
        m = p[f"plant.link_mass[{j}]"] / base_arm["link_mass"][j]
        assert m.min() >= 0.8 and m.max() <= 1.2
    assert np.all(p["plant.link_mass[0]"] != p["plant.link_mass[1]"])  # independent draws
    assert 10 <= p["uncertainty.link3_change.to.mass"].min() and p["uncertainty.link3_change.to.mass"].max() <= 40
    assert 0.5 <= p["uncertainty.onset.time"].min() and p["uncertainty.onset.time"].max() <= 3.0
    w = p["uncertainty.disturbance.waves[2][3].omega"] / math.sqrt(2.0)
    assert w.min() >= 0.5 and w.max() <= 2.0
    v = p["uncertainty.friction.coulomb[1]"]
    assert v.min() >= 2 and v.max() <= 8
    # The drawn values are the ones run.
    assert s.scenarios[7]["plant"]["link_mass"][1] == p["plant.link_mass[1]"][7]
    assert s.scenarios[7]["uncertainty"]["onset"]["time"] == p["uncertainty.onset.time"][7]
    assert s.metrics["iae"].shape == (40, 3) and s.diverged.shape == (40,)


def test_same_seed_same_bits_whatever_the_threads_and_chunks():
    base = short()
    a = study.monte_carlo(base, 9, seed=11, threads=1)
    b = study.monte_carlo(base, 9, seed=11, threads=2, chunk=4)
    c = study.monte_carlo(base, 9, seed=12, threads=2)
    for k in a.metrics:
        assert np.array_equal(a.metrics[k], b.metrics[k]), k
    assert not np.array_equal(a.metrics["iae"], c.metrics["iae"])
    # Run i's values depend on (seed, i) only: the first 5 of a 9-run study are a 5-run study.
    d = study.monte_carlo(base, 5, seed=11)
    assert np.array_equal(d.metrics["iae"], a.metrics["iae"][:5])
    # And each run is the plain Simulation of its scenario.
    one = rafsmc_rs.Simulation(a.scenarios[4]).run()
    assert np.array_equal(one.metrics["iae"], a.metrics["iae"][4])


def test_summary_csv_and_spec_probability(tmp_path):
    s = study.monte_carlo(short(), 12, seed=0, uncertainty={"uncertainty.onset.time": study.Uniform(0.0, 0.04)})
    total = s.metrics["iae"].sum(axis=1)
    summ = s.summary(spec=float(np.median(total)))
    assert summ["n"] == 12 and summ["mean"] == pytest.approx(total.mean())
    assert summ["worst"]["value"] == total.max() and summ["worst"]["seed"] == [0, int(np.argmax(total))]
    ex = summ["exceed"]
    assert ex["count"] == int(np.sum(total > np.median(total))) and ex["ci95"][0] <= ex["p"] <= ex["ci95"][1]
    path = tmp_path / "s.csv"
    s.to_csv(path)
    rows = path.read_text().splitlines()
    assert len(rows) == 13 and rows[0].startswith("run,uncertainty.onset.time,diverged,")
    assert float(rows[1].split(",")[1]) == s.params["uncertainty.onset.time"][0]


def test_sweep_is_full_factorial():
    s = study.sweep(short(law="rasmc"), {"controller.gain[0]": [2000.0, 5000.0], "plant.link_mass[2]": [8.0, 10.0, 12.0]})
    assert len(s) == 6
    assert list(s.params["controller.gain[0]"]) == [2000.0] * 3 + [5000.0] * 3
    assert list(s.params["plant.link_mass[2]"]) == [8.0, 10.0, 12.0] * 2
    assert s.seed is None and s.summary()["worst"]["seed"] is None


@pytest.mark.parametrize(
    "space, message",
    [
        ({"plant.link_mass[0]": study.Uniform(2.0, 1.0)}, "lo = 2.0 > hi = 1.0"),
        ({"plant.link_mass[5]": study.Uniform(1.0, 2.0)}, "plant.link_mass[5] does not exist"),
        ({"controller.nope": study.Uniform(1.0, 2.0)}, "controller.nope does not exist"),
        ({"plant.link_mass[0]": study.Normal(10.0, 1.0)}, "must stay > 0"),
        ({"uncertainty.link3_change.to.mass": study.Uniform(-1.0, 5.0)}, "must stay > 0"),
        ({"uncertainty.friction.viscous[0]": study.Scale(study.Uniform(-0.5, 1.0))}, "must stay >= 0"),
        ({"plant.link_mass[0]": study.LogUniform(0.0, 1.0)}, "0 < lo <= hi"),
        ({"plant.link_mass[0]": study.Choice([])}, "values is empty"),
        ({"plant.link_mass[0]": study.Uniform(1.0, math.nan)}, "finite"),
        ({"reference": study.Uniform(1.0, 2.0)}, "not a number"),
        ({"plant..x": study.Uniform(1.0, 2.0)}, "cannot read"),
    ],
)
def test_bad_spaces_are_errors_before_any_run(space, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        study.monte_carlo(short(duration=20.0), 3, uncertainty=space)  # seconds, if it ran


def test_bad_arguments():
    with pytest.raises(ValueError, match="n = 0"):
        study.monte_carlo(short(), 0)
    with pytest.raises(ValueError, match="seed"):
        study.monte_carlo(short(), 2, seed=-1)
    with pytest.raises(ValueError, match="backend = 'dask'"):
        study.monte_carlo(short(), 2, backend="dask")
    with pytest.raises(ValueError, match="chunk = 0"):
        study.monte_carlo(short(), 2, chunk=0)
    with pytest.raises(ValueError, match="threads = 0"):
        study.monte_carlo(short(), 2, threads=0)
    with pytest.raises(TypeError, match="distribution"):
        study.monte_carlo(short(), 2, uncertainty={"plant.link_mass[0]": (0.8, 1.2)})
    with pytest.raises(ValueError, match="grid is empty"):
        study.sweep(short(), {})


def test_read_only_numpy_inputs_are_accepted_and_left_alone():
    base = short()
    masses = np.array([10.0, 10.0, 10.0])
    masses.flags.writeable = False
    base["arm"]["link_mass"] = masses
    s = study.monte_carlo(base, 3, uncertainty={"plant.link_mass[0]": study.Scale(study.Uniform(0.9, 1.1))}, seed=2)
    assert list(masses) == [10.0] * 3 and s.metrics["iae"].shape == (3, 3)
    assert s.scenarios[0]["arm"]["link_mass"] == [10.0] * 3


def tiny_tune(**kw):
    base = short(law="rasmc", duration=0.1)
    space = {"controller.slope[0]": (1.0, 10.0), "controller.gain[0]": (1000.0, 20000.0)}
    args = dict(train=3, validate=4, budget=13, popsize=6, seed=4,
                uncertainty={"plant.link_mass[0]": study.Scale(study.Uniform(0.9, 1.1))})
    args.update(kw)
    return study.tune(base, space, **args)


def test_tune_is_deterministic_never_worse_than_the_base_and_keeps_the_constraints():
    pytest.importorskip("cma")
    r = tiny_tune()
    again = tiny_tune(threads=1)
    assert r.best == again.best and r.history == again.history
    assert r.evaluations == 13 and r.history[0][0] == 1 and r.feasible
    assert 1.0 <= r.best["controller.slope[0]"] <= 10.0 and 1000.0 <= r.best["controller.gain[0]"] <= 20000.0
    (t,) = r.train
    tb, tr = t["reference"], t["best"]
    assert tr["objective"] <= tb["objective"]
    assert tr["rms_u"] <= tb["rms_u"] and tr["chattering"] <= tb["chattering"]
    assert r.scenarios[0]["controller"]["slope"][0] == r.best["controller.slope[0]"]
    # Held-out plants: 4 runs of the tuned and of the reference (here the base) law, same plants.
    (v,), (vb,) = r.validation, r.reference_validation
    assert v.metrics["iae"].shape == (4, 3) == vb.metrics["iae"].shape
    assert v.scenarios[2]["plant"] == vb.scenarios[2]["plant"]
    assert v.scenarios[2]["controller"]["gain"][0] == r.best["controller.gain[0]"]


def test_tune_searches_a_log_scale_field_in_decades():
    """`(lo, hi, "log")`: CMA-ES's coordinate x maps to lo·(hi/lo)^x, so a generation spreads over
    decades of an estimator rate; every candidate stays in [lo, hi] and the start is the base's."""
    pytest.importorskip("cma")
    base = short(law="rasmc", duration=0.1)
    base["controller"]["estimator_rate"] = "g"
    base["controller"]["g"] = [1e-3, 1e-3, 1e-3]
    space = {"controller.g[2]": (1e-4, 1e8, "log")}
    r = study.tune(base, space, train=2, validate=2, budget=13, popsize=6, seed=5,
                   uncertainty={"plant.link_mass[0]": study.Scale(study.Uniform(0.9, 1.1))})
    g = r.best["controller.g[2]"]
    assert 1e-4 <= g <= 1e8 and r.scenarios[0]["controller"]["g"][2] == g
    # The mapping itself: ends exact, the middle the geometric mean.
    assert study._from_unit(0.0, 1e-4, 1e8, True) == 1e-4 and study._from_unit(1.0, 1e-4, 1e8, True) == 1e8
    assert study._from_unit(0.5, 1e-4, 1e8, True) == pytest.approx(1e2, rel=1e-12)
    assert study._to_unit(1e2, 1e-4, 1e8, True) == pytest.approx(0.5, rel=1e-12)
    assert study._from_unit(0.25, 2.0, 6.0, False) == 3.0
    # The start is the first candidate and the result is never worse on the training plants.
    assert r.history[0][0] == 1 and r.train[0]["best"]["objective"] <= r.train[0]["reference"]["objective"]


def test_tune_over_two_experiments_against_other_reference_laws():
    pytest.importorskip("cma")
    bases = [short("tracking", "rafsmc-k-lambda", 0.1), short("pick-and-place", "rafsmc-k-lambda", 0.1)]
    refs = [short("tracking", "rafsmc-k", 0.1), short("pick-and-place", "rasmc", 0.1)]
    r = study.tune(bases, {"controller.slope_range[1]": (5.0, 30.0)}, reference=refs, train=2, validate=2,
                   budget=7, popsize=6, seed=1,
                   uncertainty={"uncertainty.onset.time": study.Uniform(0.01, 0.05)})
    assert len(r.scenarios) == len(r.train) == len(r.validation) == 2
    assert r.scenarios[1]["reference"] == bases[1]["reference"]
    assert r.reference_validation[0].scenarios[0]["controller"]["kind"] == "rafsmc-k"
    # No candidate keeps the pick-and-place reference's RMS torque here: the result is the start,
    # flagged infeasible, with the start's figures.
    assert not r.feasible and r.best == {"controller.slope_range[1]": 5.0}
    pick = r.train[1]
    assert pick["best"]["rms_u"] > pick["reference"]["rms_u"]
    assert r.history == [(1, math.inf), (7, math.inf)]
    with pytest.raises(ValueError, match="one reference per base"):
        study.tune(bases, {"controller.slope_range[1]": (5.0, 30.0)}, reference=refs[:1])


def test_tune_margin_tightens_the_constraints():
    pytest.importorskip("cma")
    loose = tiny_tune()
    # Half the reference's RMS torque is out of reach for any gain: nothing is feasible, the start
    # is returned and flagged.
    strict = tiny_tune(margin={"rms_u": 0.5})
    assert loose.feasible and not strict.feasible
    assert strict.history[-1][1] == math.inf
    assert strict.train[0]["best"]["rms_u"] > 0.5 * strict.train[0]["reference"]["rms_u"]
    for bad, needle in [(1.0, r"margin\['rms_u'\]"), ({"torque": 0.1}, "unknown key"), (-0.1, "in \\[0, 1\\)")]:
        with pytest.raises(ValueError, match=needle):
            tiny_tune(margin=bad)


def test_tune_steers_an_infeasible_start_back_to_the_constraints():
    pytest.importorskip("cma")
    # The start (high K and Λ) tracks 3× better than the reference but uses ~0.02 % more RMS
    # torque: a constraint whose fractions are 100× smaller than the objective's. Ranked by
    # violations in units of each constraint's own spread, CMA-ES walks back to feasible ranges
    # (a penalty in raw fractions, as before, never left the start's region in this budget).
    ref = short("pick-and-place", "rafsmc-k-lambda", 0.3)
    base = short("pick-and-place", "rafsmc-k-lambda", 0.3)
    base["controller"]["gain_range"] = [50000.0, 75000.0]
    base["controller"]["slope_range"] = [2.5, 20.0]
    space = {"controller.gain_range[0]": (10000.0, 60000.0), "controller.slope_range[1]": (5.0, 30.0)}
    r = study.tune(base, space, reference=[ref], train=2, validate=2, budget=25, popsize=6, seed=3,
                   uncertainty={"uncertainty.onset.time": study.Uniform(0.05, 0.1)})
    (t,) = r.train
    assert r.feasible and r.history[0] == (1, math.inf) and math.isfinite(r.history[-1][1])
    assert t["best"]["rms_u"] <= t["reference"]["rms_u"] and t["best"]["chattering"] <= t["reference"]["chattering"]
    assert r.best["controller.gain_range[0]"] < 50000.0 and r.best["controller.slope_range[1]"] < 20.0


def test_tune_rejects_bad_spaces():
    pytest.importorskip("cma")
    base = short(law="rasmc")
    unc = {"plant.link_mass[0]": study.Scale(study.Uniform(0.9, 1.1))}
    with pytest.raises(ValueError, match="lo < hi"):
        study.tune(base, {"controller.gain[0]": (5.0, 1.0)}, uncertainty=unc)
    with pytest.raises(ValueError, match="does not exist"):
        study.tune(base, {"controller.nope": (1.0, 2.0)}, uncertainty=unc)
    with pytest.raises(ValueError, match="both tuned and drawn"):
        study.tune(base, {"plant.link_mass[0]": (5.0, 15.0)}, uncertainty=unc)
    with pytest.raises(ValueError, match="space is empty"):
        study.tune(base, {}, uncertainty=unc)
    with pytest.raises(ValueError, match=r"log-scale range needs lo > 0, got lo = 0.0"):
        study.tune(base, {"controller.gain[0]": (0.0, 2.0, "log")}, uncertainty=unc)
    with pytest.raises(ValueError, match=r"expected \(lo, hi\) or \(lo, hi, 'log'\)"):
        study.tune(base, {"controller.gain[0]": (1.0, 2.0, "linear")}, uncertainty=unc)
    with pytest.raises(ValueError, match="budget"):
        study.tune(base, {"controller.gain[0]": (1.0, 2.0)}, budget=1, uncertainty=unc)


def test_a_diverged_run_counts_as_the_worst_and_exceeds_any_spec():
    # Kr = 1e9 makes the sampled SMC loop blow up at once; its partial metrics are tiny.
    s = study.sweep(short(law="smc"), {"controller.gain[2]": [15000.0, 1e9]})
    assert list(s.diverged) == [False, True]
    assert s.metrics["iae"][1].sum() < s.metrics["iae"][0].sum()  # what the partial run reports
    assert math.isinf(s.total()[1])
    summ = s.summary(spec=1e9)
    assert summ["diverged"] == 1 and summ["worst"]["index"] == 1 and math.isinf(summ["worst"]["value"])
    assert summ["mean"] == s.metrics["iae"][0].sum() and summ["exceed"]["count"] == 1


def test_the_committed_robustness_study_reproduces():
    """studies/robustness/runs.csv: a few of its runs, recomputed from the command's seed."""
    import csv
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / "studies" / "robustness" / "runs.csv"
    rows = {(r["experiment"], r["law"], int(r["run"])): r for r in csv.DictReader(open(path))}
    assert len(rows) == 2 * 7 * 500
    space = study.paper_uncertainty()
    for exp, law, i in [("tracking", "rafsmc-k-lambda", 0), ("tracking", "smc", 499), ("pick-and-place", "ctc", 123)]:
        template = study._prepare(rafsmc_rs.paper_scenario(exp, law), space)
        _, scenarios = study._draw(template, space, i + 1, [2011])
        out = rafsmc_rs.rollouts([scenarios[i]])
        row = rows[exp, law, i]
        assert float(row["iae_total"]) == out["metrics"]["iae"][0].sum(), (exp, law, i)
        assert float(row["rms_u_total"]) == out["metrics"]["rms_u"][0].sum(), (exp, law, i)
        assert int(row["diverged"]) == int(out["diverged"][0])


def test_the_committed_tuned_law_is_a_controller_section_and_reproduces():
    """studies/tuned: tuned.toml's [controller] replaces either paper scenario's; a few held-out
    runs of runs.csv recomputed."""
    import csv
    import pathlib
    import tomllib

    here = pathlib.Path(__file__).resolve().parents[2] / "studies" / "tuned"
    controller = tomllib.loads((here / "tuned.toml").read_text())["controller"]
    assert controller["kind"] == "rafsmc-k-lambda"
    rows = {(r["experiment"], int(r["run"])): r for r in csv.DictReader(open(here / "runs.csv"))}
    assert len(rows) == 2 * 500
    space = study.paper_uncertainty()
    for exp, i in [("tracking", 3), ("pick-and-place", 250)]:
        s = rafsmc_rs.paper_scenario(exp, "rafsmc-k-lambda")
        s["controller"] = controller
        rafsmc_rs.Simulation(s)  # a valid scenario
        _, scenarios = study._draw(study._prepare(s, space), space, i + 1, [2011])
        out = rafsmc_rs.rollouts([scenarios[i]])
        assert float(rows[exp, i]["iae_total"]) == out["metrics"]["iae"][0].sum(), (exp, i)
        assert float(rows[exp, i]["chattering_total"]) == out["metrics"]["chattering"][0].sum(), (exp, i)


def test_the_committed_tuned_law_meets_its_target_on_the_held_out_plants():
    """studies/tuned/runs.csv against studies/robustness/runs.csv (the same 500 plants): per
    experiment, the best paper law by mean total IAE is the reference; the tuned law's mean total
    IAE is >= 2x lower, its mean RMS torque and chattering no higher, and no run diverged."""
    import csv
    import pathlib

    studies = pathlib.Path(__file__).resolve().parents[2] / "studies"
    paper = list(csv.DictReader(open(studies / "robustness" / "runs.csv")))
    tuned = list(csv.DictReader(open(studies / "tuned" / "runs.csv")))

    def means(rows):
        assert len(rows) == 500 and not any(int(r["diverged"]) for r in rows)
        return {k: float(np.mean([float(r[f"{k}_total"]) for r in rows])) for k in ("iae", "rms_u", "chattering")}

    for exp in ("tracking", "pick-and-place"):
        laws = {law: means([r for r in paper if r["experiment"] == exp and r["law"] == law]) for law in rafsmc_rs.CONTROLLERS}
        ref = min(laws.values(), key=lambda m: m["iae"])
        got = means([r for r in tuned if r["experiment"] == exp])
        assert ref["iae"] / got["iae"] >= 2.0, (exp, ref["iae"] / got["iae"])
        assert got["rms_u"] <= ref["rms_u"] and got["chattering"] <= ref["chattering"], (exp, got, ref)


def test_tune_over_the_k_supervisors_table_centres():
    """With the fuzzy systems as data, a supervisor's table is a `controller.gain_tuner.table`
    (the paper's shape by numbers) and its centres are fields the tuner can move."""
    pytest.importorskip("cma")
    base = short("tracking", "rafsmc-k", 0.1)
    lo, hi = base["controller"]["gain_range"]
    base["controller"]["gain_tuner"] = {
        "table": {"inputs": [[-0.05, 0.05], [-0.05, 0.05]], "centres": [lo + (hi - lo) * i / 6 for i in range(7)]}
    }
    unc = {"uncertainty.onset.time": study.Uniform(0.01, 0.05)}
    space = {"controller.gain_tuner.table.centres[0]": (1000.0, 10000.0), "controller.gain_tuner.table.centres[1]": (1000.0, 12000.0)}
    r = study.tune(base, space, train=2, validate=2, budget=7, popsize=6, seed=3, uncertainty=unc)
    assert r.evaluations == 7 and set(r.best) == set(space)
    c = r.scenarios[0]["controller"]["gain_tuner"]["table"]["centres"]
    assert c[0] == r.best["controller.gain_tuner.table.centres[0]"] and c[2] == lo + (hi - lo) * 2 / 6
    # The start (the paper's centres) is the first candidate; the result is never worse on training.
    t = r.train[0]
    assert t["best"]["objective"] <= t["reference"]["objective"]
    # The tuned scenario runs as it is stored.
    run = rafsmc_rs.Simulation(r.scenarios[0]).run()
    assert run.outcome == {"status": "completed"} and run.k.shape == (len(run), 3)
