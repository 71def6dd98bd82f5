#!/usr/bin/env python3
"""A RAFSMC controller tuned over the plant family U for both experiments at once; writes
tuned.toml (its `controller` section is the tuned law), REPORT.md and runs.csv beside this file.

    ./scripts/python-env && .venv/bin/python studies/tuned/run.py [--budget 120] [--train 8] [--seed 7]
        [--margin-rms 0] [--margin-chattering 0]

CMA-ES (`rafsmc_rs.study.tune`) over the supervisors' ranges `gain_range` and `slope_range` of a
`rafsmc-k-lambda` law shared by both experiments, on `--train` training plants drawn from U (seed
`--seed`), at the paper's h = 2·10⁻⁵ s; each experiment's reference is the best of the paper's six
laws on the held-out plants of studies/robustness (rafsmc-k for tracking, rafsmc-k-lambda for
pick-and-place by mean total IAE): a candidate must keep the mean RMS torque and chattering of that
reference on the training plants (times 1 − margin). The tuned law is then scored on the 500 held-out plants of
studies/robustness (seed 2011), which the tuning never saw.
"""
import argparse
import csv
import json
import pathlib
import platform
import time

import numpy as np

import rafsmc_rs
from rafsmc_rs import study

HERE = pathlib.Path(__file__).resolve().parent
ROBUST = HERE.parent / "robustness" / "runs.csv"
EXPERIMENTS = ["tracking", "pick-and-place"]
HELD_OUT_SEED, HELD_OUT_N = 2011, 500
SPACE = {
    "controller.gain_range[0]": (5000.0, 45000.0),
    "controller.gain_range[1]": (20000.0, 60000.0),
    "controller.slope_range[0]": (0.5, 15.0),
    "controller.slope_range[1]": (5.0, 40.0),
}


def held_out_paper_results():
    """Per experiment and law: mean totals of IAE, RMS torque, chattering over the held-out plants."""
    rows = list(csv.DictReader(open(ROBUST)))
    out = {}
    for exp in EXPERIMENTS:
        for law in rafsmc_rs.CONTROLLERS:
            r = [x for x in rows if x["experiment"] == exp and x["law"] == law]
            assert len(r) == HELD_OUT_N and not any(int(x["diverged"]) for x in r), (exp, law)
            out[exp, law] = {k: float(np.mean([float(x[f"{k}_total"]) for x in r])) for k in ("iae", "rms_u", "chattering")}
    return out


NOTE = (
    "Notes: why pick-and-place stays short of 2× (measured by `probe.py`, in PROBE.md). Its reference is "
    "this very law at the paper's ranges, and three figures pull against each other there. About 73 % of "
    "the reference's IAE builds up while the arm holds still after the onset. There the joint velocities "
    "cross zero hundreds of times a second, each crossing flips the Coulomb friction, and the law answers "
    "each flip with a torque step of about K·h·ΔF: that is the chattering beyond the torque's smooth "
    "variation. Holding still before the onset carries ~30 % of the reference's chattering and almost none "
    "of its IAE. A higher K cuts the IAE and the RMS torque but raises the chattering while holding. A "
    "higher Λ (or the estimator run at Γ = G) cuts the IAE and the chattering before the onset, but raises "
    "the RMS torque: holding closer to the reference after the onset costs squared torque that better "
    "tracking in motion only partly saves. The RMS torque moves by ~1e-4 of itself, the chattering by "
    "~1e-2, and one plant differs from the next by ~7 % in chattering, so a choice made on a few training "
    "plants keeps the constraints on others only with margins (`--margin-*`), which cost part of the gain. "
    "Neither this run nor the probes (K, Λ, their ranges and tables, Γ = G, per-joint G) found a law that "
    "kept both constraints at 2× lower IAE: [32000, 85000] × [4, 12] reached 2.02× on 40 training plants "
    "with RMS torque +0.0013 % ± 0.0023 and chattering +0.03 % ± 1.2, on the boundary."
)


def with_controller(exp, controller):
    s = rafsmc_rs.paper_scenario(exp, "rafsmc-k-lambda")
    s["controller"] = controller
    return s


