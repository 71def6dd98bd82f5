"""URDF arms against Pinocchio (PyPI `pin`) on the real arms of the `example-robot-data` wheel
(UR5, UR10, Panda, xArm7, Kinova Jaco2), read where that wheel installs them, and on our own
fixtures: mass matrix, bias, gravity, inverse and forward dynamics, Coriolis matrix, tool pose and
Jacobian, armature; the Python face of `rafsmc_rs.Arm` (names, limits, friction, shapes, errors).
"""
import importlib.metadata
import pathlib
import zlib

import numpy as np
import pytest

import rafsmc_rs

pin = pytest.importorskip("pinocchio", reason="Pinocchio is not installed: pip install pin")

FIXTURES = pathlib.Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "urdf"


def robots_dir() -> pathlib.Path:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed: pip install example-robot-data")
    return pathlib.Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


# name: (path in example-robot-data, tip, joints Pinocchio locks at 0)
ARMS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, ()),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", None, ()),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand", ("panda_finger_joint1", "panda_finger_joint2")),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None, ()),
    "jaco2": ("kinova_description/robots/kinova.urdf", None, ()),
}


def pin_model(path, lock=()):
    model = pin.buildModelFromUrdf(str(path))
    if lock:
        ids = [model.getJointId(name) for name in lock]
        assert all(i < model.njoints for i in ids), lock
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model


def pin_q(model, q):
    """Pinocchio's configuration: (cos, sin) for a continuous joint (nq = 2), the angle otherwise."""
    out = []
    for joint in model.joints[1:]:
        if joint.nq == 2:
            out += [np.cos(q[joint.idx_v]), np.sin(q[joint.idx_v])]
        else:
            out.append(q[joint.idx_v])
    return np.array(out)


def rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


def compare(arm, model, rng, samples=100, tol=1e-10):
    data = model.createData()
    n = arm.dof
    assert model.nv == n
    names = [model.names[i] for i in range(1, model.njoints)]
    assert arm.joint_names == names
    frame = model.getFrameId(arm.tip)
    worst = {}
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, n)
        qd = rng.uniform(-2, 2, n)
        qdd = rng.uniform(-4, 4, n)
        qp = pin_q(model, q)
        m = pin.crba(model, data, qp)
        m = np.triu(m) + np.triu(m, 1).T
        tau = pin.rnea(model, data, qp, qd, qdd)
        got = {
            "mass_matrix": (arm.mass_matrix(q), m),
            "bias": (arm.bias(q, qd), pin.nonLinearEffects(model, data, qp, qd)),
            "gravity": (arm.gravity(q), pin.computeGeneralizedGravity(model, data, qp)),
            "inverse_dynamics": (arm.inverse_dynamics(q, qd, qdd), tau),
            "forward_dynamics": (arm.forward_dynamics(q, qd, tau), pin.aba(model, data, qp, qd, tau)),
            "coriolis_matrix": (arm.coriolis_matrix(q, qd), pin.computeCoriolisMatrix(model, data, qp, qd)),
        }
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        got["tool_pose"] = (arm.forward_kinematics(q)[arm.tip], data.oMf[frame].homogeneous)
        got["jacobian"] = (arm.jacobian(q), pin.computeFrameJacobian(model, data, qp, frame, pin.LOCAL_WORLD_ALIGNED))
        for key, (a, b) in got.items():
            worst[key] = max(worst.get(key, 0.0), rel(a, b))
    bad = {k: v for k, v in worst.items() if not v <= tol}
    assert not bad, f"relative errors above {tol}: {bad}"
    return worst


@pytest.mark.parametrize("name", list(ARMS))
def test_real_arms_match_pinocchio(name):
    rel_path, tip, lock = ARMS[name]
    path = robots_dir() / rel_path
    arm = rafsmc_rs.Arm.from_urdf(str(path), tip=tip)
    model = pin_model(path, lock)
    worst = compare(arm, model, np.random.default_rng(zlib.crc32(name.encode())))
    assert set(worst) == {
        "mass_matrix", "bias", "gravity", "inverse_dynamics", "forward_dynamics",
        "coriolis_matrix", "tool_pose", "jacobian",
    }


