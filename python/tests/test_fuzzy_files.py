"""Fuzzy systems as data: `FuzzySystem.from_file/from_fll/from_fis`, `to_fll/to_fis`,
`evaluate_many` on (N, n_inputs), `surface` over any two inputs, and fuzzylite's own examples
(read from the installed pyfuzzylite package at test time, never copied here) against
pyfuzzylite's evaluation."""
import importlib.util
import math
import pathlib
import warnings

import numpy as np
import pytest

import rafsmc_rs
from rafsmc_rs import FuzzySystem

DATA = pathlib.Path(__file__).resolve().parents[2] / "tests" / "data" / "fuzzy"

# Examples we cannot read, and why (anything else must read and agree).
UNSUPPORTED = {
    "terms/arc.fll": "term type Arc",
    "terms/semi_ellipse.fll": "term type SemiEllipse",
    "terms/function.fll": "Function terms (formulas)",
    "takagi_sugeno/approximation.fll": "Function terms (formulas)",
    "tsukamoto/tsukamoto.fll": "Tsukamoto defuzzification",
    "takagi_sugeno/matlab/invkine1.fll": "49 terms in one variable (capacity 32)",
    "takagi_sugeno/matlab/invkine2.fll": "49 terms in one variable (capacity 32)",
}


def test_fll_text_evaluates_and_names_its_variables():
    fs = FuzzySystem.from_file(DATA / "hybrid_tip.fll")
    assert fs.inputs == ["service", "food"] and fs.outputs == ["tip", "ts_tip"]
    assert fs.profile == "fuzzylite"
    y = fs.evaluate(5.0, 5.0)
    assert isinstance(y, tuple) and len(y) == 2
    assert y[1] == pytest.approx((0.5 * 5 + 1.0 * 12.5) / 1.5, abs=1e-12)
    x = np.array([[5.0, 5.0], [1.0, 9.0], [12.0, 0.0]])
    out = fs.evaluate_many(x)
    assert out.shape == (3, 2)
    assert out[0, 1] == y[1] and out[0, 0] == y[0]
    # lock-range: service 12 is read as 10.
    np.testing.assert_array_equal(out[2], fs.evaluate_many(np.array([[10.0, 0.0]]))[0])
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        fs.evaluate_many(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="two-input, one-output"):
        fs.evaluate_many([1.0], [2.0])
    with pytest.raises(ValueError, match="NaN"):
        fs.evaluate(math.nan, 1.0)


def test_fis_with_padded_parameters_warns_and_the_matlab_profile_samples_101_points():
    with pytest.warns(UserWarning, match="line 27: trapmf takes 4 parameters, found 6"):
        fl = FuzzySystem.from_file(DATA / "tipper_matlab.fis")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ml = FuzzySystem.from_file(DATA / "tipper_matlab.fis", profile="matlab")
        fine = FuzzySystem.from_file(DATA / "tipper_matlab.fis", profile="matlab", resolution=10001)
    assert ml.profile == "matlab" and ml.evaluate(5.0, 5.0) == pytest.approx(15.0, abs=1e-12)
    # 1000 midpoints (fuzzylite) and 101 points (MATLAB) differ, and a finer MATLAB grid comes
    # closer to the fuzzylite value.
    a, b, c = fl.evaluate(2.0, 7.5), ml.evaluate(2.0, 7.5), fine.evaluate(2.0, 7.5)
    assert a != b and abs(c - a) < abs(b - a)
    with pytest.raises(ValueError, match="fuzzy.profile"):
        FuzzySystem.from_file(DATA / "tipper_matlab.fis", profile="octave")
    with pytest.raises(ValueError, match="resolution"):
        FuzzySystem.from_file(DATA / "tipper_matlab.fis", resolution=0)


def test_round_trips_and_what_fis_cannot_express():
    for name in ["hybrid_tip.fll", "chained_crlf_bom.fll", "sugeno_hedges.fis"]:
        fs = FuzzySystem.from_file(DATA / name)
        again = FuzzySystem.from_fll(fs.to_fll())
        assert again.to_fll() == fs.to_fll()
        x = np.random.default_rng(1).uniform(-1, 10, size=(200, len(fs.inputs)))
        np.testing.assert_array_equal(again.evaluate_many(x), fs.evaluate_many(x))
    sug = FuzzySystem.from_file(DATA / "sugeno_hedges.fis")
    assert FuzzySystem.from_fis(sug.to_fis()).to_fll() == sug.to_fll()
    with pytest.raises(ValueError, match="fis.rule_blocks"):
        FuzzySystem.from_file(DATA / "hybrid_tip.fll").to_fis()


