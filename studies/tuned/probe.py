#!/usr/bin/env python3
"""The trade-off behind REPORT.md's notes: candidate pick-and-place laws against the reference
(the paper's RAFSMC-K-λ), on the same plants drawn from U, with the standard error of each mean
difference, so that a change can be read against the plant-to-plant noise.

    ./scripts/python-env && .venv/bin/python studies/tuned/probe.py [--plants 40] [--seed 7] [--write]

Prints one line per candidate: the IAE ratio (reference / candidate, higher is better), and the
change of the mean total RMS torque and chattering in % of the reference's, ± one standard error
of the mean over the plants (`--write`: also into PROBE.md beside this file). About 3 s per
candidate on this 2-core machine at 40 plants.
"""
import argparse
import pathlib

import numpy as np

import rafsmc_rs
from rafsmc_rs import study

EXPERIMENT = "pick-and-place"


def paper():
    return dict(rafsmc_rs.paper_scenario(EXPERIMENT, "rafsmc-k-lambda")["controller"])


def law(**changes):
    c = paper()
    c.update(changes)
    return c


def tables(k_centres, lambda_centres):
    """The paper's supervisors as tables (inputs ±0.05) with other output centres: `k_centres` by
    K-rule index (0 at zero error), `lambda_centres` by the shrink rule's (6 at zero error)."""
    c = paper()
    inputs = [[-0.05, 0.05], [-0.05, 0.05]]
    c["gain_tuner"] = {"table": {"inputs": inputs, "centres": [float(v) for v in k_centres]}}
    c["slope_tuner"] = {"table": {"inputs": inputs, "centres": [float(v) for v in lambda_centres]}}
    return c


CANDIDATES = {
    "K: gain_range [40000, 50000]": law(gain_range=[40000.0, 50000.0]),
    "Λ: slope_range [2.5, 15]": law(slope_range=[2.5, 15.0]),
    "Γ = G, G = 25000": law(estimator_rate="g", g=[25000.0] * 3),
    "K and Λ: [40000, 50000], [2.5, 15]": law(gain_range=[40000.0, 50000.0], slope_range=[2.5, 15.0]),
    "K and Λ: [40000, 95000], [4, 10]": law(gain_range=[40000.0, 95000.0], slope_range=[4.0, 10.0]),
    "K and Λ: [32000, 85000], [4, 12]": law(gain_range=[32000.0, 85000.0], slope_range=[4.0, 12.0]),
    "Λ growing with the error: grow, [7.5, 15]": law(slope_rule="grow", slope_range=[7.5, 15.0]),
    "Λ table: 11.3 at zero error, 14.4 and 17.5 one and two terms out": tables(
        np.linspace(24400.0, 79576.0, 7), np.linspace(30.0, 11.3, 7)),
}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--plants", type=int, default=40)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args(argv)
    ref = study.monte_carlo(rafsmc_rs.paper_scenario(EXPERIMENT, "rafsmc-k-lambda"), a.plants, seed=a.seed)
    lines = [f"{EXPERIMENT}, {a.plants} plants of U (seed {a.seed}), against the paper's rafsmc-k-lambda"]
    print(lines[0], flush=True)
    for name, controller in CANDIDATES.items():
        base = rafsmc_rs.paper_scenario(EXPERIMENT, "rafsmc-k-lambda")
        base["controller"] = controller
        s = study.monte_carlo(base, a.plants, seed=a.seed)
        cols = []
        for key in ("rms_u", "chattering"):
            r, c = ref.metrics[key].sum(axis=1), s.metrics[key].sum(axis=1)
            d = 100.0 * (c - r) / r.mean()
            cols.append(f"{key} {d.mean():+.4f} % ± {d.std(ddof=1) / np.sqrt(a.plants):.4f}")
        ratio = ref.total().mean() / s.total().mean()
        lines.append(f"{name:66s} IAE ×{ratio:.2f}  {cols[0]}  {cols[1]}  diverged {int(s.diverged.sum())}")
        print(lines[-1], flush=True)
    if a.write:
        cmd = f".venv/bin/python studies/tuned/probe.py --plants {a.plants} --seed {a.seed} --write"
        text = ["# Probes of the pick-and-place trade-off", "", f"Command: `{cmd}`", "", "```", *lines, "```", ""]
        (pathlib.Path(__file__).resolve().parent / "PROBE.md").write_text("\n".join(text))


if __name__ == "__main__":
    main()
