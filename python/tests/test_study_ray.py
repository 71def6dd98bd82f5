"""rafsmc_rs.study on Ray: the same bits as the threads backend, on a local Ray and on a two-node
local cluster (Ray is a test dependency, installed by ./scripts/python-env)."""
import numpy as np
import pytest

import rafsmc_rs
from rafsmc_rs import study

ray = pytest.importorskip("ray")


def short(law="rafsmc-k-lambda"):
    s = rafsmc_rs.paper_scenario("tracking", law)
    s["sim"]["duration"] = 0.05
    return s


def assert_same(a, b):
    assert a.metrics.keys() == b.metrics.keys()
    for k in a.metrics:
        assert np.array_equal(a.metrics[k], b.metrics[k]), k
    assert np.array_equal(a.diverged, b.diverged)
    for p in a.params:
        assert np.array_equal(a.params[p], b.params[p]), p


def test_local_ray_gives_the_threads_backends_bits():
    threads = study.monte_carlo(short(), 12, seed=5, backend="threads", threads=2)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert_same(threads, study.monte_carlo(short(), 12, seed=5, backend="ray"))
        assert_same(threads, study.monte_carlo(short(), 12, seed=5, backend="ray", chunk=5, threads=2))
        grid = {"controller.gain_range[1]": [12000.0, 15000.0], "plant.link_mass[2]": [9.0, 11.0]}
        assert_same(study.sweep(short(), grid), study.sweep(short(), grid, backend="ray", chunk=1))
    finally:
        ray.shutdown()


def test_two_node_cluster_gives_the_same_bits():
    from ray.cluster_utils import Cluster

    threads = study.monte_carlo(short("rasmc"), 8, seed=9, threads=1)
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    cluster.add_node(num_cpus=1)
    try:
        cluster.wait_for_nodes()
        got = study.monte_carlo(short("rasmc"), 8, seed=9, backend="ray", address=cluster.address, chunk=2)
        assert len({n["NodeID"] for n in ray.nodes() if n["Alive"]}) == 2
        assert_same(threads, got)
    finally:
        ray.shutdown()
        cluster.shutdown()
