#!/usr/bin/env python3
"""rafsmc against the peers a user would pick instead, measured in one process; writes benches/RESULTS.md.

Setup and run (the peers are optional: `pip install 'rafsmc_rs[bench]'`, or as below):

    ./scripts/python-env && cargo bench --bench rafsmc -- 'model|fuzzy|sim'
    python3 -m venv /tmp/bench && /tmp/bench/bin/pip install numpy pin mujoco pyfuzzylite target/wheels/*.whl
    /tmp/bench/bin/python python/benchmarks/compare_peers.py

Every figure is a median of repeated timings; ratios are taken between numbers of the same run.

A peer is timed only after it has given our answer on the same input (see PEERS): a peer that is
missing, older than the version this script was written against, or that computes something else
stops the run with a message naming it (exit status 2) instead of printing a number. Options:
`--only SECTION` (repeatable: memory, dynamics, fuzzy, fuzzy_files, lanes, mujoco, python, reproduce, urdf;
a partial run rewrites its own rows of benches/RESULTS.md and keeps the others), `--skip-missing`
(leave out peers that are not installed, with a row saying so), `--no-write` (print, do not rewrite
benches/RESULTS.md).

How each peer is timed:
- Pinocchio `aba` is timed through its Python binding in a loop; the call overhead is estimated as
  the time of `aba` on a one-joint model and subtracted. Our native figure comes from criterion
  (`target/criterion/model/forward_dynamics`); our Python-level call is also reported.
- fuzzylite is timed vectorised (numpy inputs) on the same 7x7 Table-1 system, per evaluated point;
  ours through `FuzzySystem.evaluate_many` (Python, per point) and natively (criterion).
- MuJoCo integrates the same arm (MJCF written here, RK4, h = 2e-5) with `mujoco.rollout` in C, one
  thread, open loop; rafsmc runs the closed loop of `rafsmc-k-lambda` (`rollouts`, one thread). The
  two are timed alternately and the ratio is the median over adjacent pairs (likewise 2 vs 1 threads),
  so the machine's slow spells hit both sides of a ratio alike.
"""
from __future__ import annotations

import os

# numpy's OpenBLAS threads spin-wait after each BLAS call and steal the second core from the
# 2-thread rollouts; nothing measured here uses BLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import dataclasses
import importlib
import importlib.metadata
import json
import pathlib
import platform
import re
import resource
import statistics
import subprocess
import sys

import numpy as np

import rafsmc_rs
from bench_step import median_time  # the same timing helper as the step benchmark

ROOT = pathlib.Path(__file__).resolve().parents[2]


class PeerError(Exception):
    """A peer that cannot be compared: missing, too old, or computing something else."""


@dataclasses.dataclass(frozen=True)
class Peer:
    module: str  # what `import` takes
    dist: str  # the PyPI name, for the install hint
    minimum: tuple  # oldest version whose answers were checked against ours
    check: str  # what is compared before timing


PEERS = {
    "pinocchio": Peer("pinocchio", "pin", (2, 6), "aba on the paper's arm vs rafsmc forward_dynamics, |Δq̈| ≤ 1e-9 rad/s²"),
    "fuzzylite": Peer("fuzzylite", "pyfuzzylite", (8, 0), "the Table-1 system on 20 000 points vs rafsmc evaluate_many, |Δ| ≤ 1e-12"),
    "mujoco": Peer("mujoco", "mujoco", (3, 1), "mj_forward's qacc of the same arm vs rafsmc forward_dynamics, relative ≤ 1e-8"),
}

#: Peers left out by --skip-missing (set in main()).
SKIP_MISSING = False


def version_tuple(text):
    """`"8.0.6"` → (8, 0, 6), `"2.7.0rc1"` → (2, 7, 0): the leading number of each part, up to the
    first part that has none."""
    parts = []
    for p in str(text).split("."):
        m = re.match(r"\d+", p)
        if not m:
            break
        parts.append(int(m.group()))
    return tuple(parts)


def peer_version(module):
    v = getattr(module, "__version__", None)
    if v is None:
        try:
            import importlib.metadata as md

            v = md.version(module.__name__)
        except Exception:  # noqa: BLE001 - any failure means "unknown"
            v = "unknown"
    return str(v)


def require(name):
    """The peer's module, or None when it is missing and --skip-missing was given; raises PeerError
    when it is missing otherwise, or older than PEERS[name].minimum."""
    peer = PEERS[name]
    try:
        module = importlib.import_module(peer.module)
    except ImportError as e:
        if SKIP_MISSING:
            return None
        raise PeerError(f"{name}: not installed ({e}); `pip install '{peer.dist}>={'.'.join(map(str, peer.minimum))}'`, "
                        "or run with --skip-missing to leave it out") from e
    version = peer_version(module)
    if version_tuple(version) < peer.minimum:
        raise PeerError(f"{name} {version} is older than {'.'.join(map(str, peer.minimum))}, the oldest version whose "
                        f"answers were checked against ours ({peer.check}); install a newer {peer.dist}")
    return module


