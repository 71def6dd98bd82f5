"""`rafsmc study FILE.toml` (and `python -m rafsmc_rs.study_cli FILE`): a Monte-Carlo study from a
file, written as a JSON report, a CSV of every run and figures.

The study file (TOML, or JSON with the same keys)::

    n = 500                  # runs per law
    seed = 2011
    backend = "threads"      # or "ray" (address = "..." for a cluster)
    threads = 2              # optional
    experiment = "tracking"  # with `laws`: the paper's scenario of each law ...
    laws = ["smc", "rafsmc-k-lambda", "ctc"]
    # ... or one base scenario instead: [base] (a scenario, SPEC B2) or base = "my.toml"
    uncertainty = "paper"    # or a table: field path → distribution
    # [uncertainty]
    # "plant.link_mass[0]" = { scale = { uniform = [0.8, 1.2] } }
    # "uncertainty.onset.time" = { uniform = [0.5, 3.0] }
    # distributions: uniform = [lo, hi], normal = [mean, std], log_uniform = [lo, hi],
    # choice = [values] (with p = [...]), scale = { <distribution> }
    spec = 0.05              # optional: report P(total IAE > spec) per law

Outputs in `--out DIR` (default `study-out`): `report.json` (the file's settings, per law the
summary and the worst run's drawn values), `runs.csv` (law, run, drawn values, totals) and
`iae.png` (the total-IAE distribution per law; needs matplotlib). Errors in the file name the key
and exit with status 2 before any run.
"""
from __future__ import annotations

import argparse
import csv
import json
import pathlib
import sys
import tempfile
from typing import Any

import numpy as np

from . import study
from ._rafsmc_rs import CONTROLLERS, load_scenario, paper_scenario

KEYS = {"n", "seed", "backend", "threads", "address", "experiment", "laws", "base", "uncertainty", "spec", "chunk"}


def distribution(path: str, d: Any) -> study.Distribution:
    """A distribution from its file form (see the module docs)."""
    if not isinstance(d, dict) or not d:
        raise ValueError(f"uncertainty.{path!r}: expected a table like {{ uniform = [lo, hi] }}, got {d!r}")
    kinds = {"uniform", "normal", "log_uniform", "choice", "scale"}
    kind = [k for k in d if k in kinds]
    extra = set(d) - kinds - {"p"}
    if len(kind) != 1 or extra:
        raise ValueError(f"uncertainty.{path!r}: give exactly one of {sorted(kinds)} (got keys {sorted(d)})")
    k, v = kind[0], d[kind[0]]
    if k == "scale":
        return study.Scale(distribution(path, v))
    if k == "choice":
        return study.Choice(list(v), None if "p" not in d else list(d["p"]))
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ValueError(f"uncertainty.{path!r}: {k} takes two numbers, got {v!r}")
    cls = {"uniform": study.Uniform, "normal": study.Normal, "log_uniform": study.LogUniform}[k]
    return cls(*v)


def load(path: pathlib.Path) -> dict[str, Any]:
    text = path.read_text()
    if path.suffix.lower() == ".json":
        return json.loads(text)
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib
    return tomllib.loads(text)


def bases(cfg: dict[str, Any], here: pathlib.Path) -> dict[str, dict[str, Any]]:
    """Law name → base scenario."""
    if "base" in cfg and ("laws" in cfg or "experiment" in cfg):
        raise ValueError("give either `base` or `experiment` + `laws`, not both")
    if "base" in cfg:
        b = cfg["base"]
        if isinstance(b, str):
            b = load_scenario(here / b)
        elif not isinstance(b, dict):
            raise ValueError(f"base: expected a scenario table or a file name, got {b!r}")
        else:
            # Through the scenario file parser: defaults filled, every field checked.
            with tempfile.TemporaryDirectory() as d:
                path = pathlib.Path(d) / "base.json"
                path.write_text(json.dumps(b))
                b = load_scenario(path)
        return {b["controller"]["kind"]: b}
    exp = cfg.get("experiment")
    if exp not in ("tracking", "pick-and-place"):
        raise ValueError(f"experiment = {exp!r}: must be 'tracking' or 'pick-and-place' (or give `base`)")
    laws = cfg.get("laws", list(CONTROLLERS))
    if not isinstance(laws, list) or not laws:
        raise ValueError(f"laws = {laws!r}: expected a non-empty list of controller ids")
    return {law: paper_scenario(exp, law) for law in laws}


