"""One-call matplotlib plots of a `Run` (optional: `pip install rafsmc_rs[plot]`).

>>> import rafsmc_rs, rafsmc_rs.plot
>>> run = rafsmc_rs.Simulation(rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")).run()
>>> fig = rafsmc_rs.plot.plot_run(run)            # e, u, K, Λ per joint over time
>>> fig.savefig("run.png")
"""
from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence

LABELS = {
    "q": "q [rad]",
    "qd": "q̇ [rad/s]",
    "q_ref": "q_ref [rad]",
    "qd_ref": "q̇_ref [rad/s]",
    "e": "e [rad]",
    "s": "s [rad/s]",
    "u": "u [N·m]",
    "k": "K",
    "lam": "Λ [1/s]",
    "d_est": "D_est [rad/s²]",
}
JOINT_COLORS = ("tab:blue", "tab:red", "tab:green")


def _pyplot():
    try:
        import matplotlib

        matplotlib.use(matplotlib.get_backend())
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("rafsmc_rs.plot needs matplotlib: pip install 'rafsmc_rs[plot]'") from e
    return plt


def plot_run(run: Any, fields: Sequence[str] = ("e", "u", "k", "lam"), title: Optional[str] = None, figsize=None):
    """One row per field, the three joints in colour, time on the x axis [s]. Returns the Figure."""
    unknown = [f for f in fields if f not in LABELS]
    if unknown:
        raise ValueError(f"fields {unknown} are not among {sorted(LABELS)}")
    plt = _pyplot()
    fig, axes = plt.subplots(len(fields), 1, sharex=True, squeeze=False,
                             figsize=figsize or (9, 2.3 * len(fields)), constrained_layout=True)
    for ax, field in zip(axes[:, 0], fields):
        data = getattr(run, field)
        for j in range(3):
            ax.plot(run.t, data[:, j], color=JOINT_COLORS[j], lw=1, label=f"joint {j + 1}")
        ax.set_ylabel(LABELS[field])
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlabel("t [s]")
    if title is None:
        kind = run.scenario.get("controller", {}).get("kind", "")
        title = f"{kind} — {run.outcome.get('status', '')}"
    fig.suptitle(title)
    return fig


def compare(runs: Mapping[str, Any], field: str = "e", figsize=None):
    """One panel per joint with one line per named run (e.g. the six controllers). Returns the Figure."""
    if field not in LABELS:
        raise ValueError(f"field {field!r} is not among {sorted(LABELS)}")
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=figsize or (9, 7), constrained_layout=True)
    for j, ax in enumerate(axes):
        for name, run in runs.items():
            ax.plot(run.t, getattr(run, field)[:, j], lw=1, label=name)
        ax.set_ylabel(f"{LABELS[field]}, joint {j + 1}")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize="small", ncol=2)
    axes[-1].set_xlabel("t [s]")
    return fig