def agree_or_fail(name, difference, tolerance, what):
    """Raises PeerError unless |difference| ≤ tolerance (NaN fails)."""
    if not (difference <= tolerance):
        raise PeerError(f"{name} gives another answer than rafsmc on {what}: max difference {difference:.3e} > "
                        f"{tolerance:.0e}; not timed (wrong version, or a different system?)")


def criterion_ns(group, name):
    """Median [ns] of a criterion bench, if `cargo bench` has been run."""
    path = ROOT / "target" / "criterion" / group / name / "new" / "estimates.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"]


def pinocchio_arm(n=3):
    """The paper's arm in Pinocchio: revolute z joints, links along x, rotors folded into the links."""
    import pinocchio as pin

    model = pin.Model()
    model.gravity.linear = np.array([0.0, -9.81, 0.0])
    parent = 0
    for i in range(n):
        placement = pin.SE3(np.eye(3), np.array([1.0 if i > 0 else 0.0, 0.0, 0.0]))
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i + 1}")
        # Link: 10 kg, COM 0.5 m along x, Izz = 1 kg·m² about the COM (Ixx, Iyy do not act in the plane).
        link = pin.Inertia(10.0, np.array([0.5, 0.0, 0.0]), np.diag([1e-3, 1e-3, 1.0]))
        # Rotor i (kr = 1): its 0.01 kg·m² spins with link i; its 1 kg mass sits on joint i (rotor 1 on the base).
        rotor = pin.Inertia(1.0 if i > 0 else 0.0, np.zeros(3), np.diag([0.0, 0.0, 0.01]))
        model.appendBodyToJoint(jid, link + rotor, pin.SE3.Identity())
        parent = jid
    return model


def bench_forward_dynamics(rows):
    q, qd, tau = np.array([0.3, -0.7, 1.1]), np.array([0.5, -1.0, 2.0]), np.array([100.0, -20.0, 5.0])
    arm = rafsmc_rs.Arm()
    n = 20000
    ours_py, _, _ = median_time(lambda: [arm.forward_dynamics(q, qd, tau) for _ in range(n)])
    ours_py /= n
    ours_native = criterion_ns("model", "forward_dynamics")
    pin = require("pinocchio")
    if pin is None:
        rows.append(("forward_dynamics", "Pinocchio not installed (skipped)", "", ""))
        return
    model, model1 = pinocchio_arm(3), pinocchio_arm(1)
    data, data1 = model.createData(), model1.createData()
    ref = np.asarray(pin.aba(model, data, q, qd, tau), dtype=float)
    ours = arm.forward_dynamics(q, qd, tau)
    agree = float(np.max(np.abs(ref - ours))) if ref.shape == ours.shape else float("nan")
    agree_or_fail("pinocchio", agree, 1e-9, "aba of the paper's arm")
    t3, _, _ = median_time(lambda: [pin.aba(model, data, q, qd, tau) for _ in range(n)])
    q1, v1, t1_ = np.array([0.3]), np.array([0.5]), np.array([1.0])
    t1, _, _ = median_time(lambda: [pin.aba(model1, data1, q1, v1, t1_) for _ in range(n)])
    pin_net = max((t3 - t1) / n, 1e-12)
    rows.append(("forward_dynamics: Pinocchio aba, per call (Python loop)", f"{t3 / n * 1e9:.0f} ns", "", ""))
    rows.append(("forward_dynamics: Pinocchio aba minus 1-joint call overhead", f"{pin_net * 1e9:.0f} ns", "", ""))
    rows.append(("forward_dynamics: rafsmc, per call (Python loop)", f"{ours_py * 1e9:.0f} ns", "", ""))
    if ours_native:
        rows.append(("forward_dynamics: rafsmc native (criterion)", f"{ours_native:.1f} ns", "≤ 60 ns",
                     f"{pin_net * 1e9 / ours_native:.1f}× faster than aba (target ≥ 10×)"))
    rows.append(("forward_dynamics: |rafsmc − Pinocchio|", f"{agree:.1e} rad/s²", "", "same arm, same answer"))


