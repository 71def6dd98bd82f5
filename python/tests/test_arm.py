"""rafsmc_rs.Arm against the Rust values and physical invariants."""
import numpy as np
import pytest

import rafsmc_rs


@pytest.mark.parametrize("changed", [False, True])
def test_arm_matches_the_rust_fixture(arm_fixture, changed):
    arm = rafsmc_rs.Arm(rafsmc_rs.paper_arm(link3_changed=changed))
    cases = [c for c in arm_fixture["cases"] if c["link3_changed"] == changed]
    assert len(cases) == 4
    for c in cases:
        q, qd, tau = (np.array(c[k]) for k in ("q", "qd", "tau"))
        np.testing.assert_allclose(arm.mass_matrix(q), c["mass_matrix"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(arm.coriolis_matrix(q, qd), c["coriolis_matrix"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(arm.gravity(q), c["gravity"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(arm.forward_dynamics(q, qd, tau), c["forward_dynamics"], rtol=0, atol=1e-12)


def test_mass_matrix_is_spd_on_random_states():
    rng = np.random.default_rng(3)
    for changed in (False, True):
        arm = rafsmc_rs.Arm(rafsmc_rs.paper_arm(changed))
        for _ in range(500):
            b = arm.mass_matrix(rng.uniform(-np.pi, np.pi, 3))
            assert b.shape == (3, 3) and b.dtype == np.float64
            np.testing.assert_array_equal(b, b.T)
            assert np.linalg.eigvalsh(b).min() > 0.0


def test_paper_arm_keys_and_values():
    p = rafsmc_rs.paper_arm()
    assert set(p) == {"link_length", "com_distance", "link_mass", "link_inertia", "rotor_mass",
                      "rotor_inertia", "gear_ratio", "gravity"}
    assert list(p["link_mass"]) == [10.0, 10.0, 10.0] and p["gravity"] == 9.81
    changed = rafsmc_rs.paper_arm(link3_changed=True)
    assert (changed["link_mass"][2], changed["link_inertia"][2], changed["com_distance"][2]) == (30.0, 3.0, 0.75)


def test_equilibrium_and_inverse_dynamics():
    arm = rafsmc_rs.Arm()
    q = np.array([0.4, -1.2, 2.0])
    z = np.zeros(3)
    np.testing.assert_allclose(arm.forward_dynamics(q, z, arm.gravity(q)), z, atol=1e-12)
    qd, qdd = np.array([0.3, 0.1, -0.5]), np.array([1.0, -2.0, 3.0])
    tau = arm.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(arm.forward_dynamics(q, qd, tau), qdd, atol=1e-10)
    np.testing.assert_allclose(arm.bias(q, qd), arm.coriolis_matrix(q, qd) @ qd + arm.gravity(q), atol=1e-12)


@pytest.mark.parametrize("bad, needle", [
    ([0.0, 0.0], "shape (3,)"),
    ([[0.0], [0.0], [0.0]], "shape (3,)"),
    ([0.0, float("nan"), 0.0], "q[1]"),
    ([0.0, 0.0, float("inf")], "q[2]"),
])
def test_bad_vectors_name_the_argument(bad, needle):
    arm = rafsmc_rs.Arm()
    with pytest.raises(ValueError) as e:
        arm.gravity(np.array(bad))
    assert needle in str(e.value)
    assert "q" in str(e.value)


def test_bad_vector_types_and_params():
    arm = rafsmc_rs.Arm()
    with pytest.raises(TypeError, match="tau"):
        arm.forward_dynamics([0, 0, 0], [0, 0, 0], "abc")
    with pytest.raises(ValueError, match=r"arm.link_mass\[1\]"):
        rafsmc_rs.Arm({**rafsmc_rs.paper_arm(), "link_mass": [10.0, -1.0, 10.0]})
    with pytest.raises(ValueError, match="link_mas"):
        rafsmc_rs.Arm({"link_mas": [1.0, 1.0, 1.0]})
