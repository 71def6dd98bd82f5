#!/usr/bin/env python3
"""rafsmc_rs.gym against the Gymnasium and EnvPool environments a user would compare it with.

Run: .venv/bin/python python/benchmarks/bench_gym.py [--write]   (after ./scripts/python-env)
Every ratio is the median of interleaved pairs in one process (the machine is shared and noisy).
What one env-step simulates differs by library; the output says it for each, so nobody reads a
ratio as like for like. ``--write`` puts the table into benches/RESULTS.md (section "## Gymnasium").
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # numpy's BLAS threads would spin on the 2nd core

import argparse
import pathlib
import platform
import statistics
import time

import gymnasium
import numpy as np

import rafsmc_rs
import rafsmc_rs.gym as rg

ROOT = pathlib.Path(__file__).resolve().parents[2]
H = 2e-5


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def interleaved(a, b, pairs=9):
    """Median over pairs of (time of a) / (time of b), and the two medians."""
    ta, tb, r = [], [], []
    for _ in range(pairs):
        x, y = timed(a), timed(b)
        ta.append(x)
        tb.append(y)
        r.append(x / y)
    return statistics.median(r), statistics.median(ta), statistics.median(tb), min(r), max(r)


def single_env(n=20000):
    env = rg.ArmEnv("tracking", action_period=H)
    env.reset(seed=0)
    a = np.zeros(3, np.float32)
    cp = gymnasium.make("CartPole-v1").unwrapped
    cp.reset(seed=0)

    def arm():
        env.reset(seed=0)
        for _ in range(n):
            env.step(a)

    def cart():
        cp.reset(seed=0)
        for i in range(n):
            if cp.step(i % 2)[2]:
                cp.reset()

    ratio, ta, tb, lo, hi = interleaved(arm, cart)
    return [("ArmEnv.step (unwrapped, action_period = 1 control period = 20 µs of RK4 + the law)",
             f"{ta / n * 1e6:.2f} µs", "≤ 0.5× CartPole",
             f"{ratio:.2f}× CartPole-v1's step ({tb / n * 1e6:.2f} µs: 20 ms of cart-pole Euler); pairs {lo:.2f}–{hi:.2f}")]


def vector_env(n_envs=256, threads=2, steps=2000):
    # 2000 env-steps (≈ 45 ms) per sample, against 200 of Reacher's (≈ 0.5 s): a sample of ours
    # much shorter than the peer's would be swung by a single preemption on this shared machine.
    rows = []
    venv = rg.ArmVectorEnv(n_envs, "tracking", action_period=H, threads=threads)
    acts = np.zeros((n_envs, 3), np.float32)
    venv.reset(seed=0)

    def ours():
        for _ in range(steps):
            venv.step(acts)

    # rollouts on the same simulated work: n_envs runs of `steps` control periods, same threads.
    sc = rg.task_scenario("tracking")
    sc["sim"]["duration"] = steps * H
    batch = [sc] * n_envs

    def roll():
        rafsmc_rs.rollouts(batch, threads=threads)

    r, ta, tb, lo, hi = interleaved(ours, roll)
    ours_sps = n_envs * steps / ta
    rows.append((f"ArmVectorEnv N={n_envs}, {threads} threads, 1 control period per env-step", f"{ours_sps / 1e6:.2f} M env-steps/s",
                 "≥ 70 % of rollouts", f"{1 / r:.0%} of rollouts on the same simulated steps ({n_envs * steps / tb / 1e6:.2f} M steps/s); pairs {1 / hi:.0%}–{1 / lo:.0%}"))

    cpv = gymnasium.make_vec("CartPole-v1", num_envs=n_envs, vectorization_mode="vector_entry_point")
    cpv.reset(seed=0)
    cp_act = np.zeros(n_envs, np.int64)

    def cart():
        for _ in range(steps):
            cpv.step(cp_act)

    r, ta, tb, lo, hi = interleaved(ours, cart)
    rows.append(("  vs Gymnasium CartPoleVectorEnv (numpy), same N", f"{n_envs * steps / tb / 1e6:.2f} M env-steps/s",
                 "ours ≥ 1×", f"ours {1 / r:.2f}× (one CartPole env-step: 20 ms of Euler, a few flops); pairs {1 / hi:.2f}–{1 / lo:.2f}"))

    try:
        import envpool
    except ImportError:
        rows.append(("  vs EnvPool Reacher-v4, same N, 2 threads", "not installed", "ours ≥ 100×",
                     "pip install envpool (no wheel for this Python/platform here: not measured)"))
    else:
        ep = envpool.make_gymnasium("Reacher-v4", num_envs=n_envs, num_threads=threads)
        ep.reset()
        ep_act = np.zeros((n_envs, 2), np.float32)

        def reacher():
            for _ in range(steps // 10):
                ep.step(ep_act)

        r, ta, tb, lo, hi = interleaved(ours, reacher)
        theirs = n_envs * (steps // 10) / tb
        # Per pair: (steps / t_ours) / ((steps / 10) / t_theirs) = 10 / (t_ours / t_theirs).
        k = steps / (steps // 10)
        rows.append((f"  vs EnvPool {envpool.__version__} Reacher-v4, same N, {threads} threads", f"{theirs / 1e6:.3f} M env-steps/s",
                     "ours ≥ 100×", f"ours {k / r:.0f}× (one Reacher env-step: two 10 ms MuJoCo steps); pairs {k / hi:.0f}–{k / lo:.0f}×"))

    # The default action period: simulated control periods per second against rollouts.
    venv50 = rg.ArmVectorEnv(n_envs, "tracking", threads=threads)
    venv50.reset(seed=0)
    k = max(1, steps // 50)

    def ours50():
        for _ in range(k):
            venv50.step(acts)

    sc50 = rg.task_scenario("tracking")
    sc50["sim"]["duration"] = k * 50 * H
    batch50 = [sc50] * n_envs
    r, ta, tb, lo, hi = interleaved(ours50, lambda: rafsmc_rs.rollouts(batch50, threads=threads))
    rows.append((f"ArmVectorEnv N={n_envs}, default action_period (1 ms = 50 control periods)",
                 f"{n_envs * k * 50 / ta / 1e6:.2f} M simulated steps/s", "≥ 90 % of rollouts",
                 f"{1 / r:.0%} of rollouts on the same work; pairs {1 / hi:.0%}–{1 / lo:.0%}"))
    return rows


def step_array(n=20000):
    s = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
    s["sim"]["duration"] = 2.0
    sim = rafsmc_rs.Simulation(s)
    out = np.empty((11, 3))

    def fresh():
        sim.reset()
        for _ in range(n):
            sim.step_array()

    def filled():
        sim.reset()
        for _ in range(n):
            sim.step_array(out=out)

    def as_dict():
        sim.reset()
        for _ in range(n):
            sim.step()

    r, ta, tb, lo, hi = interleaved(fresh, as_dict)
    t_out = statistics.median(timed(filled) for _ in range(5))
    return [("Simulation.step_array() per call", f"{ta / n * 1e6:.2f} µs", "≤ 1 µs",
             f"with out=: {t_out / n * 1e6:.2f} µs; step() dict: {tb / n * 1e6:.2f} µs ({r:.2f}×)")]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--write", action="store_true", help="write the table into benches/RESULTS.md")
    a = p.parse_args()
    rows = single_env() + vector_env() + step_array()
    head = (f"## Gymnasium (`python python/benchmarks/bench_gym.py`)\n\nrafsmc_rs {rafsmc_rs.__version__}, "
            f"gymnasium {gymnasium.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
            f"{os.cpu_count()} cores. Medians of 9 interleaved pairs.\n\n| what | measured | target | note |\n|---|---|---|---|\n")
    table = head + "".join(f"| {w} | {m} | {t} | {n} |\n" for w, m, t, n in rows)
    print(table)
    if a.write:
        path = ROOT / "benches" / "RESULTS.md"
        text = path.read_text()
        if "## Gymnasium" in text:
            start = text.index("## Gymnasium")
            rest = text[start + 1:]
            end = start + 1 + rest.index("\n## ") + 1 if "\n## " in rest else len(text)
            text = text[:start] + table + ("\n" + text[end:] if end < len(text) else "")
        else:
            text = text.rstrip("\n") + "\n\n" + table
        path.write_text(text)


if __name__ == "__main__":
    main()
