"""Ctrl-C during a long call: SIGINT while `Simulation.run()` steps with the GIL released raises
`KeyboardInterrupt` within a second (it ran to the end before), in a subprocess so that the
signal reaches nothing else. (`rollouts` and the studies do not poll yet: issue 44, item 8.)"""
import signal
import subprocess
import sys
import time

import pytest

if sys.platform == "win32":  # pragma: no cover
    pytest.skip("SIGINT to a child process is POSIX", allow_module_level=True)

SCRIPT = r"""
import signal, sys, time, rafsmc_rs
# Python's own Ctrl-C handler, whatever the parent left: a job started with `&` by a
# non-interactive shell (CI runners do this) inherits SIGINT ignored, and Python keeps that.
signal.signal(signal.SIGINT, signal.default_int_handler)
sc = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
sc["sim"]["duration"] = 600.0          # about 10 s of work here
sim = rafsmc_rs.Simulation(sc)
print("running", flush=True)
t0 = time.perf_counter()
try:
    sim.run()
    print("finished", flush=True)
except KeyboardInterrupt:
    print(f"interrupted after {time.perf_counter() - t0:.3f} s", flush=True)
    # The simulation is usable afterwards: a short run from the start.
    sc["sim"]["duration"] = 0.01
    print("then", len(rafsmc_rs.Simulation(sc).run().t), flush=True)
"""


def test_sigint_interrupts_a_long_run_within_a_second():
    p = subprocess.Popen([sys.executable, "-c", SCRIPT], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "running"
        time.sleep(1.0)  # well into the run
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        line = p.stdout.readline().strip()
        waited = time.perf_counter() - sent
        rest, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert line.startswith("interrupted after "), (line, err[-2000:])
    assert waited < 1.0, f"KeyboardInterrupt came {waited:.2f} s after SIGINT"
    assert rest.strip() == "then 11", rest
