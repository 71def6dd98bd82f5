#!/usr/bin/env python3
"""Robustness of the paper's six laws and `ctc` over the randomised plant family U
(`rafsmc_rs.study.paper_uncertainty()`), both experiments; writes REPORT.md, runs.csv and the
figures beside this file.

    ./scripts/python-env && .venv/bin/python studies/robustness/run.py [--n 500] [--seed 2011]

Every law meets the same plants (the same seed: run i of every law draws the same U sample).
"""
import argparse
import csv
import math
import pathlib
import platform
import sys
import time

import numpy as np

import rafsmc_rs
from rafsmc_rs import study

HERE = pathlib.Path(__file__).resolve().parent
LAWS = list(rafsmc_rs.CONTROLLERS) + ["ctc"]
EXPERIMENTS = ["tracking", "pick-and-place"]


def nominal_iae(exp, law):
    """Total IAE of the law's own paper run (the paper's disturbance and link-3 change)."""
    return float(rafsmc_rs.rollouts([rafsmc_rs.paper_scenario(exp, law)])["metrics"]["iae"][0].sum())


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--seed", type=int, default=2011)
    ap.add_argument("--out", type=pathlib.Path, default=HERE)
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results = {}
    for exp in EXPERIMENTS:
        for law in LAWS:
            base = rafsmc_rs.paper_scenario(exp, law)
            results[exp, law] = (study.monte_carlo(base, a.n, seed=a.seed), nominal_iae(exp, law))
            print(f"{exp} {law}: done ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    wall = time.perf_counter() - t0

    with open(a.out / "runs.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["experiment", "law", "run", "diverged", "iae_total", "itae_total", "rms_u_total", "chattering_total"])
        for (exp, law), (s, _) in results.items():
            for i in range(len(s)):
                tot = [repr(float(s.metrics[m][i].sum())) for m in ("iae", "itae", "rms_u", "chattering")]
                w.writerow([exp, law, i, int(s.diverged[i]), *tot])

    figures = []
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        for exp in EXPERIMENTS:
            fig, ax = plt.subplots(figsize=(8, 4))
            data = [results[exp, law][0].total()[~results[exp, law][0].diverged] for law in LAWS]
            ax.boxplot(data, whis=(1, 99), showfliers=True, flierprops={"markersize": 2})
            ax.set_xticks(range(1, len(LAWS) + 1), LAWS, rotation=20)
            ax.set_yscale("log")
            ax.set_ylabel("total IAE [rad·s] (sum over joints)")
            ax.set_title(f"{exp}: {a.n} plants drawn from U (whiskers 1–99 %)")
            for k, law in enumerate(LAWS, start=1):
                ax.plot(k, results[exp, law][1], "r*", markersize=8, label="paper run" if k == 1 else None)
            ax.legend(loc="upper right")
            fig.tight_layout()
            name = f"iae_{exp}.png"
            fig.savefig(a.out / name, dpi=110)
            plt.close(fig)
            figures.append(name)
    except ImportError:
        pass

    lines = [
        "# Robustness of the six laws and `ctc` over the plant family U",
        "",
        f"Command: `.venv/bin/python studies/robustness/run.py --n {a.n} --seed {a.seed}` "
        f"(rafsmc_rs {rafsmc_rs.__version__}, numpy {np.__version__}, Python {platform.python_version()}; "
        f"{wall / 60:.1f} min on this 2-core machine). Per-run totals: `runs.csv`.",
        "",
        "U is `rafsmc_rs.study.paper_uncertainty()`, drawn independently per run: true link masses 1–2 × U(0.8, 1.2); "
        "link 3 after the onset U(10, 40) kg, U(1, 4) kg·m², centre of mass U(0.5, 0.8) m; onset time U(0.5, 3.0) s; "
        "each joint's disturbance offset and amplitude × U(0.5, 1.5); each of the 12 disturbance frequencies × U(0.5, 2); "
        "each joint's viscous and Coulomb friction U(2, 8). Every law meets the same "
        f"{a.n} plants (run i draws from `numpy.random.default_rng([{a.seed}, i])`); the paper's h = 2·10⁻⁵ s, "
        "the paper's gains per experiment (SPEC A5/A6).",
        "",
        "Totals are sums over the three joints. Statistics are over the runs that finished; a diverged run counts as "
        "the worst and as exceeding. \"> paper\": the fraction of plants on which the law's total IAE exceeds "
        "that of its own paper run (95 % Wilson interval).",
    ]
    for exp in EXPERIMENTS:
        lines += ["", f"## {exp}", "",
                  "| law | paper run IAE | mean | median | p95 | p99 | worst (run) | diverged | > paper | mean RMS torque [N·m] | mean chattering |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        ranked = sorted(LAWS, key=lambda law: results[exp, law][0].summary()["mean"])
        for law in LAWS:
            s, nom = results[exp, law]
            m = s.summary(spec=nom)
            ex = m["exceed"]
            fin = ~s.diverged
            rms = float(s.metrics["rms_u"][fin].sum(axis=1).mean()) if fin.any() else math.nan
            chat = float(s.metrics["chattering"][fin].sum(axis=1).mean()) if fin.any() else math.nan
            lines.append(
                f"| {law} | {nom:.4g} | {m['mean']:.4g} | {m['median']:.4g} | {m['p95']:.4g} | {m['p99']:.4g} | "
                f"{m['worst']['value']:.4g} ({m['worst']['index']}) | {m['diverged']} | "
                f"{ex['p']:.3f} [{ex['ci95'][0]:.3f}, {ex['ci95'][1]:.3f}] | {rms:.4g} | {chat:.4g} |"
            )
        lines += ["", "Ranking by mean total IAE: " + " < ".join(ranked) + "."]
        best = ranked[0]
        s = results[exp, best][0]
        w = s.summary()["worst"]["index"]
        drawn = ", ".join(f"`{p}` = {s.params[p][w]:.4g}" for p in sorted(s.params) if "waves" not in p)
        lines += ["", f"Worst plant for {best} (run {w}, seed [{a.seed}, {w}]): {drawn}."]
        if f"iae_{exp}.png" in figures:
            lines += ["", f"![total IAE per law, {exp}](iae_{exp}.png)"]
    (a.out / "REPORT.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
