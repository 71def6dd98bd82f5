#!/usr/bin/env python3
"""Independent forward dynamics of the paper's arm from Pinocchio's ABA (PyPI `pin`).

Writes tests/data/pinocchio_aba.json, read by tests/model_arm.rs. Re-create with:

    python3 -m venv /tmp/pin && /tmp/pin/bin/pip install pin numpy
    /tmp/pin/bin/python scripts/pinocchio_reference.py

The arm is built here from SPEC A1 (revolute z joints, links along x, gravity −y). With kr = 1 a
rotor spins with the link it drives, so rotor i's inertia joins link i's body and its mass sits at
joint i (rotor 1's mass on the base does not move and is left out).
"""
import json
import pathlib

import numpy as np
import pinocchio as pin


def arm(link3_mass=10.0, link3_inertia=1.0, link3_com=0.5):
    model = pin.Model()
    model.gravity.linear = np.array([0.0, -9.81, 0.0])
    parent = 0
    for i in range(3):
        m, izz, com = (link3_mass, link3_inertia, link3_com) if i == 2 else (10.0, 1.0, 0.5)
        placement = pin.SE3(np.eye(3), np.array([1.0 if i > 0 else 0.0, 0.0, 0.0]))
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i + 1}")
        link = pin.Inertia(m, np.array([com, 0.0, 0.0]), np.diag([1e-3, 1e-3, izz]))
        rotor = pin.Inertia(1.0 if i > 0 else 0.0, np.zeros(3), np.diag([0.0, 0.0, 0.01]))
        model.appendBodyToJoint(jid, link + rotor, pin.SE3.Identity())
        parent = jid
    return model


def main():
    rng = np.random.default_rng(2026)
    cases = []
    for changed, model in [(False, arm()), (True, arm(30.0, 3.0, 0.75))]:
        data = model.createData()
        for _ in range(25):
            q = rng.uniform(-np.pi, np.pi, 3)
            qd = rng.uniform(-3.0, 3.0, 3)
            tau = rng.uniform(-500.0, 500.0, 3)
            qdd = pin.aba(model, data, q, qd, tau)
            cases.append({"link3_changed": changed, "q": q.tolist(), "qd": qd.tolist(), "tau": tau.tolist(),
                          "qdd": np.asarray(qdd).tolist()})
    path = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "pinocchio_aba.json"
    path.write_text(json.dumps({"generator": f"pinocchio {pin.__version__} aba", "cases": cases}, indent=1))
    print(f"wrote {len(cases)} cases to {path}")


if __name__ == "__main__":
    main()