def run(cfg: dict[str, Any], out: pathlib.Path, here: pathlib.Path) -> dict[str, Any]:
    unknown = set(cfg) - KEYS
    if unknown:
        raise ValueError(f"unknown key(s) {sorted(unknown)}; expected some of {sorted(KEYS)}")
    n, seed = cfg.get("n", 100), cfg.get("seed", 0)
    unc_cfg = cfg.get("uncertainty", "paper")
    if unc_cfg == "paper":
        space = study.paper_uncertainty()
    elif isinstance(unc_cfg, dict):
        space = {p: distribution(p, d) for p, d in unc_cfg.items()}
    else:
        raise ValueError(f"uncertainty = {unc_cfg!r}: 'paper' or a table of field path → distribution")
    laws = bases(cfg, here)
    kw = {k: cfg[k] for k in ("backend", "threads", "address", "chunk") if k in cfg}
    # Check every law's space before running any.
    for b in laws.values():
        study._check_space(study._prepare(b, space), space)
    out.mkdir(parents=True, exist_ok=True)
    report: dict[str, Any] = {"settings": {k: cfg[k] for k in cfg if k != "base"}, "laws": {}}
    studies = {}
    for law, b in laws.items():
        s = study.monte_carlo(b, n, uncertainty=space, seed=seed, **kw)
        studies[law] = s
        summ = s.summary(spec=cfg.get("spec"))
        w = summ["worst"]["index"]
        summ["worst"]["drawn"] = {p: float(s.params[p][w]) for p in sorted(s.params)}
        summ["rms_u_mean"] = float(np.mean(s.metrics["rms_u"][~s.diverged].sum(axis=1))) if (~s.diverged).any() else None
        report["laws"][law] = summ
    (out / "report.json").write_text(json.dumps(report, indent=1, allow_nan=True) + "\n")
    with open(out / "runs.csv", "w", newline="") as f:
        w = csv.writer(f)
        paths = sorted(space)
        w.writerow(["law", "run", *paths, "diverged", "iae_total", "itae_total", "rms_u_total", "chattering_total"])
        for law, s in studies.items():
            for i in range(len(s)):
                tot = [repr(float(s.metrics[m][i].sum())) for m in ("iae", "itae", "rms_u", "chattering")]
                w.writerow([law, i, *(repr(float(s.params[p][i])) for p in paths), int(s.diverged[i]), *tot])
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 3.8))
        ax.boxplot([s.total()[~s.diverged] for s in studies.values()], whis=(1, 99))
        ax.set_xticks(range(1, len(studies) + 1), list(studies), rotation=20)
        ax.set_ylabel("total IAE [rad·s]")
        ax.set_title(f"{n} runs per law, seed {seed}")
        fig.tight_layout()
        fig.savefig(out / "iae.png", dpi=100)
        plt.close(fig)
    except ImportError:
        pass
    return report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="rafsmc study", description="A Monte-Carlo study from a TOML/JSON file.")
    ap.add_argument("file", type=pathlib.Path)
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("study-out"))
    a = ap.parse_args(argv)
    try:
        cfg = load(a.file)
        report = run(cfg, a.out, a.file.resolve().parent)
    except (ValueError, TypeError, OSError) as e:
        print(f"rafsmc study: {a.file}: {e}", file=sys.stderr)
        return 2
    for law, s in report["laws"].items():
        print(f"{law}: mean total IAE {s['mean']:.4g}, p95 {s['p95']:.4g}, worst {s['worst']['value']:.4g} "
              f"(run {s['worst']['index']}), diverged {s['diverged']}/{s['n']}")
    print(f"wrote {a.out / 'report.json'}, {a.out / 'runs.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
