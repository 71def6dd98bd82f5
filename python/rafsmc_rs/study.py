"""Studies at scale: Monte-Carlo robustness and full-factorial sweeps over scenario fields.

A study is many closed-loop runs of one base scenario whose fields are drawn from distributions
(`monte_carlo`) or taken from a grid (`sweep`); both return a `Study` with the drawn parameters,
every run's metrics (the same dict of `(n, 3)` arrays as `rollouts()["metrics"]`) and a summary.

Fields are addressed by path into the scenario dict: ``"plant.link_mass[2]"``,
``"uncertainty.disturbance.waves[0][3].omega"``. A path under ``plant`` works on a base without a
``plant`` section: the true plant starts as a copy of the nominal ``arm``. Every path and
distribution is checked before any run starts.

Run ``i`` of a study draws its values from its own generator, ``numpy.random.default_rng([seed, i])``,
in the sorted order of the paths, so a study's numbers do not depend on how its runs are split
into chunks or threads.

>>> from rafsmc_rs import paper_scenario, study
>>> base = paper_scenario("tracking", "rafsmc-k-lambda"); base["sim"]["duration"] = 0.05
>>> s = study.monte_carlo(base, 4, uncertainty={"plant.link_mass[0]": study.Scale(study.Uniform(0.8, 1.2))}, seed=1)
>>> s.metrics["iae"].shape
(4, 3)
"""
from __future__ import annotations

import copy
import csv
import dataclasses
import itertools
import math
import re
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ._rafsmc_rs import _check_nesting, rollouts

__all__ = [
    "Choice",
    "TuneResult",
    "Distribution",
    "LogUniform",
    "Normal",
    "Scale",
    "Study",
    "Uniform",
    "monte_carlo",
    "paper_uncertainty",
    "sweep",
    "tune",
]

# Fields that must stay > 0 (a distribution that can reach 0 or below is refused up front).
_POSITIVE = re.compile(
    r"(^|\.)(link_length|com_distance|link_mass|link_inertia|mass|inertia|duration|dt|omega)(\[\d+\])*$"
)
# Fields that must stay >= 0.
_NON_NEGATIVE = re.compile(r"(^|\.)(rotor_mass|rotor_inertia|viscous|coulomb|gravity|time)(\[\d+\])*$")


class Distribution:
    """A distribution of one scenario value."""

    def draw(self, rng: np.random.Generator, base: float) -> float:
        """One value; `base` is the field's value in the base scenario."""
        raise NotImplementedError

    def support(self, base: float) -> tuple[float, float]:
        """The smallest and largest value it can give."""
        raise NotImplementedError

    def check(self) -> None:
        """Raises ValueError for invalid parameters."""


def _finite(name: str, **values: float) -> None:
    for k, v in values.items():
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            raise ValueError(f"{name}: {k} = {v!r} must be a finite number")


@dataclasses.dataclass(frozen=True)
class Uniform(Distribution):
    """Uniform on `[lo, hi]`."""

    lo: float
    hi: float

    def check(self) -> None:
        _finite("Uniform", lo=self.lo, hi=self.hi)
        if self.lo > self.hi:
            raise ValueError(f"Uniform: lo = {self.lo} > hi = {self.hi}")

    def draw(self, rng, base):
        return float(rng.uniform(self.lo, self.hi))

    def support(self, base):
        return (self.lo, self.hi)


@dataclasses.dataclass(frozen=True)
class Normal(Distribution):
    """Normal with `mean` and standard deviation `std` (unbounded support)."""

    mean: float
    std: float

    def check(self) -> None:
        _finite("Normal", mean=self.mean, std=self.std)
        if self.std < 0:
            raise ValueError(f"Normal: std = {self.std} must be >= 0")

    def draw(self, rng, base):
        return float(rng.normal(self.mean, self.std))

    def support(self, base):
        return (self.mean, self.mean) if self.std == 0 else (-math.inf, math.inf)