def robots_dir():
    """example-robot-data's robots directory, or None."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    d = pathlib.Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    return d if d.is_dir() else None


def bench_urdf_arms(rows, pairs=7):
    """UR5 and Panda from URDF: Pinocchio's rnea / aba / crba / nonLinearEffects (each minus its
    own call overhead on a one-joint model, the median of `pairs` rounds) against the chain's
    criterion medians (`cargo bench --bench rafsmc -- chain`), after checking the same answers
    (≤ 1e-10 relative); flops counted by the bench against the core's f64 FMA peak."""
    pin = require("pinocchio")
    robots = robots_dir()
    if pin is None or robots is None:
        rows.append(("URDF arms", "Pinocchio or example-robot-data not installed (skipped)", "", ""))
        return
    one = pin.Model()
    jid = one.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    one.appendBodyToJoint(jid, pin.Inertia(1.0, np.array([0.1, 0.0, 0.0]), np.diag([0.01, 0.01, 0.01])), pin.SE3.Identity())
    d1, z1 = one.createData(), np.array([0.3])
    calls = {
        "rnea": lambda m, d, q, v, a: pin.rnea(m, d, q, v, a),
        "aba": lambda m, d, q, v, a: pin.aba(m, d, q, v, a),
        "crba": lambda m, d, q, v, a: pin.crba(m, d, q),
        "nonLinearEffects": lambda m, d, q, v, a: pin.nonLinearEffects(m, d, q, v),
    }
    # (ours in the criterion group, Pinocchio's call, the target): our forward dynamics is
    # whichever path `ABA_FROM_JOINTS` picks at this N; our ABA is reported beside it.
    pairs_timed = [("rnea", "rnea", "≥ 2×"), ("forward_dynamics", "aba", "≥ 2×"), ("aba", "aba", ""),
                   ("crba", "crba", ""), ("bias", "nonLinearEffects", "")]
    flops_path = ROOT / "target" / "criterion" / "chain" / "flops.json"
    flops = json.loads(flops_path.read_text()) if flops_path.exists() else {}
    peak, width, mhz = core_peak_gflops()
    n = 5000
    for name, rel_path, tip, lock in [
        ("ur5", "ur_description/urdf/ur5_robot.urdf", None, ()),
        ("panda", "panda_description/urdf/panda.urdf", "panda_hand", ("panda_finger_joint1", "panda_finger_joint2")),
    ]:
        path = robots / rel_path
        model = pin.buildModelFromUrdf(str(path))
        if lock:
            model = pin.buildReducedModel(model, [model.getJointId(j) for j in lock], pin.neutral(model))
        data = model.createData()
        arm = rafsmc_rs.Arm.from_urdf(str(path), tip=tip)
        dof = arm.dof
        q = np.linspace(0.3, -0.2 * (dof - 1) + 0.3, dof)
        v = np.linspace(0.5, 0.5 + 0.1 * (dof - 1), dof)
        a = np.linspace(1.0, 1.0 - 0.3 * (dof - 1), dof)
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        checks = [(arm.inverse_dynamics(q, v, a), pin.rnea(model, data, q, v, a)), (arm.forward_dynamics(q, v, a), pin.aba(model, data, q, v, a)),
                  (arm.mass_matrix(q), m), (arm.bias(q, v), pin.nonLinearEffects(model, data, q, v))]
        worst = max(float(np.abs(x - y).max() / max(1.0, np.abs(y).max())) for x, y in checks)
        agree_or_fail("pinocchio", worst, 1e-10, f"{name} rnea/aba/crba/nonLinearEffects")
        pin_ns = {}
        for fn, call in calls.items():
            nets = []
            for _ in range(pairs):
                t_arm, _, _ = median_time(lambda: [call(model, data, q, v, a) for _ in range(n)])
                t_one, _, _ = median_time(lambda: [call(one, d1, z1, z1, z1) for _ in range(n)])
                nets.append(max((t_arm - t_one) / n, 1e-12))
            pin_ns[fn] = float(np.median(nets)) * 1e9
        for ours_fn, fn, target in pairs_timed:
            ours = criterion_ns(f"chain_{name}", ours_fn)
            note = f"Pinocchio {pin_ns[fn]:.0f} ns (call overhead on a 1-joint model removed)"
            if ours:
                rows.append((f"{name} ({dof} joints) {ours_fn}: rafsmc native (criterion) vs Pinocchio {fn}",
                             f"{ours:.0f} ns", target, f"{pin_ns[fn] / ours:.2f}× faster; {note}"))
            else:
                rows.append((f"{name} ({dof} joints) {fn}: Pinocchio", f"{pin_ns[fn]:.0f} ns", "", "run `cargo bench -- chain` for ours"))
        fd = criterion_ns(f"chain_{name}", "crba_cholesky")
        if fd:
            rows.append((f"{name} forward dynamics by CRBA + Cholesky (criterion)", f"{fd:.0f} ns", "", "the other forward-dynamics path"))
        if name in flops:
            for alg in ("rnea", "crba", "aba"):
                t = criterion_ns(f"chain_{name}", alg)
                if t:
                    gf = flops[name][alg] / t
                    rows.append((f"  {name} {alg} against the core's f64 FMA peak", f"{gf:.2f} GFLOP/s", "",
                                 f"{flops[name][alg]} flops (counted) / {t:.0f} ns; peak {peak:.0f} GFLOP/s "
                                 f"(2 FMA × {width} f64 × 2 × {mhz:.0f} MHz) → {100 * gf / peak:.1f} %"))
    closed = criterion_ns("model", "forward_dynamics")
    chain = criterion_ns("chain_paper", "crba_cholesky")
    if closed and chain:
        rows.append(("paper's arm forward dynamics: closed form (Arm::paper) vs the chain from its URDF", f"{closed:.0f} ns vs {chain:.0f} ns",
                     "", f"the specialised arm is {chain / closed:.1f}× faster"))