def test_ur5_reads_as_pinocchio_sees_it():
    path = robots_dir() / ARMS["ur5"][0]
    arm = rafsmc_rs.Arm.from_urdf(str(path))
    assert arm.dof == 6
    assert (arm.root, arm.tip) == ("world", "wrist_3_link")
    model = pin_model(path)
    limits = arm.limits()
    assert limits["position"].shape == (6, 2)
    np.testing.assert_array_equal(limits["position"][:, 0], model.lowerPositionLimit)
    np.testing.assert_array_equal(limits["position"][:, 1], model.upperPositionLimit)
    np.testing.assert_array_equal(limits["velocity"], model.velocityLimit)
    np.testing.assert_array_equal(limits["effort"], model.effortLimit)
    friction = arm.friction()
    np.testing.assert_array_equal(friction["damping"], model.damping)
    np.testing.assert_array_equal(friction["coulomb"], model.friction)
    # tool0 and ee_link hang off wrist_3_link: lumped, and still posed.
    fk = arm.forward_kinematics(np.zeros(6))
    assert {"tool0", "ee_link", "base_link", "world"} <= set(fk)
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(6))
    pin.updateFramePlacements(model, data)
    for link in ("tool0", "ee_link", "forearm_link"):
        np.testing.assert_allclose(fk[link], data.oMf[model.getFrameId(link)].homogeneous, atol=1e-14)


def test_armature_is_pinocchios():
    path = robots_dir() / ARMS["panda"][0]
    armature = np.array([0.3, 0.25, 0.2, 0.15, 0.1, 0.05, 0.02])
    arm = rafsmc_rs.Arm.from_urdf(str(path), tip="panda_hand", armature=list(armature))
    model = pin_model(path, ARMS["panda"][2])
    model.armature = armature
    compare(arm, model, np.random.default_rng(11), samples=100)


def test_our_spatial_fixture_matches_pinocchio():
    """Oblique and negative axes, a prismatic and a continuous joint, rpy inertials, lumped links."""
    path = FIXTURES / "spatial_arm.urdf"
    arm = rafsmc_rs.Arm.from_urdf(str(path), tip="tool")
    model = pin_model(path, ("finger",))
    compare(arm, model, np.random.default_rng(12))


def test_paper_arm_urdf_is_the_paper_arm():
    arm = rafsmc_rs.Arm.from_urdf(str(FIXTURES / "paper_arm.urdf"), gravity=[0, -9.81, 0])
    # Ending the chain at the fixed `tool` link gives the same dynamics and the paper's tool frame.
    tool = rafsmc_rs.Arm.from_urdf(str(FIXTURES / "paper_arm.urdf"), tip="tool", gravity=[0, -9.81, 0])
    assert arm.tip == "link3" and tool.tip == "tool"
    paper = rafsmc_rs.Arm()
    rng = np.random.default_rng(13)
    for _ in range(100):
        q, qd = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        assert rel(arm.mass_matrix(q), paper.mass_matrix(q)) <= 1e-12
        assert rel(arm.coriolis_matrix(q, qd), paper.coriolis_matrix(q, qd)) <= 1e-12
        assert rel(arm.gravity(q), paper.gravity(q)) <= 1e-12
        assert rel(tool.mass_matrix(q), paper.mass_matrix(q)) <= 1e-12
        assert rel(tool.jacobian(q), paper.jacobian(q)) <= 1e-12
    assert paper.dof == 3 and paper.joint_names == ["joint1", "joint2", "joint3"]
    # The paper arm's tool: the end of link 3, three metres out at q = 0.
    np.testing.assert_allclose(paper.forward_kinematics(np.zeros(3))["tool"][:3, 3], [3, 0, 0], atol=1e-15)