def test_the_papers_systems_through_fll_evaluate_as_the_fast_path():
    g = np.linspace(-1.2, 1.2, 121)
    x1, x2 = np.meshgrid(g, g)
    for fs in [FuzzySystem.fsmc(), FuzzySystem.gain_tuner(5000.0, 15000.0), FuzzySystem.slope_tuner(0.5, 5.0)]:
        text = fs.to_fll()
        assert "term: NB Ramp" in text and "WeightedAverage TakagiSugeno" in text
        back = FuzzySystem.from_fll(text)
        lo, hi = fs.ranges()[0]
        a = fs.evaluate_many(x1 * hi, x2 * hi)
        b = back.evaluate_many(np.stack([x1.ravel() * hi, x2.ravel() * hi], axis=1))[:, 0].reshape(a.shape)
        np.testing.assert_allclose(b, a, rtol=1e-15, atol=1e-15 * abs(a).max())


def test_surface_over_any_two_inputs():
    fs = FuzzySystem.from_file(DATA / "hybrid_tip.fll")
    a, b, y = fs.surface(5, 7, inputs=("food", 0), output="ts_tip")
    assert a.shape == (5,) and b.shape == (7,) and y.shape == (7, 5)
    assert a[0] == 0.0 and a[-1] == 10.0
    assert y[3, 2] == fs.evaluate(b[3], a[2])[1]
    with pytest.raises(ValueError, match="unknown input"):
        fs.surface(inputs=("food", "colour"))


def test_malformed_text_names_line_and_column():
    bad = (DATA / "hybrid_tip.fll").read_text().replace("Triangle 0 5 10", "Triangel 0 5 10", 1)
    with pytest.raises(ValueError, match=r"^<fll>:10:14: unknown term type \"Triangel\""):
        FuzzySystem.from_fll(bad)
    with pytest.raises(OSError):
        FuzzySystem.from_file(DATA / "missing.fll")
    with pytest.raises(ValueError, match="extension must be .fll or .fis"):
        FuzzySystem.from_file(DATA / "hybrid_tip.txt")


def test_dict_form_carries_the_full_definition():
    fs = FuzzySystem.from_file(DATA / "sugeno_hedges.fis")
    d = fs.to_dict()
    assert set(d) == {"fll", "profile"} and d["fll"].startswith("Engine: sugeno_hedges")
    assert FuzzySystem.from_dict(d).to_fll() == fs.to_fll()


def _examples():
    spec = importlib.util.find_spec("fuzzylite")
    if spec is None or spec.origin is None:
        return None
    return pathlib.Path(spec.origin).parent / "examples"


def test_fuzzylite_examples_agree_with_pyfuzzylite():
    fl = pytest.importorskip("fuzzylite", reason="pyfuzzylite is not installed: pip install 'pyfuzzylite>=8'")
    root = _examples()
    files = sorted(root.rglob("*.fll"))
    assert len(files) >= 50
    compared, skipped, tight = 0, {}, 0
    for path in files:
        rel = path.relative_to(root).as_posix()
        text = path.read_text()
        try:
            ours = FuzzySystem.from_fll(text)
        except ValueError as e:
            skipped[rel] = str(e)
            continue
        engine = fl.FllImporter().from_string(text)
        data = np.loadtxt(path.with_suffix(".fld"), skiprows=1, ndmin=2)
        n_in = len(engine.input_variables)
        for i, v in enumerate(engine.input_variables):
            v.value = data[:, i]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            engine.process()
        y = ours.evaluate_many(data[:, :n_in])
        for j, v in enumerate(engine.output_variables):
            py = np.atleast_1d(np.asarray(v.value, dtype=float))
            cpp = data[:, n_in + j]

            def gap(a, b):
                d = np.abs(a - b)
                d[np.isnan(a) & np.isnan(b)] = 0.0
                d[np.isnan(d)] = np.inf
                return d

            # fuzzylite's own gate everywhere; 1e-7 where pyfuzzylite and fuzzylite C++ agree.
            assert gap(y[:, j], py).max() <= 1e-3, rel
            agree = gap(py, cpp) <= 1e-7
            assert gap(y[:, j], py)[agree].max(initial=0.0) <= 1e-7, rel
            tight += int(agree.sum())
        compared += 1
    print(f"compared {compared} examples; skipped: " + "; ".join(f"{k} ({v})" for k, v in skipped.items()))
    assert set(skipped) == set(UNSUPPORTED), skipped
    assert compared >= 50 and tight > 40_000


