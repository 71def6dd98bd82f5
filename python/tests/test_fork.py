"""Every threaded entry point after `fork` (multiprocessing's default start method on Linux before
Python 3.14, and what `multiprocessing.Pool`, many test runners and job schedulers do): a child
of a process whose thread pools have run must get its own pools, not wait forever on threads
that do not exist in it. Each check runs in a subprocess with a timeout, so a hang is a failure.
"""
import subprocess
import sys
import textwrap

import pytest

pytest.importorskip("gymnasium")

if sys.platform == "win32":  # pragma: no cover
    pytest.skip("no fork on Windows", allow_module_level=True)

SCRIPT = textwrap.dedent('''
    import multiprocessing as mp
    import numpy as np
    import rafsmc_rs
    import rafsmc_rs.gym as rg
    from rafsmc_rs import study

    def work(venv):
        sc = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
        sc["sim"]["duration"] = 0.05
        out = {"rollouts": rafsmc_rs.rollouts([sc] * 4, threads=2)["q"].copy()}
        fs = rafsmc_rs.FuzzySystem.fsmc()
        x = np.linspace(-1, 1, 20000)
        out["evaluate_many"] = fs.evaluate_many(x, x[::-1].copy(), threads=2)
        venv.reset(seed=0)
        out["inherited ArmVectorEnv"] = np.array([venv.step(np.full((4, 3), 0.1, np.float32))[0] for _ in range(5)])
        fresh = rg.ArmVectorEnv(4, "tracking", threads=2)
        fresh.reset(seed=0)
        out["new ArmVectorEnv"] = fresh.step(np.full((4, 3), 0.1, np.float32))[0]
        out["study.monte_carlo"] = study.monte_carlo(sc, 4, seed=1, threads=2).metrics["iae"]
        return out

    def child(venv, q):
        q.put(work(venv))

    if __name__ == "__main__":
        venv = rg.ArmVectorEnv(4, "tracking", threads=2)
        parent = work(venv)  # every pool and worker of the parent has run
        ctx = mp.get_context("fork")
        q = ctx.Queue()
        p = ctx.Process(target=child, args=(venv, q))
        p.start()
        got = q.get(timeout=60)
        p.join(30)
        assert p.exitcode == 0, p.exitcode
        for k, v in parent.items():
            np.testing.assert_array_equal(v, got[k], err_msg=k)
        # And the parent's pools still work after the fork.
        again = work(venv)
        for k, v in parent.items():
            np.testing.assert_array_equal(v, again[k], err_msg=k)
        print("same results in the forked child:", ", ".join(sorted(parent)))
''')


def test_threaded_entry_points_work_in_a_forked_child(tmp_path):
    script = tmp_path / "fork_check.py"
    script.write_text(SCRIPT)
    try:
        out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=180)
    except subprocess.TimeoutExpired:
        pytest.fail("a threaded call in the forked child did not return within 180 s")
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip() == ("same results in the forked child: evaluate_many, inherited ArmVectorEnv, "
                                  "new ArmVectorEnv, rollouts, study.monte_carlo")
