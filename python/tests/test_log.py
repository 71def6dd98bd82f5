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


def test_a_truncated_log_reads_back_its_whole_chunks_with_a_warning(tmp_path):
    import pytest
    path = tmp_path / "cut.mcap"
    scenario = short(rafsmc_rs.paper_scenario("tracking", "rafsmc-lambda"), 1.5)
    run = rafsmc_rs.Simulation(scenario).run(log=str(path), chunk_seconds=0.25)
    data = path.read_bytes()
    cut = tmp_path / "cut-short.mcap"
    cut.write_bytes(data[: len(data) * 6 // 10])  # as a killed process leaves it
    with pytest.warns(RuntimeWarning, match=r"truncated log .*recovered \d+ samples from t = 0 s"):
        back = rafsmc_rs.read_log(str(cut))
    n = len(back)
    assert 250 <= n < len(run)
    np.testing.assert_array_equal(back.q, run.q[:n])
    np.testing.assert_array_equal(back.t, run.t[:n])
    # recover_log writes a file the independent reader accepts whole (CRCs, summary).
    fixed = tmp_path / "fixed.mcap"
    report = rafsmc_rs.recover_log(str(cut), str(fixed))
    assert report["samples"] == n and report["problem"]
    with open(fixed, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        count = sum(1 for _ in reader.iter_messages())
        assert count == reader.get_summary().statistics.message_count == report["messages"]


def test_bad_recording_options_name_the_field(tmp_path):
    import pytest
    sim = rafsmc_rs.Simulation(short(rafsmc_rs.paper_scenario("tracking", "smc"), 0.01))
    with pytest.raises(ValueError, match="log.chunk_seconds"):
        sim.run(log=str(tmp_path / "x.mcap"), chunk_seconds=0.0)
    with pytest.raises(ValueError, match="rate"):
        sim.run(rate=-1.0)
    with pytest.raises(ValueError, match="live view on nowhere"):
        sim.run(live="nowhere")


def test_live_view_from_python_serves_the_logged_messages(tmp_path):
    import socket
    import struct
    import threading

    import pytest
    sync_client = pytest.importorskip("websockets.sync.client")
    from websockets.exceptions import ConnectionClosed
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    path = tmp_path / "live.mcap"
    sim = rafsmc_rs.Simulation(short(rafsmc_rs.paper_scenario("pick-and-place", "rafsmc-k-lambda"), 1.0))
    result = {}
    worker = threading.Thread(
        target=lambda: result.update(run=sim.run(log=str(path), live=f"127.0.0.1:{port}", rate=1.0)))
    worker.start()
    import time
    ws = None
    for _ in range(2000):
        try:
            ws = sync_client.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"])
            break
        except OSError:
            time.sleep(0.01)
    assert ws is not None, "the live server never came up"
    assert ws.subprotocol == "foxglove.sdk.v1"
    with ws:
        channels = {}
        while len(channels) < 5:
            msg = json.loads(ws.recv(timeout=10))
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c["id"] for c in msg["channels"]})
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channels["/arm/state"]}]}))
        got = []
        try:
            while True:
                m = ws.recv(timeout=10)
                if isinstance(m, bytes) and m[0] == 1:
                    sub, ns = struct.unpack_from("<IQ", m, 1)
                    assert sub == 7
                    got.append((ns, m[13:]))
        except ConnectionClosed:  # the server closes at the end of the run
            pass
    worker.join(timeout=30)
    assert "run" in result and len(result["run"]) == 1001
    logged = {}
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            if channel.topic == "/arm/state":
                logged[message.log_time] = message.data
    assert len(got) >= 300
    for ns, data in got:
        assert logged[ns] == data
