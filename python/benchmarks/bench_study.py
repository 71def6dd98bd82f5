#!/usr/bin/env python3
"""Throughput of rafsmc_rs.study's backends: a 256-run Monte-Carlo study on the threads backend
(rayon, 2 threads) and on a local Ray with 2 CPUs, timed alternately (A B A B …); prints runs/s
and the median ratio of adjacent pairs (target: Ray ≥ 80 % of threads).

    ./scripts/python-env && .venv/bin/python python/benchmarks/bench_study.py [--pairs 5] [--duration 0.2]
"""
import argparse
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import ray  # noqa: E402

import rafsmc_rs  # noqa: E402
from rafsmc_rs import study  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--runs", type=int, default=256)
    ap.add_argument("--duration", type=float, default=0.2, help="simulated seconds per run")
    a = ap.parse_args()
    base = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
    base["sim"]["duration"] = a.duration
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)

    def timed(**kw):
        t0 = time.perf_counter()
        s = study.monte_carlo(base, a.runs, seed=0, **kw)
        return time.perf_counter() - t0, s

    _, ref = timed(threads=2)
    _, got = timed(backend="ray")
    assert all(np.array_equal(ref.metrics[k], got.metrics[k]) for k in ref.metrics), "backends disagree"
    pairs = []
    for _ in range(a.pairs):
        t_threads, _ = timed(threads=2)
        t_ray, _ = timed(backend="ray")
        pairs.append((t_threads, t_ray))
    ratio = statistics.median(tt / tr for tt, tr in pairs)
    steps = a.runs * round(a.duration / base["sim"]["dt"])
    tt = statistics.median(p[0] for p in pairs)
    tr = statistics.median(p[1] for p in pairs)
    print(f"{a.runs} runs × {a.duration} s ({steps / 1e6:.1f} M closed-loop steps), 2 CPUs, {a.pairs} interleaved pairs")
    print(f"threads: {tt:.3f} s ({a.runs / tt:.0f} runs/s)   ray: {tr:.3f} s ({a.runs / tr:.0f} runs/s)")
    print(f"ray / threads throughput, median of pairs: {ratio:.2f} (pairs {min(t / r for t, r in pairs):.2f}–"
          f"{max(t / r for t, r in pairs):.2f}; target ≥ 0.80); ray {ray.__version__}")
    ray.shutdown()


if __name__ == "__main__":
    main()