def fuzzylite_fsmc(fl):

    names = ["T0", "T1", "T2", "T3", "T4", "T5", "T6"]
    c = [-1.0 + i / 3.0 for i in range(7)]
    c[3], c[6] = 0.0, 1.0

    def terms():
        return [fl.Ramp(names[0], c[1], c[0])] + [fl.Triangle(names[i], c[i - 1], c[i], c[i + 1]) for i in range(1, 6)] + [fl.Ramp(names[6], c[5], c[6])]

    table = [[min(max(i + j - 3, 0), 6) for i in range(7)] for j in range(7)]
    rules = [fl.Rule.create(f"if s is {names[i]} and sd is {names[j]} then u is {names[table[j][i]]}") for j in range(7) for i in range(7)]
    return fl.Engine(
        input_variables=[fl.InputVariable("s", minimum=-1, maximum=1, terms=terms()), fl.InputVariable("sd", minimum=-1, maximum=1, terms=terms())],
        output_variables=[fl.OutputVariable("u", minimum=-1, maximum=1, terms=[fl.Constant(names[i], c[i]) for i in range(7)],
                                            defuzzifier=fl.WeightedAverage(), aggregation=None)],
        rule_blocks=[fl.RuleBlock(conjunction=fl.Minimum(), implication=None, activation=fl.General(), rules=rules)],
    )


def bench_fuzzy(rows):
    rng = np.random.default_rng(0)
    n = 20000
    x1, x2 = rng.uniform(-1.2, 1.2, n), rng.uniform(-1.2, 1.2, n)
    ours = rafsmc_rs.FuzzySystem.fsmc()
    t_ours, _, _ = median_time(lambda: ours.evaluate_many(x1, x2))
    native = criterion_ns("fuzzy", "fsmc_7x7/fast")
    fl = require("fuzzylite")
    if fl is None:
        rows.append(("fuzzy", "pyfuzzylite not installed (skipped)", "", ""))
        return
    eng = fuzzylite_fsmc(fl)

    def run_fl():
        eng.input_variable("s").value = x1
        eng.input_variable("sd").value = x2
        eng.process()
        return np.asarray(eng.output_variable("u").value, dtype=float)

    y = run_fl()
    want = ours.evaluate_many(x1, x2)
    # A scalar or a short array (an older pyfuzzylite evaluates one point) is a different answer.
    agree = float(np.max(np.abs(y - want))) if y.shape == want.shape else float("nan")
    agree_or_fail("fuzzylite", agree, 1e-12, f"the Table-1 system at {n} points (shape {y.shape} vs {want.shape})")
    t_fl, _, _ = median_time(run_fl, repeat=3)
    rows.append(("7×7 inference: fuzzylite vectorised, per point", f"{t_fl / n * 1e9:.0f} ns", "", ""))
    rows.append(("7×7 inference: rafsmc evaluate_many, per point", f"{t_ours / n * 1e9:.1f} ns", "",
                 f"{t_fl / t_ours:.0f}× faster than fuzzylite (target ≥ 50×)"))
    if native:
        rows.append(("7×7 inference: rafsmc fast path native (criterion)", f"{native:.1f} ns", "≤ 30 ns",
                     f"{t_fl / n * 1e9 / native:.0f}× faster than fuzzylite"))
    rows.append(("7×7 inference: |rafsmc − fuzzylite|", f"{agree:.1e}", "", "same system, same answer"))


def bench_fuzzy_files(rows, pairs=9):
    """General engine (systems read from .fll) against pyfuzzylite's vectorised evaluation of the same
    files: fuzzylite's own `tipper` example (read from the installed package, Centroid at resolution
    200) and the Table-1 7×7 center-average system written by rafsmc."""
    fl = require("fuzzylite")
    if fl is None:
        rows.append(("fuzzy files", "pyfuzzylite not installed (skipped)", "", ""))
        return
    import importlib.util
    import pathlib

    tipper = pathlib.Path(importlib.util.find_spec("fuzzylite").origin).parent / "examples" / "mamdani" / "matlab" / "tipper.fll"
    cases = [
        ("tipper (2 inputs, Centroid 200)", tipper.read_text().replace("defuzzifier: Centroid", "defuzzifier: Centroid 200")),
        ("7×7 center average", rafsmc_rs.FuzzySystem.fsmc().to_fll()),
    ]
    rng = np.random.default_rng(0)
    n = 20000
    for name, text in cases:
        ours = rafsmc_rs.FuzzySystem.from_fll(text)
        eng = fl.FllImporter().from_string(text)
        ranges = ours.ranges()[: len(ours.inputs)]
        x = np.stack([rng.uniform(lo, hi, n) for lo, hi in ranges], axis=1)

        def run_fl():
            for i, v in enumerate(eng.input_variables):
                v.value = x[:, i]
            eng.process()
            return np.asarray(eng.output_variables[0].value, dtype=float)

        y = run_fl()
        want = ours.evaluate_many(x)[:, 0]
        agree = float(np.max(np.abs(y - want))) if y.shape == want.shape else float("nan")
        agree_or_fail("fuzzylite", agree, 1e-7 * max(1.0, float(np.max(np.abs(want)))), f"{name} at {n} points")
        # Interleaved pairs (as for MuJoCo): per pair, pyfuzzylite once (tens of ms) and ours as the
        # median of 3 calls (about a ms each); the ratio is the median over the pairs, so a slow
        # spell of the shared machine hits both sides of a pair alike.
        run_fl()
        ours.evaluate_many(x)
        t_ours, t_fl, ratios = [], [], []
        for _ in range(pairs):
            a, _, _ = median_time(lambda: ours.evaluate_many(x), repeat=3)
            b, _, _ = median_time(run_fl, repeat=1)
            t_ours.append(a)
            t_fl.append(b)
            ratios.append(b / a)
        t_o, t_f, ratio = (statistics.median(v) for v in (t_ours, t_fl, ratios))
        rows.append((f"general engine, {name}: fuzzylite vectorised, per point", f"{t_f / n * 1e9:.0f} ns", "", ""))
        rows.append((f"general engine, {name}: rafsmc evaluate_many, per point", f"{t_o / n * 1e9:.1f} ns", "",
                     f"{ratio:.0f}× faster than fuzzylite, median of {pairs} interleaved pairs "
                     f"({min(ratios):.0f}–{max(ratios):.0f}×; target ≥ 50×); |Δ| = {agree:.1e}"))