def toml_controller(c):
    def v(x):
        return "[" + ", ".join(repr(float(e)) for e in x) + "]" if isinstance(x, (list, tuple)) else json.dumps(x)

    return "[controller]\n" + "".join(f"{k} = {v(c[k])}\n" for k in c)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=120)
    ap.add_argument("--train", type=int, default=8)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--margin-rms", type=float, default=0.0, help="margin on the RMS torque (a fraction)")
    ap.add_argument("--margin-chattering", type=float, default=0.0, help="margin on the chattering (a fraction)")
    a = ap.parse_args(argv)
    paper = held_out_paper_results()
    refs = {exp: min(rafsmc_rs.CONTROLLERS, key=lambda law: paper[exp, law]["iae"]) for exp in EXPERIMENTS}
    start = dict(rafsmc_rs.paper_scenario("pick-and-place", "rafsmc-k-lambda")["controller"])
    t0 = time.perf_counter()
    r = study.tune(
        [with_controller(exp, start) for exp in EXPERIMENTS],
        SPACE,
        reference=[rafsmc_rs.paper_scenario(exp, refs[exp]) for exp in EXPERIMENTS],
        train=a.train, validate=4, budget=a.budget, seed=a.seed,
        margin={"rms_u": a.margin_rms, "chattering": a.margin_chattering},
    )
    t_tune = time.perf_counter() - t0
    controller = dict(r.scenarios[0]["controller"])
    (HERE / "tuned.toml").write_text(
        "# The tuned RAFSMC law (studies/tuned/run.py): replace the [controller] section of either paper\n"
        "# experiment's scenario with this one.\n" + toml_controller(controller))
    t1 = time.perf_counter()
    tuned = {exp: study.monte_carlo(with_controller(exp, controller), HELD_OUT_N, seed=HELD_OUT_SEED) for exp in EXPERIMENTS}
    t_score = time.perf_counter() - t1
    with open(HERE / "runs.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["experiment", "run", "diverged", "iae_total", "itae_total", "rms_u_total", "chattering_total"])
        for exp, s in tuned.items():
            for i in range(len(s)):
                tot = [repr(float(s.metrics[m][i].sum())) for m in ("iae", "itae", "rms_u", "chattering")]
                w.writerow([exp, i, int(s.diverged[i]), *tot])
    lines = [
        "# A RAFSMC law tuned over the plant family U",
        "",
        f"Command: `.venv/bin/python studies/tuned/run.py --budget {a.budget} --train {a.train} --seed {a.seed} "
        f"--margin-rms {a.margin_rms:g} --margin-chattering {a.margin_chattering:g}` "
        f"(rafsmc_rs {rafsmc_rs.__version__}, cma, numpy {np.__version__}, Python {platform.python_version()}). "
        f"Tuning: {r.evaluations} candidates × {a.train} training plants × both experiments at h = 2·10⁻⁵ s, "
        f"{t_tune / 60:.1f} min on this 2-core machine (target ≤ 15 min); scoring on the held-out plants "
        f"{t_score / 60:.1f} min.",
        "",
        "Tuned: the supervisors' ranges of one `rafsmc-k-lambda` law for both experiments (`tuned.toml`), "
        + ", ".join(f"`{p}` ∈ [{lo:g}, {hi:g}]" for p, (lo, hi) in SPACE.items())
        + ". Training plants: U with seed "
        f"{a.seed} (stream [{a.seed}, 1, i]); held out: the {HELD_OUT_N} plants of `studies/robustness` (seed "
        f"{HELD_OUT_SEED}), never seen by the tuning. Each experiment's reference is the best of the paper's six "
        "laws on those held-out plants (by mean total IAE); a candidate had to keep its mean RMS torque and "
        "chattering on the training plants"
        + (f" (times 1 − {a.margin_rms:g} and 1 − {a.margin_chattering:g})." if a.margin_rms or a.margin_chattering else "."),
        "",
        "Result: " + ", ".join(f"`{k}` = {controller[k]}" for k in ("gain_range", "slope_range")) + ".",
        "",
        "| experiment | reference law | its mean total IAE | tuned mean total IAE | IAE ratio (target ≥ 2) | "
        "RMS torque ref → tuned [N·m] | chattering ref → tuned | diverged | target |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    missed = False
    for exp in EXPERIMENTS:
        ref, s = paper[exp, refs[exp]], tuned[exp]
        fin = ~s.diverged
        iae = float(s.total()[fin].mean())
        rms = float(s.metrics["rms_u"][fin].sum(axis=1).mean())
        chat = float(s.metrics["chattering"][fin].sum(axis=1).mean())
        ratio = ref["iae"] / iae
        met = ratio >= 2 and rms <= ref["rms_u"] and chat <= ref["chattering"] and not s.diverged.any()
        missed |= not met
        lines.append(
            f"| {exp} | {refs[exp]} | {ref['iae']:.4g} | {iae:.4g} | **{ratio:.2f}** | {ref['rms_u']:.6g} → {rms:.6g} | "
            f"{ref['chattering']:.5g} → {chat:.5g} | {int(s.diverged.sum())} | {'met' if met else 'not met'} |"
        )
    lines += ["", "Tuning history (evaluations, best training objective: sum over the experiments of IAE / reference IAE): "
              + ", ".join(f"({e}, {o:.3f})" for e, o in r.history[:: max(1, len(r.history) // 12)] + [r.history[-1]]) + "."]
    if missed:
        lines += ["", NOTE]
    (HERE / "REPORT.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