@dataclasses.dataclass(frozen=True)
class LogUniform(Distribution):
    """`exp(U(log lo, log hi))`, `0 < lo <= hi`."""

    lo: float
    hi: float

    def check(self) -> None:
        _finite("LogUniform", lo=self.lo, hi=self.hi)
        if not 0 < self.lo <= self.hi:
            raise ValueError(f"LogUniform: needs 0 < lo <= hi, got lo = {self.lo}, hi = {self.hi}")

    def draw(self, rng, base):
        return float(math.exp(rng.uniform(math.log(self.lo), math.log(self.hi))))

    def support(self, base):
        return (self.lo, self.hi)


@dataclasses.dataclass(frozen=True)
class Choice(Distribution):
    """One of `values` (with probabilities `p`, uniform when None)."""

    values: Sequence[float]
    p: Sequence[float] | None = None

    def check(self) -> None:
        if len(self.values) == 0:
            raise ValueError("Choice: values is empty")
        for v in self.values:
            _finite("Choice", value=v)
        if self.p is not None:
            if len(self.p) != len(self.values):
                raise ValueError(f"Choice: {len(self.p)} probabilities for {len(self.values)} values")
            if any(not math.isfinite(q) or q < 0 for q in self.p) or not math.isclose(sum(self.p), 1.0):
                raise ValueError(f"Choice: p = {list(self.p)} must be >= 0 and sum to 1")

    def draw(self, rng, base):
        i = int(rng.choice(len(self.values), p=None if self.p is None else np.asarray(self.p, float)))
        return float(self.values[i])

    def support(self, base):
        vals = [v for v, q in zip(self.values, self.p or [1.0] * len(self.values)) if q > 0]
        return (min(vals), max(vals))


@dataclasses.dataclass(frozen=True)
class Scale(Distribution):
    """The base scenario's value times a factor drawn from `factor`."""

    factor: Distribution

    def check(self) -> None:
        if not isinstance(self.factor, Distribution):
            raise ValueError(f"Scale: factor must be a Distribution, got {self.factor!r}")
        self.factor.check()

    def draw(self, rng, base):
        return base * self.factor.draw(rng, 1.0)

    def support(self, base):
        lo, hi = self.factor.support(1.0)
        ends = [base * lo, base * hi]
        return (min(ends), max(ends))


def paper_uncertainty() -> dict[str, Distribution]:
    """The randomised uncertainty `U`, each value independent per run:

    true link masses 1–2 × U(0.8, 1.2); the link-3 change to mass U(10, 40) kg, inertia
    U(1, 4) kg·m², centre of mass U(0.5, 0.8) m; onset time U(0.5, 3.0) s; each joint's disturbance
    offset and amplitude × U(0.5, 1.5); each of the twelve disturbance frequencies × U(0.5, 2);
    each joint's viscous and Coulomb friction U(2, 8).
    """
    u: dict[str, Distribution] = {
        "plant.link_mass[0]": Scale(Uniform(0.8, 1.2)),
        "plant.link_mass[1]": Scale(Uniform(0.8, 1.2)),
        "uncertainty.link3_change.to.mass": Uniform(10.0, 40.0),
        "uncertainty.link3_change.to.inertia": Uniform(1.0, 4.0),
        "uncertainty.link3_change.to.com_distance": Uniform(0.5, 0.8),
        "uncertainty.onset.time": Uniform(0.5, 3.0),
    }
    for j in range(3):
        u[f"uncertainty.disturbance.offset[{j}]"] = Scale(Uniform(0.5, 1.5))
        u[f"uncertainty.disturbance.amplitude[{j}]"] = Scale(Uniform(0.5, 1.5))
        u[f"uncertainty.friction.viscous[{j}]"] = Uniform(2.0, 8.0)
        u[f"uncertainty.friction.coulomb[{j}]"] = Uniform(2.0, 8.0)
        for k in range(4):
            u[f"uncertainty.disturbance.waves[{j}][{k}].omega"] = Scale(Uniform(0.5, 2.0))
    return u