MJCF = """
<mujoco model="rafsmc-3r">
  <option timestep="2e-5" integrator="RK4" gravity="0 -9.81 0"><flag contact="disable"/></option>
  <worldbody>
    <body name="l1"><joint name="j1" type="hinge" axis="0 0 1" damping="0"/>
      <inertial pos="0.5 0 0" mass="10" diaginertia="0.01 1.01 1.01"/>
      <geom type="capsule" fromto="0 0 0 1 0 0" size="0.04" mass="0"/>
      <body name="l2" pos="1 0 0"><joint name="j2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.4545454545 0 0" mass="11" diaginertia="0.3 1.24 1.2372727273"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.04" mass="0"/>
        <body name="l3" pos="1 0 0"><joint name="j3" type="hinge" axis="0 0 1"/>
          <inertial pos="0.4545454545 0 0" mass="11" diaginertia="0.3 1.24 1.2372727273"/>
          <geom type="capsule" fromto="0 0 0 1 0 0" size="0.04" mass="0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="j1"/><motor joint="j2"/><motor joint="j3"/></actuator>
</mujoco>
"""


def bench_mujoco(rows, pairs=9):
    """Ours and MuJoCo timed alternately (A B A B …): the ratio is the median of adjacent pairs, so a
    slow spell of the shared machine hits both sides of a pair alike."""
    import time

    steps = 200_000
    s = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
    rafsmc_rs.rollouts([s], threads=1)  # warm up (thread pool, caches)

    def ours():
        t0 = time.perf_counter()
        rafsmc_rs.rollouts([s], threads=1)
        return steps / (time.perf_counter() - t0)

    mujoco = require("mujoco")
    if mujoco is None:
        rate = statistics.median(ours() for _ in range(pairs))
        rows.append(("closed-loop rafsmc-k-lambda, 1 RK4 substep, one thread", f"{rate / 1e6:.2f} M steps/s",
                     "≥ 4 M steps/s", f"{1e9 / rate:.0f} ns/step (target ≤ 250 ns)"))
        rows.append(("MuJoCo", "not installed (skipped)", "", ""))
        return rate
    import mujoco.rollout as rollout

    model = mujoco.MjModel.from_xml_string(MJCF)
    data = mujoco.MjData(model)
    # Same arm, same answer: q̈ at one state and torque, before anything is timed.
    q, qd, tau = np.array([0.3, -0.7, 1.1]), np.array([0.5, -1.0, 2.0]), np.array([100.0, -20.0, 5.0])
    data.qpos[:], data.qvel[:], data.ctrl[:] = q, qd, tau
    mujoco.mj_forward(model, data)
    want = rafsmc_rs.Arm().forward_dynamics(q, qd, tau)
    got = np.asarray(data.qacc, dtype=float).copy()
    rel = float(np.max(np.abs(got - want)) / np.max(np.abs(want))) if got.shape == want.shape else float("nan")
    agree_or_fail("mujoco", rel, 1e-8, "q̈ of the paper's arm (relative)")
    mujoco.mj_resetData(model, data)
    state = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    nstep = 10_000
    ctrl = np.zeros((1, nstep, model.nu))
    rollout.rollout(model, data, state[None, :], ctrl, nstep=nstep)  # warm up

    def theirs():
        t0 = time.perf_counter()
        rollout.rollout(model, data, state[None, :], ctrl, nstep=nstep)
        return nstep / (time.perf_counter() - t0)

    ours_rates, mj_rates, ratios = [], [], []
    for _ in range(pairs):
        a, m = ours(), theirs()
        ours_rates.append(a)
        mj_rates.append(m)
        ratios.append(a / m)
    rate, mj_rate, ratio = (statistics.median(x) for x in (ours_rates, mj_rates, ratios))
    rows.append(("closed-loop rafsmc-k-lambda, 1 RK4 substep, one thread (rollouts)", f"{rate / 1e6:.2f} M steps/s",
                 "≥ 4 M steps/s", f"{1e9 / rate:.0f} ns/step (target ≤ 250 ns); min–max "
                 f"{min(ours_rates) / 1e6:.2f}–{max(ours_rates) / 1e6:.2f}"))
    rows.append(("MuJoCo, same arm, RK4, open loop, one thread (mujoco.rollout)", f"{mj_rate / 1e6:.3f} M steps/s", "",
                 f"min–max {min(mj_rates) / 1e6:.3f}–{max(mj_rates) / 1e6:.3f}"))
    rows.append(("rafsmc closed loop / MuJoCo open loop, median of interleaved pairs", f"{ratio:.0f}×", "≥ 30×",
                 f"pairs {min(ratios):.0f}–{max(ratios):.0f}×"))
    rows.append(("q̈ of the same arm: |rafsmc − MuJoCo| / |q̈|", f"{rel:.1e}", "", "checked before timing (≤ 1e-8)"))
    return rate


