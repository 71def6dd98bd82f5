"""rafsmc_rs.FuzzySystem: the paper's systems, vectorised evaluation, surfaces, errors."""
import numpy as np
import pytest

import rafsmc_rs


def test_paper_values():
    f = rafsmc_rs.FuzzySystem.fsmc()
    assert f.evaluate(0.0, 0.0) == 0.0
    assert f.evaluate(1.0, 1.0) == 1.0
    assert abs(f.evaluate(0.1, -0.2) + 0.0625) < 1e-12
    k = rafsmc_rs.FuzzySystem.gain_tuner(5000.0, 15000.0)
    assert abs(k.evaluate(0.0, 0.0) - 5000.0) < 1e-9 and abs(k.evaluate(0.05, 0.05) - 15000.0) < 1e-9
    lam = rafsmc_rs.FuzzySystem.slope_tuner(0.5, 5.0)
    assert abs(lam.evaluate(0.0, 0.0) - 5.0) < 1e-12
    grow = rafsmc_rs.FuzzySystem.slope_tuner(0.5, 5.0, rule="grow")
    assert abs(grow.evaluate(0.0, 0.0) - 0.5) < 1e-12


def test_evaluate_many_keeps_the_shape_and_matches_evaluate():
    f = rafsmc_rs.FuzzySystem.fsmc()
    rng = np.random.default_rng(1)
    x1, x2 = rng.uniform(-1.5, 1.5, (4, 5)), rng.uniform(-1.5, 1.5, (4, 5))
    y = f.evaluate_many(x1, x2)
    assert y.shape == (4, 5) and y.dtype == np.float64
    for i in range(4):
        for j in range(5):
            assert y[i, j] == f.evaluate(x1[i, j], x2[i, j])
    np.testing.assert_allclose(f.evaluate_many(-x1, -x2), -y, atol=1e-15)
    with pytest.raises(ValueError, match="same shape"):
        f.evaluate_many(np.zeros(3), np.zeros(4))


def test_surface():
    k = rafsmc_rs.FuzzySystem.gain_tuner(5000.0, 15000.0)
    x1, x2, y = k.surface(11, 7)
    assert x1.shape == (11,) and x2.shape == (7,) and y.shape == (7, 11)
    assert x1[0] == -0.05 and x1[-1] == 0.05
    assert abs(y[3, 5] - 5000.0) < 1e-9  # centre of the grid
    assert y.max() <= 15000.0 + 1e-9


def test_dict_round_trip_and_errors():
    f = rafsmc_rs.FuzzySystem.slope_tuner(2.5, 7.5, "shrink")
    d = f.to_dict()
    g = rafsmc_rs.FuzzySystem.from_dict(d)
    assert g.evaluate(0.01, -0.02) == f.evaluate(0.01, -0.02)
    with pytest.raises(ValueError, match="x1"):
        f.evaluate(float("nan"), 0.0)
    with pytest.raises(ValueError, match=r"gain_range\[1\]"):
        rafsmc_rs.FuzzySystem.gain_tuner(10.0, 5.0)
    with pytest.raises(ValueError, match="shrink|grow"):
        rafsmc_rs.FuzzySystem.slope_tuner(1.0, 2.0, rule="sideways")
    d["table"] = d["table"][:3]
    with pytest.raises(ValueError, match="fuzzy.table"):
        rafsmc_rs.FuzzySystem.from_dict(d)
