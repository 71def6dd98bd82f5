#!/usr/bin/env python3
"""The trade-off behind REPORT.md's notes: candidate pick-and-place laws against the reference
(the paper's RAFSMC-K-λ), on the same plants drawn from U, with the standard error of each mean
difference, so that a change can be read against the plant-to-plant noise.

    ./scripts/python-env && .venv/bin/python studies/tuned/probe.py [--plants 40] [--seed 7] [--write]

Prints one line per candidate: the IAE ratio (reference / candidate, higher is better), and the
change of the mean total RMS torque and chattering in % of the reference's, ± one standard error
of the mean over the plants (`--write`: also into PROBE.md beside this file). About 3 s per
candidate on this 2-core machine at 40 plants.

Then, on the first `--segment-plants` of those plants, where in the run the reference's squared
torque (what RMS torque sums), chattering (total variation of u) and IAE build up, and how much
each of a few candidates moves each part, in % of the reference's whole-run total: before the
onset, the 0.5 s after it, and after that while the reference moves or holds still.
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
    # The estimator's rate as a number per joint (estimator_rate "g": Ḋest,i = g[i] si): the
    # paper's Γ = 1/G = 4e-5 against an integral fast enough to take up the payload.
    "Γ = 2.5e5 on every joint": law(estimator_rate="g", g=[2.5e5] * 3),
    "Γ = 2.5e8 on every joint": law(estimator_rate="g", g=[2.5e8] * 3),
    "Γ1 = 2.5e8 (joints 2, 3: 1/G)": law(estimator_rate="g", g=[2.5e8, 4e-5, 4e-5]),
    "Γ2 = 2.5e8 (joints 1, 3: 1/G)": law(estimator_rate="g", g=[4e-5, 2.5e8, 4e-5]),
    "Γ3 = 2.5e8 (joints 1, 2: 1/G)": law(estimator_rate="g", g=[4e-5, 4e-5, 2.5e8]),
    "Γ3 = 1e8, K: [25000, 55000]": law(estimator_rate="g", g=[4e-5, 4e-5, 1e8], gain_range=[25000.0, 55000.0]),
}


SEGMENTS = ("before the onset", "onset + 0.5 s", "after: moving", "after: holding")
SEGMENT_CANDIDATES = [
    "K: gain_range [40000, 50000]",
    "Λ: slope_range [2.5, 15]",
    "Γ = G, G = 25000",
    "K and Λ: [40000, 95000], [4, 10]",
    "Γ = 2.5e8 on every joint",
    "Γ3 = 2.5e8 (joints 1, 2: 1/G)",
]


def parts(scenario):
    """Per segment: the run's Σ u², Σ |Δu| and Σ |e| (all joints, every control step)."""
    s = dict(scenario)
    s["sim"] = dict(s["sim"], log_every=1)
    r = rafsmc_rs.rollouts([s])
    t, u, e = r["t"][0], r["u"][0], np.abs(r["e"][0]).sum(axis=1)
    onset = s["uncertainty"]["onset"]["time"]
    moving = np.abs(r["qd_ref"][0]).max(axis=1) > 0.05
    masks = [t < onset, (t >= onset) & (t < onset + 0.5), (t >= onset + 0.5) & moving, (t >= onset + 0.5) & ~moving]
    tv = np.abs(np.diff(u, axis=0)).sum(axis=1)
    u2 = (u * u).sum(axis=1)
    return np.array([[u2[m].sum(), tv[m[1:]].sum(), e[m].sum()] for m in masks]).T  # (3, 4)


def row(values, digits):
    return " ".join(f"{v:+.{digits}f}" for v in values)


def segments(scenarios):
    ref = sum(parts(s) for s in scenarios)
    total = ref.sum(axis=1, keepdims=True)
    out = [f"Where it builds up, on the first {len(scenarios)} of those plants (% of the reference's whole-run total; "
           "columns: " + " | ".join(SEGMENTS) + ")",
           f"{'reference: shares':36s}        " + "  ".join(f"{k} [{row(100 * ref[i] / total[i, 0], 1)}]"
                                                          for i, k in enumerate(("u²", "chattering", "IAE")))]
    for name in SEGMENT_CANDIDATES:
        runs = []
        for s in scenarios:
            s = dict(s)
            s["controller"] = CANDIDATES[name]
            runs.append(parts(s))
        d = 100 * (sum(runs) - ref) / total
        out.append(f"{name:36s} change: u² [{row(d[0], 4)}]  chattering [{row(d[1], 2)}]  IAE [{row(d[2], 1)}]")
    for line in out:
        print(line, flush=True)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--plants", type=int, default=40)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--segment-plants", type=int, default=6)
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args(argv)
    ref = study.monte_carlo(rafsmc_rs.paper_scenario(EXPERIMENT, "rafsmc-k-lambda"), a.plants, seed=a.seed)
    shares = 100.0 * ref.metrics["iae"].mean(axis=0) / ref.total().mean()
    lines = [f"{EXPERIMENT}, {a.plants} plants of U (seed {a.seed}), against the paper's rafsmc-k-lambda "
             f"(its IAE by joint: {row(shares, 1)} %)"]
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
        # Per joint: IAE against the reference's, and the RMS torque's change in % of the
        # reference's total (the constraint sums the joints).
        iae_j = s.metrics["iae"].mean(axis=0) / ref.metrics["iae"].mean(axis=0)
        rms_j = 100.0 * (s.metrics["rms_u"].mean(axis=0) - ref.metrics["rms_u"].mean(axis=0)) / ref.metrics["rms_u"].sum(axis=1).mean()
        lines.append(f"{'':66s}   per joint: IAE / reference [{row(iae_j, 3)}]  rms_u [{row(rms_j, 4)}] %")
        print(lines[-1], flush=True)
    lines += ["", *segments(ref.scenarios[: a.segment_plants])]
    if a.write:
        cmd = (f".venv/bin/python studies/tuned/probe.py --plants {a.plants} --seed {a.seed} "
               f"--segment-plants {a.segment_plants} --write")
        text = ["# Probes of the pick-and-place trade-off", "", f"Command: `{cmd}`", "", "```", *lines, "```", ""]
        (pathlib.Path(__file__).resolve().parent / "PROBE.md").write_text("\n".join(text))


if __name__ == "__main__":
    main()