# Floating-point operations of one closed-loop step of the lane loop, counted by hand from the source
# (`sim/lanes.rs`): four RK4 stages of ≈ 150 each (model 45, friction 9, right-hand side 6, solve 41,
# stage sines/cosines 36, state updates 12), the RK4 combination 24, the surface and equivalent control
# ≈ 75, τd ≈ 240 (12 waves × 14 plus three stages × 24), the law ≈ 30. Divisions count as one.
FLOPS_PER_STEP = 4 * 150 + 24 + 75 + 240 + 30


def core_peak_gflops():
    """The f64 FMA peak of one core: 2 FMA units × vector width × 2 flops × clock (nominal)."""
    flags = next((l for l in open("/proc/cpuinfo") if l.startswith("flags")), "")
    width = 8 if " avx512f" in flags else 4 if " avx2" in flags else 2
    mhz = next((float(l.split(":")[1]) for l in open("/proc/cpuinfo") if l.startswith("cpu MHz")), 2000.0)
    return 2 * width * 2 * mhz / 1e3, width, mhz


def bench_lanes(rows, pairs=7):
    """`rollouts` on one thread, lane-batched (the default) against the scalar loop (`RAFSMC_ISA=scalar`,
    one scenario after another, as before the lanes), on 64 mixed scenarios, interleaved in one
    process; then the same batch against MuJoCo's RK4."""
    import time

    laws = ["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"]
    batch = []
    for i in range(64):
        b = rafsmc_rs.paper_scenario("tracking" if i % 2 == 0 else "pick-and-place", laws[(i // 2) % 7])
        b["sim"]["duration"] = 0.1
        b["uncertainty"]["onset"]["time"] = 0.05
        batch.append(b)
    steps = 64 * 5000

    def rate(isa):
        old = os.environ.get("RAFSMC_ISA")
        if isa is None:
            os.environ.pop("RAFSMC_ISA", None)
        else:
            os.environ["RAFSMC_ISA"] = isa
        try:
            t0 = time.perf_counter()
            out = rafsmc_rs.rollouts(batch, threads=1)
            return steps / (time.perf_counter() - t0), out
        finally:
            if old is None:
                os.environ.pop("RAFSMC_ISA", None)
            else:
                os.environ["RAFSMC_ISA"] = old

    (_, a), (_, b) = rate(None), rate("scalar")
    # Same bits before anything is timed.
    for key in ("q", "u", "s"):
        if not np.array_equal(a[key], b[key], equal_nan=True):
            raise PeerError(f"lanes: rollouts differ from the scalar loop in {key!r}")
    lanes, scalar, ratios = [], [], []
    for _ in range(pairs):
        x, _ = rate(None)
        y, _ = rate("scalar")
        lanes.append(x)
        scalar.append(y)
        ratios.append(x / y)
    r_l, r_s, ratio = (statistics.median(v) for v in (lanes, scalar, ratios))
    peak, width, mhz = core_peak_gflops()
    achieved = r_l * FLOPS_PER_STEP / 1e9
    rows.append(("rollouts 64 mixed (tracking / pick-and-place, 7 laws), one thread, lanes", f"{r_l / 1e6:.2f} M steps/s",
                 "", f"{1e9 / r_l:.0f} ns/step"))
    rows.append(("  same batch on the scalar loop (RAFSMC_ISA=scalar)", f"{r_s / 1e6:.2f} M steps/s", "",
                 f"{1e9 / r_s:.0f} ns/step"))
    rows.append(("  lanes / scalar, median of interleaved pairs", f"{ratio:.2f}×", "≥ 2.5×",
                 f"pairs {min(ratios):.2f}–{max(ratios):.2f}×; bit-identical (checked first)"))
    rows.append(("  lane loop against the core's f64 FMA peak", f"{achieved:.1f} GFLOP/s", "",
                 f"≈ {FLOPS_PER_STEP} flops/step (hand count) × steps/s; peak {peak:.0f} GFLOP/s "
                 f"(2 FMA × {width} f64 × 2 × {mhz:.0f} MHz) → {100 * achieved / peak:.1f} %"))
    mujoco = require("mujoco")
    if mujoco is None:
        rows.append(("  vs MuJoCo", "not installed (skipped)", "", ""))
        return
    import mujoco.rollout as rollout

    model = mujoco.MjModel.from_xml_string(MJCF)
    data = mujoco.MjData(model)
    state = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    nstep = 10_000
    ctrl = np.zeros((1, nstep, model.nu))
    rollout.rollout(model, data, state[None, :], ctrl, nstep=nstep)

    def theirs():
        t0 = time.perf_counter()
        rollout.rollout(model, data, state[None, :], ctrl, nstep=nstep)
        return nstep / (time.perf_counter() - t0)

    mj = []
    for _ in range(pairs):
        x, _ = rate(None)
        m = theirs()
        mj.append(x / m)
    rows.append(("  lanes (64 mixed, closed loop) / MuJoCo RK4 (open loop), one thread, interleaved pairs",
                 f"{statistics.median(mj):.0f}×", "≥ 50×", f"pairs {min(mj):.0f}–{max(mj):.0f}×"))


def bench_python(rows):
    s = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
    s["sim"]["duration"] = 1.0
    sim = rafsmc_rs.Simulation(s)
    n = 20000

    def go():
        sim.reset()
        for _ in range(n):
            sim.step()
    t, _, _ = median_time(go)
    rows.append(("Python Simulation.step() per call", f"{t / n * 1e6:.2f} µs", "≤ 1 µs", ""))
    batch = []
    for i in range(64):
        b = rafsmc_rs.paper_scenario("tracking", rafsmc_rs.CONTROLLERS[i % 6])
        b["sim"]["duration"] = 0.25
        batch.append(b)
    import time

    def timed(threads):
        t0 = time.perf_counter()
        rafsmc_rs.rollouts(batch, threads=threads)
        return time.perf_counter() - t0

    timed(1), timed(2)  # warm up both pools
    pairs = [(timed(1), timed(2)) for _ in range(7)]  # interleaved, as for MuJoCo
    ratios = [a / b for a, b in pairs]
    t1, t2 = statistics.median(a for a, _ in pairs), statistics.median(b for _, b in pairs)
    rows.append(("rollouts 64 scenarios, 2 threads vs 1", f"{statistics.median(ratios):.2f}×", "≥ 1.9×",
                 f"{t1:.3f} s → {t2:.3f} s; pairs {min(ratios):.2f}–{max(ratios):.2f}×"))


MEMORY_CHILD = """
import resource, sys, numpy as np, rafsmc_rs
batch = []
for i in range(64):
    b = rafsmc_rs.paper_scenario("pick-and-place", rafsmc_rs.CONTROLLERS[i % 6])
    batch.append(b)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
out = rafsmc_rs.rollouts(batch, threads=2)
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
arrays = sum(v.nbytes for v in out.values() if hasattr(v, "nbytes")) + sum(v.nbytes for v in out["metrics"].values())
print(before * 1024, after * 1024, arrays)
"""


def bench_memory(rows):
    out = subprocess.run([sys.executable, "-c", MEMORY_CHILD], capture_output=True, text=True, check=True).stdout.split()
    before, after, arrays = (int(x) for x in out)
    extra = after - before - arrays
    rows.append(("rollouts 64 × pick-and-place: peak RSS growth − output arrays", f"{extra / 2**20:.1f} MB", "≤ 20 MB",
                 f"arrays {arrays / 2**20:.0f} MB, RSS +{(after - before) / 2**20:.0f} MB"))


def bench_reproduce(rows):
    exe = ROOT / "target" / "release" / "rafsmc"
    if not exe.exists():
        rows.append(("rafsmc reproduce", "target/release/rafsmc not built", "", ""))
        return
    for args, target, what in [(["--no-study"], "≤ 2 s", "the twelve runs"), ([], "≤ 10 s", "whole report with the readings study (56 runs)")]:
        t, lo, hi = median_time(lambda: subprocess.run([str(exe), "reproduce", *args], capture_output=True, check=True), repeat=3)
        rows.append((f"rafsmc reproduce: {what}, wall", f"{t:.2f} s", target, f"min {lo:.2f}, max {hi:.2f}"))


def criterion_table():
    """Every criterion median under target/criterion, as markdown rows."""
    out = []
    base = ROOT / "target" / "criterion"
    for est in sorted(base.glob("**/new/estimates.json")):
        name = str(est.parent.parent.relative_to(base))
        if name.startswith("report") or "/report" in name:
            continue
        m = json.loads(est.read_text())["median"]
        ns = m["point_estimate"]
        lo, hi = m["confidence_interval"]["lower_bound"], m["confidence_interval"]["upper_bound"]
        fmt = (lambda v: f"{v / 1e6:.2f} ms") if ns > 1e6 else (lambda v: f"{v:.1f} ns")
        out.append(f"| {name} | {fmt(ns)} | {fmt(lo)} – {fmt(hi)} |")
    return out


KEPT_SECTIONS = ("## Lanes", "## Logging", "## Gymnasium", "## Embedded", "## Studies")


def versions():
    v = {"rafsmc_rs": rafsmc_rs.__version__, "numpy": np.__version__, "python": platform.python_version()}
    for name, peer in PEERS.items():
        try:
            v[peer.dist] = peer_version(importlib.import_module(peer.module))
        except ImportError:
            v[peer.dist] = "not installed"
    return v


SECTIONS = {
    # Memory first, in a fresh child, before this process has grown (a large parent under memory
    # pressure gets the child's pages reclaimed and understates its peak RSS).
    "memory": lambda rows: bench_memory(rows),
    "dynamics": lambda rows: bench_forward_dynamics(rows),
    "urdf": lambda rows: bench_urdf_arms(rows),
    "fuzzy": lambda rows: bench_fuzzy(rows),
    "fuzzy_files": lambda rows: bench_fuzzy_files(rows),
    "mujoco": lambda rows: bench_mujoco(rows),
    "lanes": lambda rows: bench_lanes(rows),
    "python": lambda rows: bench_python(rows),
    "reproduce": lambda rows: bench_reproduce(rows),
}


def table_lines(text: str, header: str) -> list[str]:
    """The rows of the markdown table under `header` in `text` (none if it is absent)."""
    lines = text.splitlines()
    if header not in lines:
        return []
    out = []
    for line in lines[lines.index(header) + 2 :]:
        if not line.startswith("|"):
            break
        out.append(line)
    return out


def merge_rows(old: list[str], new: list[str], keys: list[str]) -> list[str]:
    """`old` with each row that starts with `keys[i]` replaced by `new[i]`, in place; new rows
    without an old one are appended."""
    out, used = [], set()
    for line in old:
        hit = next((i for i, k in enumerate(keys) if line.startswith(k) and i not in used), None)
        if hit is None:
            out.append(line)
        else:
            out.append(new[hit])
            used.add(hit)
    return out + [row for i, row in enumerate(new) if i not in used]


def main(argv=None):
    global SKIP_MISSING
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", choices=sorted(SECTIONS), help="run only this section (repeatable)")
    ap.add_argument("--skip-missing", action="store_true", help="leave out peers that are not installed")
    ap.add_argument("--no-write", action="store_true", help="print the table; do not rewrite benches/RESULTS.md")
    args = ap.parse_args(argv)
    SKIP_MISSING = args.skip_missing
    rows = []
    try:
        for name, run in SECTIONS.items():
            if not args.only or name in args.only:
                run(rows)
    except PeerError as e:
        print(f"compare_peers: ERROR: {e}", file=sys.stderr)
        return 2
    vers = versions()
    results = ROOT / "benches" / "RESULTS.md"
    old = results.read_text() if results.exists() else ""
    if args.only:
        # The rows kept from an earlier run were measured with the peers recorded then.
        prev = next((line for line in old.splitlines() if line.startswith("Machine:") and "Versions: " in line), "")
        recorded = dict(item.split(" ", 1) for item in prev.split("Versions: ", 1)[-1].rstrip(".").split(", ") if " " in item)
        vers = {k: recorded.get(k, v) if v == "not installed" else v for k, v in vers.items()}
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    lines = [
        "# Benchmarks against peers",
        "",
        f"Machine: {cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}. Versions: "
        + ", ".join(f"{k} {v}" for k, v in vers.items()) + ".",
        "",
        "Command: `python python/benchmarks/compare_peers.py` (after `cargo bench --bench rafsmc` for the native "
        "figures). Medians of repeated timings in one process on a shared, noisy machine: read the ratios. "
        "Each peer was checked before it was timed: "
        + "; ".join(f"{n} ≥ {'.'.join(map(str, p.minimum))}: {p.check}" for n, p in PEERS.items()) + ".",
        "",
        "| what | measured | target | note |",
        "|---|---|---|---|",
    ]
    table = [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    crit = criterion_table()
    if args.only:
        # A partial run updates its own rows and keeps the others (a row is named by its first
        # cell; the criterion rows by their bench).
        table = merge_rows(table_lines(old, "| what | measured | target | note |"), table, [f"| {r[0]} |" for r in rows])
        crit = merge_rows(table_lines(old, "| bench | median | 95 % interval |"), crit,
                          [line.split(" | ")[0] + " |" for line in crit])
    lines += table
    if crit:
        lines += ["", "## Rust (criterion medians, `cargo bench --bench rafsmc`)", "",
                  "| bench | median | 95 % interval |", "|---|---|---|"] + crit
    text = "\n".join(lines) + "\n"
    # Sections measured by other commands (e.g. the logging overhead from `cargo bench -- log`) are
    # kept as they are: everything from the first heading listed in KEPT_SECTIONS on.
    starts = [old.index(h) for h in KEPT_SECTIONS if h in old]
    if starts:
        text += "\n" + old[min(starts):]
    if not args.no_write:
        results.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