_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def _parse(path: str) -> list[str | int]:
    if not isinstance(path, str) or not path:
        raise ValueError(f"field path {path!r}: must be a non-empty string like 'plant.link_mass[2]'")
    steps: list[str | int] = []
    for part in path.split("."):
        pos, found = 0, []
        for m in _STEP.finditer(part):
            if m.start() != pos:
                break
            found.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
            pos = m.end()
        if pos != len(part) or not found or not isinstance(found[0], str):
            raise ValueError(f"field path {path!r}: cannot read {part!r}")
        steps += found
    return steps


def _thaw(x: Any) -> Any:
    """A deep copy with tuples and numpy arrays (read-only ones too) as lists, numpy scalars as
    Python numbers (so values can be set by index, and the study never writes to the caller's data)."""
    if isinstance(x, Mapping):
        return {k: _thaw(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return _thaw(x.tolist())
    if isinstance(x, (list, tuple)):
        return [_thaw(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return copy.copy(x)


def _prepare(base: Mapping[str, Any], paths: Iterable[str]) -> dict[str, Any]:
    _check_nesting(base, "scenario")  # before the recursive copy: ValueError, not RecursionError
    s = _thaw(base)
    if any(_parse(p)[0] == "plant" for p in paths) and s.get("plant") is None:
        s["plant"] = _thaw(s["arm"])  # the true plant starts as the nominal arm
    return s


def _locate(s: Any, path: str) -> tuple[Any, str | int]:
    steps = _parse(path)
    node = s
    for i, key in enumerate(steps[:-1]):
        node = _child(node, key, path, steps[: i + 1])
    _child(node, steps[-1], path, steps)  # the leaf must exist
    return node, steps[-1]


def _child(node: Any, key: str | int, path: str, upto: list) -> Any:
    where = "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in upto).lstrip(".")
    if isinstance(key, int):
        if not isinstance(node, list) or not 0 <= key < len(node):
            raise ValueError(f"field path {path!r}: {where} does not exist in the base scenario")
        return node[key]
    if not isinstance(node, dict) or key not in node:
        raise ValueError(f"field path {path!r}: {where} does not exist in the base scenario")
    return node[key]


def _check_space(base: dict[str, Any], space: Mapping[str, Distribution]) -> None:
    for path, dist in space.items():
        if not isinstance(dist, Distribution):
            raise TypeError(f"{path!r}: expected a rafsmc_rs.study distribution, got {type(dist).__name__}")
        node, key = _locate(base, path)
        value = node[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"field path {path!r}: is {value!r}, not a number")
        try:
            dist.check()
        except ValueError as e:
            raise ValueError(f"{path!r}: {e}") from None
        lo, hi = dist.support(float(value))
        if _POSITIVE.search(path) and not lo > 0:
            raise ValueError(f"{path!r}: must stay > 0, but {dist} can reach {lo}")
        if _NON_NEGATIVE.search(path) and not lo >= 0:
            raise ValueError(f"{path!r}: must stay >= 0, but {dist} can reach {lo}")


@dataclasses.dataclass
class Study:
    """The runs of a study: `params` (field path → `(n,)` array of the values used), `metrics`
    (name → `(n, 3)` array per joint, as `rollouts()["metrics"]`), `diverged` (`(n,)` bool), the
    `seed` (None for a sweep) and the `scenarios` run."""

    params: dict[str, np.ndarray]
    metrics: dict[str, np.ndarray]
    diverged: np.ndarray
    seed: int | None
    scenarios: list[dict[str, Any]]

    def __len__(self) -> int:
        return len(self.diverged)

    def total(self, metric: str = "iae") -> np.ndarray:
        """`metric` summed over the joints, `(n,)`; `inf` for a run that diverged (its metrics cover
        only the samples before it stopped, and would look good)."""
        x = self.metrics[metric].sum(axis=1).astype(float)
        x[self.diverged] = math.inf
        return x

    def summary(self, spec: float | None = None, metric: str = "iae") -> dict[str, Any]:
        """Mean, median, p95 and p99 of the total `metric` over the runs that finished, the number
        that diverged, the worst run (its value — `inf` if one diverged —, index and seed); with
        `spec`, the fraction of runs whose total exceeds it (a diverged run does) and its 95 %
        Wilson interval."""
        x = self.total(metric)
        n = len(x)
        done = x[np.isfinite(x)]
        worst = int(np.argmax(x))
        stat = (lambda f: float(f(done))) if len(done) else (lambda f: math.nan)
        out: dict[str, Any] = {
            "metric": metric,
            "n": n,
            "diverged": int(self.diverged.sum()),
            "mean": stat(np.mean),
            "median": stat(np.median),
            "p95": stat(lambda d: np.quantile(d, 0.95)),
            "p99": stat(lambda d: np.quantile(d, 0.99)),
            "worst": {"value": float(x[worst]), "index": worst, "seed": None if self.seed is None else [self.seed, worst]},
        }
        if spec is not None:
            k = int(np.sum(x > spec))
            p = k / n
            z = 1.959963984540054
            centre = (p + z * z / (2 * n)) / (1 + z * z / n)
            half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
            out["exceed"] = {"spec": spec, "count": k, "p": p, "ci95": [max(0.0, centre - half), min(1.0, centre + half)]}
        return out

    def to_csv(self, path) -> None:
        """One row per run: the drawn parameters, then every metric per joint."""
        names = sorted(self.params)
        cols = [f"{m}[{j}]" for m in sorted(self.metrics) for j in range(3)]
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["run", *names, "diverged", *cols])
            for i in range(len(self)):
                row = [i, *(repr(float(self.params[p][i])) for p in names), int(self.diverged[i])]
                row += [repr(float(self.metrics[m][i, j])) for m in sorted(self.metrics) for j in range(3)]
                w.writerow(row)

    def plot(self, metric: str = "iae", ax=None):
        """A histogram of the total `metric` (needs matplotlib); returns the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6, 3.5))
        x = self.total(metric)
        ax.hist(x[np.isfinite(x)], bins=max(10, int(np.sqrt(len(x)))))
        ax.set_xlabel(f"total {metric} (sum over joints)")
        ax.set_ylabel("runs")
        ax.set_title(f"{len(x)} runs")
        return ax


def _run(scenarios: list[dict[str, Any]], backend: str, threads: int | None, address: str | None, chunk: int | None):
    """Every scenario's metrics and divergence flag, in order."""
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise ValueError(f"chunk = {chunk!r}: must be an integer >= 1 or None")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads = {threads!r}: must be an integer >= 1 or None")
    if backend == "threads":
        size = len(scenarios) if chunk is None else chunk
        parts = [_run_chunk(scenarios[i : i + size], threads) for i in range(0, len(scenarios), size)]
    elif backend == "ray":
        parts = _run_ray(scenarios, threads, address, chunk)
    else:
        raise ValueError(f"backend = {backend!r}: must be 'threads' or 'ray'")
    metrics = {k: np.concatenate([m[k] for m, _ in parts]) for k in parts[0][0]}
    return metrics, np.concatenate([d for _, d in parts])


def _run_chunk(scenarios: list[dict[str, Any]], threads: int | None):
    out = rollouts(scenarios, threads=threads)
    return {k: np.asarray(v) for k, v in out["metrics"].items()}, np.asarray(out["diverged"], dtype=bool)


_RAY_TASK = None


def _run_ray(scenarios, threads, address, chunk):
    """Chunks as Ray tasks, each running `rollouts` with `threads` threads (default 1) and asking
    Ray for that many CPUs, so tasks never oversubscribe a node. `address=None` starts a local Ray
    (all cores) unless one is already running; otherwise joins that cluster."""
    global _RAY_TASK
    try:
        import ray
    except ImportError as e:
        raise ImportError("backend='ray' needs Ray: pip install 'ray>=2.9' (or rafsmc_rs[ray])") from e
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    if _RAY_TASK is None:

        @ray.remote
        def run_chunk(chunk_scenarios, chunk_threads):
            return _run_chunk(chunk_scenarios, chunk_threads)

        _RAY_TASK = run_chunk
    per_task = threads or 1
    if chunk is None:
        # A few tasks per CPU: enough to balance, few enough that Ray's ~ms per task is negligible.
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        chunk = max(1, math.ceil(len(scenarios) / (2 * cpus)))
    refs = [
        _RAY_TASK.options(num_cpus=per_task).remote(scenarios[i : i + chunk], per_task)
        for i in range(0, len(scenarios), chunk)
    ]
    return ray.get(refs)


def monte_carlo(
    base: Mapping[str, Any],
    n: int,
    *,
    uncertainty: Mapping[str, Distribution] | None = None,
    seed: int = 0,
    backend: str = "threads",
    threads: int | None = None,
    address: str | None = None,
    chunk: int | None = None,
) -> Study:
    """`n` runs of `base` with the fields of `uncertainty` (default `paper_uncertainty()`) drawn
    independently per run, on `backend` `"threads"` (rayon in this process; `threads` None: all
    cores) or `"ray"` (`address` None: a local Ray, else that cluster; `threads` per task, default
    1). `chunk`: runs per `rollouts` call / Ray task (None: one call; for Ray a few tasks per CPU).
    The results do not depend on the backend, `threads` or `chunk`."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n = {n!r}: must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed = {seed!r}: must be an integer >= 0")
    space = dict(paper_uncertainty() if uncertainty is None else uncertainty)
    template = _prepare(base, space)
    _check_space(template, space)
    params, scenarios = _draw(template, space, n, [seed])
    metrics, diverged = _run(scenarios, backend, threads, address, chunk)
    return Study(params=params, metrics=metrics, diverged=diverged, seed=seed, scenarios=scenarios)


def _draw(template: dict[str, Any], space: Mapping[str, Distribution], n: int, key: list[int]):
    """`n` scenarios from `template` with `space` drawn; run `i` from `default_rng([*key, i])`."""
    paths = sorted(space)
    params = {p: np.empty(n) for p in paths}
    scenarios = []
    for i in range(n):
        rng = np.random.default_rng([*key, i])
        s = _thaw(template)
        for p in paths:
            node, k = _locate(s, p)
            v = space[p].draw(rng, float(node[k]))
            node[k] = v
            params[p][i] = v
        scenarios.append(s)
    return params, scenarios


def sweep(
    base: Mapping[str, Any],
    grid: Mapping[str, Sequence[float]],
    *,
    backend: str = "threads",
    threads: int | None = None,
    address: str | None = None,
    chunk: int | None = None,
) -> Study:
    """Every combination of the `grid`'s values (field path → values; the first path varies
    slowest); `backend`, `threads`, `address`, `chunk` as for `monte_carlo`."""
    if not grid:
        raise ValueError("grid is empty")
    paths = list(grid)
    template = _prepare(base, paths)
    for p in paths:
        values = list(grid[p])
        if not values:
            raise ValueError(f"{p!r}: no values")
        node, key = _locate(template, p)
        for v in values:
            _finite(p, value=v)
        _check_space(template, {p: Choice(values)})
    combos = list(itertools.product(*(list(grid[p]) for p in paths)))
    params = {p: np.array([c[i] for c in combos], dtype=float) for i, p in enumerate(paths)}
    scenarios = []
    for c in combos:
        s = _thaw(template)
        for p, v in zip(paths, c):
            node, key = _locate(s, p)
            node[key] = float(v)
        scenarios.append(s)
    metrics, diverged = _run(scenarios, backend, threads, address, chunk)
    return Study(params=params, metrics=metrics, diverged=diverged, seed=None, scenarios=scenarios)


@dataclasses.dataclass
class TuneResult:
    """What `tune` found: `best` (field path → value), `scenarios` (each base with `best` applied),
    `train` (per base: the reference law's and the best candidate's mean totals of the objective,
    `rms_u` and `chattering` over the training plants), the held-out studies `validation` (the tuned
    law on each base) and `reference_validation` (each reference law, same plants), whether a
    candidate met the constraints (`feasible`; if none did, `best` is the bases' own values), the
    number of `evaluations` and the `history` of (evaluations, best objective)."""

    best: dict[str, float]
    scenarios: list[dict[str, Any]]
    train: list[dict[str, dict[str, float]]]
    validation: list[Study]
    reference_validation: list[Study]
    feasible: bool
    evaluations: int
    history: list[tuple[int, float]]


def _set(s: dict[str, Any], values: Mapping[str, float]) -> dict[str, Any]:
    s = _thaw(s)
    for p, v in values.items():
        node, k = _locate(s, p)
        node[k] = float(v)
    return s


def _space_entry(path: str, entry: Any) -> tuple[float, float, bool]:
    """A tuned field's `(lo, hi)` (searched on a linear scale) or `(lo, hi, "log")` (on a log
    scale, for a rate that spans decades; needs `0 < lo`)."""
    try:
        parts = list(entry)
        log = len(parts) == 3 and parts[2] == "log"
        if len(parts) != 2 and not log:
            raise ValueError
        lo, hi = float(parts[0]), float(parts[1])
    except (TypeError, ValueError):
        raise ValueError(f"{path!r}: expected (lo, hi) or (lo, hi, 'log'), got {entry!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"{path!r}: bounds ({lo}, {hi}) must be finite with lo < hi")
    if log and not lo > 0.0:
        raise ValueError(f"{path!r}: a log-scale range needs lo > 0, got lo = {lo}")
    return lo, hi, log


def _from_unit(x: float, lo: float, hi: float, log: bool) -> float:
    """CMA-ES's coordinate in [0, 1] (clipped) → the field's value (on a log scale, 1 maps to
    `hi` exactly)."""
    x = float(np.clip(x, 0.0, 1.0))
    if not log:
        return lo + x * (hi - lo)
    return hi if x == 1.0 else lo * math.exp(x * math.log(hi / lo))


def _to_unit(v: float, lo: float, hi: float, log: bool) -> float:
    return math.log(v / lo) / math.log(hi / lo) if log else (v - lo) / (hi - lo)


def tune(
    base: Mapping[str, Any] | Sequence[Mapping[str, Any]],
    space: Mapping[str, tuple[float, float] | tuple[float, float, str]],
    *,
    reference: Sequence[Mapping[str, Any]] | None = None,
    objective: str = "iae",
    train: int = 16,
    validate: int = 64,
    budget: int = 200,
    seed: int = 0,
    uncertainty: Mapping[str, Distribution] | None = None,
    sigma: float = 0.3,
    popsize: int | None = None,
    backend: str = "threads",
    threads: int | None = None,
    address: str | None = None,
    margin: float | Mapping[str, float] = 0.0,
) -> TuneResult:
    """CMA-ES (the `cma` package) over `space` (field path → `(lo, hi)`, e.g. gains and ranges of
    `controller`, or `(lo, hi, "log")` to search a field that spans decades — an estimator rate —
    on a log scale) applied to every scenario of `base` (one, or several, e.g. both experiments).

    Each base has a reference law (`reference[i]`, default the base itself). A candidate is scored
    on `train` plants drawn from `uncertainty` (default `paper_uncertainty()`): its objective is
    the sum over the bases of its mean total `objective` divided by the reference's on the same
    plants; it is feasible when on every base its mean total `rms_u` and `chattering` are no higher
    than the reference's — with `margin` (a fraction, one for both or `{"rms_u": …, "chattering": …}`),
    no higher than `(1 − margin)` times it, so that a candidate chosen on the training plants keeps
    the constraint on others. The bases' own values are the first candidate; `budget` evaluations in
    all. CMA-ES ranks a generation by the objective among feasible candidates, and puts every
    infeasible one after them, ordered by its violations, each counted in units of the median
    deviation of its constraint over the candidates so far (RMS torque moves by ~1e-4 of itself
    where chattering moves by ~1e-2, so raw fractions would let one constraint hide the other).
    The best feasible candidate and the references are re-run on `validate` held-out plants
    (another stream of the same `seed`). A candidate the scenario rejects (e.g. a range with
    `hi <= lo`) or that diverges is infeasible. Deterministic for a seed, whatever the backend or
    threads."""
    try:
        import cma
    except ImportError as e:
        raise ImportError("tune needs the cma package: pip install 'cma>=3.3'") from e
    for name, v, lo in [("train", train, 1), ("validate", validate, 1), ("budget", budget, 2), ("seed", seed, 0)]:
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ValueError(f"{name} = {v!r}: must be an integer >= {lo}")
    if not space:
        raise ValueError("space is empty")
    margins = dict(margin) if isinstance(margin, Mapping) else {"rms_u": margin, "chattering": margin}
    for k, v in margins.items():
        if k not in ("rms_u", "chattering"):
            raise ValueError(f"margin: unknown key {k!r} (expected 'rms_u' or 'chattering')")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0.0 <= v < 1.0):
            raise ValueError(f"margin[{k!r}] = {v!r}: must be a number in [0, 1)")
    keep_u, keep_c = 1.0 - float(margins.get("rms_u", 0.0)), 1.0 - float(margins.get("chattering", 0.0))
    bases = [base] if isinstance(base, Mapping) else list(base)
    refs = bases if reference is None else list(reference)
    if not bases or len(refs) != len(bases):
        raise ValueError(f"{len(bases)} base scenario(s) and {len(refs)} reference(s): give one reference per base")
    unc = dict(paper_uncertainty() if uncertainty is None else uncertainty)
    paths = list(space)
    templates = [_prepare(b, list(unc) + paths) for b in bases]
    ref_templates = [_prepare(r, list(unc)) for r in refs]
    for t in templates + ref_templates:
        _check_space(t, unc)
    bounds, logs = [], []
    for p in paths:
        if p in unc:
            raise ValueError(f"{p!r}: is both tuned and drawn from the uncertainty")
        lo, hi, log = _space_entry(p, space[p])
        for t in templates:
            node, k = _locate(t, p)
            if isinstance(node[k], bool) or not isinstance(node[k], (int, float)):
                raise ValueError(f"field path {p!r}: is {node[k]!r}, not a number")
            _check_space(t, {p: LogUniform(lo, hi) if log else Uniform(lo, hi)})
        bounds.append((lo, hi))
        logs.append(log)
    train_sets = [_draw(t, unc, train, [seed, 1])[1] for t in templates]
    ref_train = [_draw(t, unc, train, [seed, 1])[1] for t in ref_templates]
    valid_sets = [_draw(t, unc, validate, [seed, 2])[1] for t in templates]
    ref_valid = [_draw(t, unc, validate, [seed, 2])[1] for t in ref_templates]

    def values(x):
        return {p: _from_unit(float(xi), lo, hi, log) for p, xi, (lo, hi), log in zip(paths, x, bounds, logs)}

    def totals(runs_per_item):
        """Mean totals (objective, rms_u, chattering) per item of runs, all runs in one batch;
        None for an item that diverged."""
        batch = [r for runs in runs_per_item for r in runs]
        metrics, diverged = _run(batch, backend, threads, address, None)
        out, j = [], 0
        for runs in runs_per_item:
            sl = slice(j, j + len(runs))
            j += len(runs)
            if diverged[sl].any():
                out.append(None)
            else:
                out.append(tuple(float(metrics[m][sl].sum(axis=1).mean()) for m in (objective, "rms_u", "chattering")))
        return out

    ref_figs = totals(ref_train)
    if any(f is None for f in ref_figs):
        raise ValueError("a reference law diverges on the training plants")

    def score(candidates):
        """(objective, feasible, figures per base, constraint deviations) per candidate; a
        deviation is `value / (keep × reference) − 1` per base for `rms_u` then `chattering`
        (feasible: all <= 0)."""
        items, index = [], []
        for c in candidates:
            runs = [[_set(t, c) for t in ts] for ts in train_sets]
            try:
                for r in runs:
                    _check_scenario(r[0])
            except ValueError:
                index.append(None)
                continue
            index.append(len(items))
            items += runs
        figs = totals(items) if items else []
        out = []
        for at in index:
            per = None if at is None else figs[at : at + len(bases)]
            if per is None or any(f is None for f in per):
                out.append((math.inf, False, per, None))
                continue
            obj = sum(f[0] / r[0] for f, r in zip(per, ref_figs))
            dev = [d for f, r in zip(per, ref_figs) for d in (f[1] / (keep_u * r[1]) - 1.0, f[2] / (keep_c * r[2]) - 1.0)]
            out.append((obj, all(d <= 0.0 for d in dev), per, dev))
        return out

    seen: list[list[float]] = []  # every finite candidate's deviations, for their scales

    def ranks(scored):
        """What CMA-ES minimises for a generation (the ranking of the docstring above): the
        objective if feasible, else more than any objective of the generation plus the scaled
        violations."""
        seen.extend(dev for _, _, _, dev in scored if dev is not None)
        scale = [max(float(np.median([abs(d[i]) for d in seen])), 1e-12) for i in range(len(seen[0]))] if seen else []
        top = max([o for o, _, _, dev in scored if dev is not None] or [0.0]) + 1.0
        return [
            1e300 if dev is None else o if ok else top + sum(max(0.0, d) / s for d, s in zip(dev, scale))
            for o, ok, _, dev in scored
        ]

    start = {}
    for p, (lo, hi) in zip(paths, bounds):
        node, k = _locate(templates[0], p)
        start[p] = min(hi, max(lo, float(node[k])))
    (obj0, feas0, per0, dev0), = score([start])
    if dev0 is not None:
        seen.append(dev0)
    best, best_obj, best_per, feasible = dict(start), (obj0 if feas0 else math.inf), per0, feas0
    evals, history = 1, [(1, best_obj)]
    x0 = [_to_unit(start[p], lo, hi, log) for p, (lo, hi), log in zip(paths, bounds, logs)]
    if len(x0) == 1:
        x0.append(0.5)  # CMA-ES needs two dimensions; the second one is ignored
    opts = {"bounds": [0.0, 1.0], "seed": seed + 1, "verbose": -9, "maxfevals": budget - 1}
    if popsize is not None:
        opts["popsize"] = popsize
    es = cma.CMAEvolutionStrategy(x0, sigma, opts)
    while not es.stop() and evals < budget:
        xs = es.ask()[: budget - evals]
        cands = [values(x) for x in xs]
        scored = score(cands)
        for c, (o, ok, per, _) in zip(cands, scored):
            if ok and o < best_obj:
                best, best_obj, best_per, feasible = c, o, per, True
        evals += len(cands)
        history.append((evals, best_obj))
        if len(xs) != es.popsize:
            break
        es.tell(xs, ranks(scored))
    tuned_valid = [[_set(t, best) for t in vs] for vs in valid_sets]
    studies = []
    for runs in tuned_valid + ref_valid:
        m, d = _run(runs, backend, threads, address, None)
        studies.append(Study(params={}, metrics=m, diverged=d, seed=seed, scenarios=runs))
    names = ("objective", "rms_u", "chattering")
    return TuneResult(
        best=best,
        scenarios=[_set(t, best) for t in templates],
        train=[
            {"reference": dict(zip(names, r)), "best": dict(zip(names, f)) if f else None}
            for r, f in zip(ref_figs, best_per or [None] * len(bases))
        ],
        validation=studies[: len(bases)],
        reference_validation=studies[len(bases) :],
        feasible=feasible,
        evaluations=evals,
        history=history,
    )


def _check_scenario(scenario: dict[str, Any]) -> None:
    """Raises ValueError when the scenario is invalid (building a Simulation checks every field)."""
    from ._rafsmc_rs import Simulation

    Simulation(scenario)
