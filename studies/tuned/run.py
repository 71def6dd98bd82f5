#!/usr/bin/env python3
"""A RAFSMC controller tuned over the plant family U for both experiments at once; writes
tuned.toml (its `controller` section is the tuned law), REPORT.md and runs.csv beside this file.

    ./scripts/python-env && .venv/bin/python studies/tuned/run.py [--budget 100] [--train 96] [--seed 7]
        [--margin-rms 8e-5] [--margin-chattering 0.02]   (the defaults: REPORT.md's command)

CMA-ES (`rafsmc_rs.study.tune`) over the supervisors' ranges `gain_range` and `slope_range` and
joint 3's estimator rate `g[2]` (estimator_rate "g": Γ = g, on a log scale) of a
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
SIGMA = 0.15  # CMA-ES's initial step in the unit box: a search around the start, not across it
SPACE = {
    "controller.gain_range[0]": (5000.0, 45000.0),
    "controller.gain_range[1]": (20000.0, 60000.0),
    "controller.slope_range[0]": (0.5, 15.0),
    "controller.slope_range[1]": (5.0, 40.0),
    # Joint 3's estimator rate (Ḋest,3 = Γ3 s3, estimator_rate "g": Γ = g), searched in decades
    # from below the paper's Γ = 1/G = 4e-5 up to 2e8, short of the sampled loop's stability edge
    # (h²Γ < K·h: ~1e9 at K = 25000, h = 2e-5 s; probes saw single plants blow up from ~6e8).
    # Joints 1 and 2 keep the paper's rate: an integral there raises the pick-and-place RMS torque
    # (PROBE.md).
    "controller.g[2]": (1e-5, 2e8, "log"),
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
    "Notes: how the tuned law gets there (measured by `probe.py` on its own seed-7 plants, in PROBE.md; "
    "never on the held-out plants). About 73 % of the pick-and-place reference's IAE builds up while the "
    "arm holds still after the onset, and 61 % of it is joint 3's: with the paper's estimator rate "
    "Γ = 1/G = 4e-5 the estimate never takes up the payload, and each joint sags by what the surface "
    "gains leave over. An integral on joint 3 (Γ3 ~ 1e8, still overdamped for K ≥ 25000 since K²/4 > Γ3, "
    "and well inside the sampled loop's edge h²Γ < K·h) removes joint 3's sag and lowers the RMS torque "
    "(−0.022 % ± 0.007 of the reference's total at Γ3 = 2.5e8: joint 2 then carries less). The same "
    "integral on every joint removes all the sag (IAE ×2700) but lands on the RMS constraint's edge "
    "(−0.0001 % ± 0.008): holding joints 1 and 2 at the reference costs torque, because the sagged pose "
    "needs less gravity torque (+0.010 % and +0.016 % for each alone). Rates between ~1e3 and ~1e7 are "
    "worse than either end (Γ = 2.5e5 on every joint: +0.15 %; the estimate winds up across the moves). Plants "
    "differ: the paired differences to the reference spread by ~0.05 % (RMS torque) and ~15 % "
    "(chattering) from plant to plant, so the tuning ran on 96 plants with margins, and started from the "
    "probes' design (see run.py): started from the paper's rate, or from Γ = 100 on every joint, CMA-ES "
    "found no feasible candidate in 100–200 evaluations."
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
    ap.add_argument("--budget", type=int, default=100)
    ap.add_argument("--train", type=int, default=96)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--margin-rms", type=float, default=8e-5, help="margin on the RMS torque (a fraction)")
    ap.add_argument("--margin-chattering", type=float, default=0.02, help="margin on the chattering (a fraction)")
    a = ap.parse_args(argv)
    paper = held_out_paper_results()
    refs = {exp: min(rafsmc_rs.CONTROLLERS, key=lambda law: paper[exp, law]["iae"]) for exp in EXPERIMENTS}
    start = dict(rafsmc_rs.paper_scenario("pick-and-place", "rafsmc-k-lambda")["controller"])
    # The start: the paper's law with its rate written as Γ itself (Γ = 1/G = 1/25000) on joints
    # 1 and 2, and the design that probe.py found on its own (seed-7) plants for joint 3: an
    # integral Γ3 = 1e8 with K in [25000, 55000] ("Γ3 = 1e8, K: [25000, 55000]" in PROBE.md).
    # Why not the paper's Γ3: see NOTE (the rates between lead the search back).
    start.update(estimator_rate="g", g=[1.0 / start["g"][0], 1.0 / start["g"][1], 1e8], gain_range=[25000.0, 55000.0])
    t0 = time.perf_counter()
    r = study.tune(
        [with_controller(exp, start) for exp in EXPERIMENTS],
        SPACE,
        reference=[rafsmc_rs.paper_scenario(exp, refs[exp]) for exp in EXPERIMENTS],
        train=a.train, validate=4, budget=a.budget, seed=a.seed, sigma=SIGMA,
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
        "Tuned: the supervisors' ranges and joint 3's estimator rate (`estimator_rate = \"g\"`: Ḋest,i = Γi si with Γi = g[i]; joints 1 and 2 keep the paper's Γ = 1/G) of one `rafsmc-k-lambda` law for both experiments (`tuned.toml`), "
        + ", ".join(f"`{p}` ∈ [{b[0]:g}, {b[1]:g}]" + (" (log scale)" if len(b) == 3 else "") for p, b in SPACE.items())
        + ". Training plants: U with seed "
        f"{a.seed} (stream [{a.seed}, 1, i]); held out: the {HELD_OUT_N} plants of `studies/robustness` (seed "
        f"{HELD_OUT_SEED}), never seen by the tuning. Each experiment's reference is the best of the paper's six "
        "laws on those held-out plants (by mean total IAE); a candidate had to keep its mean RMS torque and "
        "chattering on the training plants"
        + (f" (times 1 − {a.margin_rms:g} and 1 − {a.margin_chattering:g})." if a.margin_rms or a.margin_chattering else "."),
        "",
        "Result: " + ", ".join(f"`{k}` = {controller[k]}" for k in ("gain_range", "slope_range", "estimator_rate", "g")) + ".",
        "",
        "| experiment | reference law | its mean total IAE | tuned mean total IAE | IAE ratio (target ≥ 2) | "
        "RMS torque ref → tuned [N·m] | chattering ref → tuned | diverged | target |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    missed = []
    for exp in EXPERIMENTS:
        ref, s = paper[exp, refs[exp]], tuned[exp]
        fin = ~s.diverged
        iae = float(s.total()[fin].mean())
        rms = float(s.metrics["rms_u"][fin].sum(axis=1).mean())
        chat = float(s.metrics["chattering"][fin].sum(axis=1).mean())
        ratio = ref["iae"] / iae
        met = ratio >= 2 and rms <= ref["rms_u"] and chat <= ref["chattering"] and not s.diverged.any()
        if not met:
            missed.append(exp)
        lines.append(
            f"| {exp} | {refs[exp]} | {ref['iae']:.4g} | {iae:.4g} | **{ratio:.2f}** | {ref['rms_u']:.6g} → {rms:.6g} | "
            f"{ref['chattering']:.5g} → {chat:.5g} | {int(s.diverged.sum())} | {'met' if met else 'not met'} |"
        )
    lines += ["", "Tuning history (evaluations, best training objective: sum over the experiments of IAE / reference IAE): "
              + ", ".join(f"({e}, {o:.3f})" for e, o in r.history[:: max(1, len(r.history) // 12)] + [r.history[-1]]) + "."]
    lines += ["", "Target (mean total IAE ≥ 2× lower than the reference's on the held-out plants, RMS torque and "
              "chattering no higher, nothing diverged): " + ("**met on both experiments**." if not missed else
                                                           "**not met** on " + " and ".join(missed) + ".")]
    lines += ["", NOTE]
    (HERE / "REPORT.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
