#!/usr/bin/env python3
"""Independent reference outputs of the paper's fuzzy systems from pyfuzzylite (PyPI `pyfuzzylite`).

Writes tests/data/fuzzy_reference.json, read by tests/fuzzy_engine.rs. Re-create with:

    python3 -m venv /tmp/fl && /tmp/fl/bin/pip install pyfuzzylite==8.0.6 numpy
    /tmp/fl/bin/python scripts/fuzzy_reference.py

The systems are written here from SPEC A4/A6 directly (uniform 7-term partitions, Table 1, the
supervisor tables), not from the Rust code.
"""
import json
import pathlib

import fuzzylite as fl
import numpy as np

NAMES = ["T0", "T1", "T2", "T3", "T4", "T5", "T6"]
FSMC_TABLE = [  # rows: s-dot, columns: s (paper Table 1), 0 = NB … 6 = PB
    "NB NB NB NB NM NS Z",
    "NB NB NB NM NS Z  PS",
    "NB NB NM NS Z  PS PM",
    "NB NM NS Z  PS PM PB",
    "NM NS Z  PS PM PB PB",
    "NS Z  PS PM PB PB PB",
    "Z  PS PM PB PB PB PB",
]
LING = {"NB": 0, "NM": 1, "NS": 2, "Z": 3, "PS": 4, "PM": 5, "PB": 6}


def partition(lo, hi):
    c = [lo + (hi - lo) * i / 6 for i in range(7)]
    c[6] = hi
    terms = [fl.Ramp(NAMES[0], c[1], c[0])]
    terms += [fl.Triangle(NAMES[i], c[i - 1], c[i], c[i + 1]) for i in range(1, 6)]
    terms += [fl.Ramp(NAMES[6], c[5], c[6])]
    return terms, c


def engine(in_range, out_range, table, centroid):
    (ilo, ihi), (olo, ohi) = in_range, out_range
    t1, _ = partition(ilo, ihi)
    t2, _ = partition(ilo, ihi)
    tout, cout = partition(olo, ohi)
    if centroid:
        out = fl.OutputVariable("y", minimum=olo, maximum=ohi, terms=tout, defuzzifier=fl.Centroid(200),
                                aggregation=fl.Maximum(), default_value=float("nan"))
        implication = fl.Minimum()
    else:
        # Singleton consequents at the output centres, weighted average, no aggregation.
        out = fl.OutputVariable("y", minimum=olo, maximum=ohi, terms=[fl.Constant(NAMES[i], cout[i]) for i in range(7)],
                                defuzzifier=fl.WeightedAverage(), aggregation=None,
                                default_value=float("nan"))
        implication = None
    rules = []
    for j in range(7):
        for i in range(7):
            rules.append(fl.Rule.create(f"if x1 is {NAMES[i]} and x2 is {NAMES[j]} then y is {NAMES[table[j][i]]}"))
    return fl.Engine(
        input_variables=[fl.InputVariable("x1", minimum=ilo, maximum=ihi, terms=t1), fl.InputVariable("x2", minimum=ilo, maximum=ihi, terms=t2)],
        output_variables=[out],
        rule_blocks=[fl.RuleBlock(conjunction=fl.Minimum(), implication=implication,
                                  activation=fl.General(), rules=rules)],
    )


def grid(lo, hi):
    # Inside the range (on centres, between them) and beyond it on both sides.
    pts = np.linspace(lo, hi, 25).tolist() + [lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo), 0.123 * hi, -0.377 * hi]
    return pts


def run(name, in_range, out_range, table):
    xs = grid(*in_range)
    out = {"name": name, "input_range": in_range, "output_range": out_range, "table": table, "points": []}
    for centroid in (False, True):
        eng = engine(in_range, out_range, table, centroid)
        for x1 in xs:
            for x2 in xs:
                eng.input_variable("x1").value = x1
                eng.input_variable("x2").value = x2
                eng.process()
                y = float(np.squeeze(eng.output_variable("y").value))
                out["points"].append({"x1": x1, "x2": x2, "defuzzifier": "centroid" if centroid else "center-average", "y": y})
    return out


def main():
    fsmc = [[LING[w] for w in row.split()] for row in FSMC_TABLE]
    dist = [[abs(i - 3) + abs(j - 3) for i in range(7)] for j in range(7)]
    shrink = [[6 - d for d in row] for row in dist]
    systems = [
        run("fsmc", [-1.0, 1.0], [-1.0, 1.0], fsmc),
        run("gain_tuner", [-0.05, 0.05], [5000.0, 15000.0], dist),
        run("slope_tuner_shrink", [-0.05, 0.05], [0.5, 5.0], shrink),
        run("slope_tuner_grow", [-0.05, 0.05], [2.5, 7.5], dist),
    ]
    path = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "fuzzy_reference.json"
    path.write_text(json.dumps({"generator": f"pyfuzzylite {fl.__version__}", "centroid_resolution": 200,
                                "systems": systems}, indent=0))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