PIECEWISE_LINEAR = """Engine: pl
InputVariable: service
  range: 0 10
  term: poor Triangle -5 0 5
  term: good Triangle 0 5 10
  term: excellent Trapezoid 5 9 10 11
InputVariable: food
  range: 0 10
  term: rancid Trapezoid 0 0 1 3
  term: delicious Trapezoid 7 9 10 10
OutputVariable: tip
  range: 0 30
  aggregation: Maximum
  defuzzifier: Centroid {res}
  default: nan
  term: cheap Triangle 0 5 10
  term: average Triangle 10 15 20
  term: generous Triangle 20 25 30
RuleBlock:
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if service is poor or food is rancid then tip is cheap
  rule: if service is good then tip is average
  rule: if service is excellent or food is delicious then tip is generous
"""


# The same output terms, overlapping: no longer one clipped term at a time.
OVERLAPPING = {"cheap Triangle 0 5 10": "cheap Triangle 0 5 13", "generous Triangle 20 25 30": "generous Triangle 17 25 30"}


@pytest.mark.parametrize("res", [100, 200, 1000])
@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("overlap", [True, False])
def test_centroid_has_pyfuzzylites_bits_on_piecewise_linear_terms(res, threads, overlap):
    """Where the activated output terms overlap, the centroid adds its samples in numpy's pairwise
    order, as pyfuzzylite does: with memberships that compute alike (no `exp`) the two agree to
    the last bit, on one thread or split over two. Where they do not overlap (the tipper's own
    terms), it comes from running sums over each term's samples instead: rounding apart,
    within 1e-13 of the output."""
    fl = pytest.importorskip("fuzzylite", reason="pyfuzzylite is not installed")
    text = PIECEWISE_LINEAR.format(res=res)
    if overlap:
        for a, b in OVERLAPPING.items():
            assert a in text
            text = text.replace(a, b)
    x = np.random.default_rng(res).uniform(0.0, 10.0, (6000, 2))
    eng = fl.FllImporter().from_string(text)
    eng.input_variables[0].value = x[:, 0]
    eng.input_variables[1].value = x[:, 1]
    eng.process()
    want = np.asarray(eng.output_variables[0].value, dtype=float)
    got = FuzzySystem.from_fll(text).evaluate_many(x, threads=threads)[:, 0]
    assert got.shape == want.shape == (6000,)
    assert not np.isnan(want).any()
    if overlap:
        assert np.array_equal(got.view(np.uint64), want.view(np.uint64)), float(np.max(np.abs(got - want)))
    else:
        assert float(np.max(np.abs(got - want))) <= 1e-13 * 30.0


def test_evaluate_many_keeps_its_buffers_without_mixing_calls():
    # evaluate_many keeps its input copy and output buffer from call to call (and a call made while
    # another holds them uses fresh ones): calls of other sizes, forms and thread counts, one after
    # another and from two threads at once, each give the point-by-point answers.
    import concurrent.futures

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fs = FuzzySystem.from_file(DATA / "tipper_matlab.fis", resolution=200)
    rng = np.random.default_rng(5)
    batches = [rng.uniform(-1.0, 11.0, (n, 2)) for n in (3000, 5, 1024, 17)]
    batches[0][7] = [np.nan, 2.0]
    # (The scalar form refuses a NaN input; evaluate_many gives the empty value, NaN here.)
    want = [np.array([np.nan if np.isnan(a) else fs.evaluate(a, b) for a, b in x]) for x in batches]
    for threads in (1, 2, 0):
        for x, w in zip(batches, want):
            got = fs.evaluate_many(x, threads=threads)
            assert got.shape == (len(x), 1)
            np.testing.assert_array_equal(got[:, 0], w)
            np.testing.assert_array_equal(fs.evaluate_many(x[:, 0], x[:, 1], threads=threads), w)
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda i: fs.evaluate_many(batches[i % 4])[:, 0], range(16)))
    for i, got in enumerate(runs):
        np.testing.assert_array_equal(got, want[i % 4])
    assert np.isnan(want[0][7]) and np.isfinite(want[1]).all()
