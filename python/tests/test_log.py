"""MCAP logs read with the independent PyPI `mcap` package (CRC-checked) and `rafsmc_rs.read_log`."""
import json

import numpy as np
from mcap.reader import make_reader

import rafsmc_rs
from conftest import short

EXPECTED = {
    "/arm/state": "rafsmc.ArmState",
    "/tf": "foxglove.FrameTransforms",
    "/arm/geometry": "foxglove.SceneUpdate",
    "/events": "foxglove.Log",
    "/arm/metrics": "rafsmc.Metrics",
}


def test_log_is_valid_mcap_with_the_spec_topics(tmp_path):
    path = tmp_path / "run.mcap"
    scenario = short(rafsmc_rs.paper_scenario("tracking", "rafsmc-k"), 2.2)
    run = rafsmc_rs.Simulation(scenario).run(log=str(path))
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == 2 * 2201 + 4
        topics = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
        assert {t: s.name for t, s in topics.items()} == EXPECTED
        assert all(s.encoding == "jsonschema" for s in topics.values())
        assert all(c.message_encoding == "json" for c in summary.channels.values())
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["rafsmc.version"]["version"] == rafsmc_rs.__version__
        stored = json.loads(meta["rafsmc.scenario"]["json"])
        last = 0
        states = []
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            assert message.log_time >= last
            last = message.log_time
            body = json.loads(message.data)
            if channel.topic == "/tf":
                for tf in body["transforms"]:
                    assert tf["timestamp"]["sec"] * 10**9 + tf["timestamp"]["nsec"] == message.log_time
                chain = [(tf["parent_frame_id"], tf["child_frame_id"]) for tf in body["transforms"][:4]]
                assert chain == [("world", "link1"), ("link1", "link2"), ("link2", "link3"), ("link3", "tool")]
            elif channel.topic == "/arm/state":
                states.append(body)
    assert len(states) == 2201 and states[-1]["t"] == 2.2
    np.testing.assert_array_equal(np.array([s["q"] for s in states]), run.q)
    np.testing.assert_array_equal(np.array([s["k"] for s in states]), run.k)
    # The stored scenario re-runs to the same metrics.
    again = rafsmc_rs.Simulation(stored).run()
    assert again.metrics == run.metrics


def test_read_log_gives_back_the_run(tmp_path):
    path = tmp_path / "pp.mcap"
    scenario = short(rafsmc_rs.paper_scenario("pick-and-place", "fsmc"), 0.4)
    run = rafsmc_rs.Simulation(scenario).run(log=str(path))
    back = rafsmc_rs.read_log(str(path))
    for f in ("t", "q", "qd", "q_ref", "qd_ref", "e", "s", "u", "k", "lam", "d_est"):
        np.testing.assert_array_equal(getattr(back, f), getattr(run, f))
    assert back.metrics == run.metrics and back.outcome == {"status": "completed"}
    assert back.scenario["controller"]["kind"] == "fsmc"


def test_read_log_errors(tmp_path):
    import pytest
    with pytest.raises(OSError, match="missing.mcap"):
        rafsmc_rs.read_log(str(tmp_path / "missing.mcap"))
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"junk")
    with pytest.raises(ValueError, match="MCAP"):
        rafsmc_rs.read_log(str(bad))