def test_bad_input_from_python_is_a_value_error_naming_it():
    arm = rafsmc_rs.Arm.from_urdf(str(FIXTURES / "spatial_arm.urdf"), tip="tool")
    assert arm.dof == 4
    with pytest.raises(ValueError, match=r"q must have shape \(4,\), got \[3\]"):
        arm.mass_matrix(np.zeros(3))
    with pytest.raises(ValueError, match=r"tau must have shape \(4,\)"):
        arm.forward_dynamics(np.zeros(4), np.zeros(4), np.zeros(5))
    with pytest.raises(ValueError, match=r"qd\[1\] = NaN: must be finite"):
        arm.coriolis_matrix(np.zeros(4), [0, np.nan, 0, 0])
    with pytest.raises(TypeError, match="q must be an array of 4 floats"):
        arm.jacobian("abc")
    with pytest.raises(ValueError, match="size mismatch in armature: expected 4, found 2"):
        rafsmc_rs.Arm.from_urdf(str(FIXTURES / "spatial_arm.urdf"), tip="tool", armature=[0.1, 0.2])
    with pytest.raises(ValueError, match=r"gravity must have shape \(3,\)"):
        rafsmc_rs.Arm.from_urdf(str(FIXTURES / "spatial_arm.urdf"), tip="tool", gravity=[0, 0])
    with pytest.raises(ValueError, match=r"joint \"finger\" on the chain is a <mimic> joint"):
        rafsmc_rs.Arm.from_urdf(str(FIXTURES / "spatial_arm.urdf"))
    with pytest.raises(ValueError, match=r"<text>:1:\d+: malformed XML"):
        rafsmc_rs.Arm.from_urdf_str("<robot name='x'><link></robot>")
    with pytest.raises(OSError, match="nowhere.urdf"):
        rafsmc_rs.Arm.from_urdf("/nowhere.urdf")


def test_shapes_and_repr():
    arm = rafsmc_rs.Arm.from_urdf(str(FIXTURES / "spatial_arm.urdf"), tip="tool")
    q = np.zeros(4)
    assert arm.mass_matrix(q).shape == (4, 4)
    assert arm.coriolis_matrix(q, q).shape == (4, 4)
    assert arm.gravity(q).shape == (4,)
    assert arm.jacobian(q).shape == (6, 4)
    fk = arm.forward_kinematics(q)
    assert list(fk) == arm.link_names and all(p.shape == (4, 4) for p in fk.values())
    assert repr(arm) == "Arm.from_urdf(robot=\"spatial_test_arm\", dof=4, root=\"world\", tip=\"tool\")"
    assert arm.params() is None
    assert list(rafsmc_rs.Arm().params()["link_mass"]) == [10.0, 10.0, 10.0]


@pytest.mark.parametrize("name", list(ARMS))
def test_real_arms_keep_the_physical_identities(name):
    """On the real arms too: M symmetric positive definite, Ṁ − 2C skew-symmetric (Ṁ by central
    differences along q̇), forward dynamics inverts inverse dynamics."""
    rel_path, tip, _ = ARMS[name]
    arm = rafsmc_rs.Arm.from_urdf(str(robots_dir() / rel_path), tip=tip)
    rng = np.random.default_rng(zlib.crc32(name.encode()) + 1)
    n, h = arm.dof, 1e-6
    for _ in range(20):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-4, 4, n)
        m = arm.mass_matrix(q)
        assert np.array_equal(m, m.T)
        assert np.linalg.eigvalsh(m).min() > 0
        mdot = (arm.mass_matrix(q + h * qd) - arm.mass_matrix(q - h * qd)) / (2 * h)
        s = mdot - 2 * arm.coriolis_matrix(q, qd)
        assert np.abs(s + s.T).max() <= 1e-7 * max(1.0, np.abs(mdot).max())
        tau = arm.inverse_dynamics(q, qd, qdd)
        assert rel(arm.forward_dynamics(q, qd, tau), qdd) <= 1e-9
