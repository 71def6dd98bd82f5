"""rafsmc_rs.plot renders a Run and a comparison in one call each."""
import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

import rafsmc_rs  # noqa: E402
import rafsmc_rs.plot  # noqa: E402
from conftest import short  # noqa: E402


def test_plot_run_and_compare(tmp_path):
    run = rafsmc_rs.Simulation(short(rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda"), 0.5)).run()
    fig = rafsmc_rs.plot.plot_run(run)
    axes = fig.get_axes()
    assert len(axes) == 4
    assert [a.get_ylabel() for a in axes] == ["e [rad]", "u [N·m]", "K", "Λ [1/s]"]
    assert all(len(a.get_lines()) == 3 for a in axes)
    assert axes[-1].get_xlabel() == "t [s]"
    assert "rafsmc-k-lambda" in fig._suptitle.get_text()
    out = tmp_path / "run.png"
    fig.savefig(out)
    assert out.stat().st_size > 10_000
    runs = {c: rafsmc_rs.Simulation(short(rafsmc_rs.paper_scenario("tracking", c), 0.2)).run() for c in rafsmc_rs.CONTROLLERS}
    fig = rafsmc_rs.plot.compare(runs, "e")
    assert len(fig.get_axes()) == 3 and all(len(a.get_lines()) == 6 for a in fig.get_axes())
    with pytest.raises(ValueError, match="bogus"):
        rafsmc_rs.plot.plot_run(run, fields=("bogus",))
