#!/usr/bin/env python3
"""Per-call cost of Simulation.step() and rollouts throughput (steps/s) at 1 and 2 threads.

Run: .venv/bin/python python/benchmarks/bench_step.py   (after ./scripts/python-env)
Figures are medians of repeated timings in one process; the machine is shared, so compare ratios.
"""
import os

# numpy's OpenBLAS threads spin-wait after each BLAS call and steal the second core from the
# 2-thread rollouts; nothing measured here uses BLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json
import platform
import statistics
import time

import numpy as np

import rafsmc_rs


def median_time(fn, repeat=7):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), max(times)


def bench_step(controller, tau, n=20000):
    s = rafsmc_rs.paper_scenario("tracking", controller)
    s["sim"]["duration"] = 1.0  # 50 000 steps, more than n
    sim = rafsmc_rs.Simulation(s)

    def go():
        sim.reset()
        for _ in range(n):
            sim.step(tau)

    med, lo, hi = median_time(go)
    return med / n, lo / n, hi / n


def bench_rollouts(threads, batch=16, duration=0.5):
    scenarios = []
    for i in range(batch):
        s = rafsmc_rs.paper_scenario("tracking", rafsmc_rs.CONTROLLERS[i % 6])
        s["sim"]["duration"] = duration
        scenarios.append(s)
    steps = batch * round(duration / scenarios[0]["sim"]["dt"])
    med, lo, hi = median_time(lambda: rafsmc_rs.rollouts(scenarios, threads=threads), repeat=5)
    return steps / med, steps / hi, steps / lo


def main():
    print(f"rafsmc_rs {rafsmc_rs.__version__}, Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    rows = {}
    for label, ctl, tau in [
        ("step(None)  rafsmc-k-lambda", "rafsmc-k-lambda", None),
        ("step(None)  smc", "smc", None),
        ("step(tau)   external torque", "smc", np.zeros(3)),
    ]:
        med, lo, hi = bench_step(ctl, tau)
        rows[label] = med
        print(f"{label:<32} {med * 1e6:8.3f} µs/call (min {lo * 1e6:.3f}, max {hi * 1e6:.3f})")
    one = bench_rollouts(1)
    two = bench_rollouts(2)
    print(f"rollouts 16 × 0.5 s, threads=1   {one[0] / 1e6:8.3f} M steps/s (range {one[1] / 1e6:.3f}–{one[2] / 1e6:.3f})")
    print(f"rollouts 16 × 0.5 s, threads=2   {two[0] / 1e6:8.3f} M steps/s (range {two[1] / 1e6:.3f}–{two[2] / 1e6:.3f})")
    print(f"speed-up 2 threads / 1 thread    {two[0] / one[0]:8.2f}×")
    rows.update({"rollouts_1": one[0], "rollouts_2": two[0]})
    print(json.dumps({k: float(v) for k, v in rows.items()}))


if __name__ == "__main__":
    main()
