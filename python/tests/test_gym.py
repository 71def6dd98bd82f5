"""rafsmc_rs.gym: the Gymnasium checker on every id and action mode, a vector-env suite (Gymnasium
has no checker for it), residual mode against the controller's own run, step_array, the SB3
adapter against a fake of SB3's VecEnv contract, and bad input."""
import json
import subprocess
import sys

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import rafsmc_rs  # noqa: E402
import rafsmc_rs.gym as rg  # noqa: E402
from conftest import ROOT  # noqa: E402

H = 2e-5  # the paper's control period [s]


@pytest.mark.parametrize("env_id", rg.ENV_IDS)
@pytest.mark.parametrize("mode", ["torque", "residual"])
def test_gymnasium_checker_passes(env_id, mode):
    env = gymnasium.make(env_id, action_mode=mode)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.shape == (22,) and obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    assert all(type(v) is float for v in info.values()) and info["t"] == pytest.approx(1e-3)


def test_registration_and_make_vec():
    assert all(i in gymnasium.registry for i in rg.ENV_IDS)
    venv = gymnasium.make_vec("rafsmc/ArmTracking-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(venv, rg.ArmVectorEnv) and venv.num_envs == 4
    assert venv.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    obs, info = venv.reset(seed=0)
    assert obs.shape == (4,) + venv.single_observation_space.shape
    assert obs.dtype == venv.single_observation_space.dtype
    assert all(venv.single_observation_space.contains(o) for o in obs)
    obs, rew, term, trunc, info = venv.step(np.zeros((4, 3), np.float32))
    assert rew.shape == (4,) and rew.dtype == np.float64 and term.dtype == np.bool_ and trunc.dtype == np.bool_
    assert venv.observation_space.contains(obs) and info["t"].shape == (4,)


def test_module_syntax_registers_on_demand():
    code = ("import gymnasium; e = gymnasium.make('rafsmc_rs.gym:rafsmc/ArmReach-v0'); "
            "o, _ = e.reset(seed=1); print(o.shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "(22,)"


def short_vec(n, duration, **kw):
    env = rg.ArmVectorEnv(n, "tracking", **kw)
    return env, {"sim.duration": duration}


def test_next_step_autoreset():
    env, opts = short_vec(3, 0.005)  # 5 env steps of 1 ms
    first, _ = env.reset(seed=0, options=opts)
    a = np.zeros((3, 3))
    for k in range(5):
        obs, rew, term, trunc, _ = env.step(a)
        assert not term.any()
        assert trunc.all() == (k == 4)
    # The step after the end returns the reset observation, reward 0, both flags false.
    obs, rew, term, trunc, _ = env.step(np.ones((3, 3)))
    np.testing.assert_array_equal(obs, first)
    assert (rew == 0).all() and not term.any() and not trunc.any()
    # The new episode runs again.
    obs2, rew, term, trunc, _ = env.step(a)
    assert (rew < 0).all() and not (obs2 == first).all()


def test_reach_lanes_are_seeded_seed_plus_i_and_match_the_single_env():
    venv = rg.ArmVectorEnv(3, "reach")
    vobs, _ = venv.reset(seed=10)
    assert len({tuple(o[15:18]) for o in vobs}) == 3, "three different targets"
    actions = np.random.default_rng(0).uniform(-0.2, 0.2, size=(20, 3, 3))
    vsteps = [venv.step(a)[0] for a in actions]
    for i in range(3):
        env = rg.ArmEnv("reach")
        o, _ = env.reset(seed=10 + i)
        np.testing.assert_array_equal(o, vobs[i])
        for k in range(20):
            np.testing.assert_array_equal(env.step(actions[k, i])[0], vsteps[k][i])


@pytest.mark.parametrize("task", ["tracking", "pick-and-place"])
@pytest.mark.parametrize("mode", ["torque", "residual"])
def test_vector_lanes_step_with_the_single_envs_bits(task, mode):
    # The vector env steps its lanes 4 at a time on the lane-batched loop; the single env steps
    # its one lane on the scalar loop. 6 lanes = a full group and a partial one; short episodes
    # autoreset mid-run; lane 4 runs at full torque (its actions saturate).
    n, steps = 6, 60
    opts = {"sim.duration": 0.004}  # 50 env-steps
    venv = rg.ArmVectorEnv(n, task, action_mode=mode, action_period=4 * H, dtype=np.float64, threads=2)
    vobs, _ = venv.reset(seed=3, options=opts)
    rng = np.random.default_rng(7)
    acts = rng.uniform(-1, 1, size=(steps, n, 3)) * np.array([1, 1, 1, 1, 30, 1])[None, :, None]
    vout = [venv.step(a) for a in acts]
    ends = 0
    for i in range(n):
        env = rg.ArmEnv(task, action_mode=mode, action_period=4 * H, dtype=np.float64)
        o, _ = env.reset(seed=3 + i, options=opts)
        np.testing.assert_array_equal(o, vobs[i])
        done = False
        for k in range(steps):
            vo, vr, vte, vtr, _ = vout[k]
            if done:  # the vector lane autoresets on this step: reset obs, reward 0, no flags
                o, _ = env.reset(seed=3 + i, options=opts)
                assert (vr[i], vte[i], vtr[i]) == (0.0, False, False)
                done = False
                ends += 1
            else:
                o, r, te, tr, _ = env.step(acts[k, i])
                assert (vr[i], bool(vte[i]), bool(vtr[i])) == (r, te, tr), (i, k)
                done = te or tr
            np.testing.assert_array_equal(o, vo[i], err_msg=f"lane {i}, step {k}")
    assert ends >= n, f"{ends} autoresets"


@pytest.mark.parametrize("task", ["tracking", "reach"])
def test_same_seed_same_results_at_any_thread_count(task):
    acts = np.random.default_rng(1).uniform(-1, 1, size=(30, 13, 3)).astype(np.float32)
    results = []
    for threads in (1, 2, 5):
        env = rg.ArmVectorEnv(13, task, threads=threads, action_period=2e-4)
        obs, _ = env.reset(seed=42, options={"sim.duration": 0.004})  # autoresets inside the 30 steps
        out = [obs]
        for a in acts:
            o, r, te, tr, _ = env.step(a)
            out += [o, r, te, tr]
        results.append(out)
    for other in results[1:]:
        for x, y in zip(results[0], other):
            np.testing.assert_array_equal(x, y)


def test_lanes_moving_between_threads_change_no_result():
    # The vector env balances its threads by moving groups of lanes between their chunks;
    # `_shift` does the same on demand. Lanes are independent: no result may change.
    acts = np.random.default_rng(5).uniform(-1, 1, size=(200, 13, 3)).astype(np.float32)

    def run(threads, shifts):
        env = rg.ArmVectorEnv(13, "tracking", threads=threads, action_period=2e-4)
        obs, _ = env.reset(seed=42, options={"sim.duration": 0.004})
        out, sizes = [obs], []
        for k, a in enumerate(acts):
            if k in shifts:
                env._core._shift(*shifts[k])
                sizes.append(env._core._chunk_sizes())
            o, r, te, tr, info = env.step(a)
            out += [o, r, te, tr, info["t"]]
        assert sum(env._core._chunk_sizes()) == 13
        return out, sizes

    want, _ = run(1, {})
    # Shifts before the balancer first looks (every 64 steps), which may move lanes after.
    got, sizes = run(2, {10: (0, 4), 40: (0, -8), 60: (0, 2)})
    assert sizes == [[3, 10], [11, 2], [9, 4]]
    got3, _ = run(3, {5: (1, 3), 30: (0, 2)})
    for x, y, z in zip(want, got, got3):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(x, z)
    env = rg.ArmVectorEnv(13, "tracking", threads=2)
    with pytest.raises(ValueError, match="boundary"):
        env._core._shift(1, 1)
    with pytest.raises(ValueError, match="keep one"):
        env._core._shift(0, 7)


def test_reset_mask_resets_only_its_lanes():
    env = rg.ArmVectorEnv(3, "tracking")
    first, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(np.full((3, 3), 0.5))
    again, _ = env.reset(options={"reset_mask": np.array([True, False, True])})
    np.testing.assert_array_equal(again[[0, 2]], first[[0, 2]])
    np.testing.assert_array_equal(again[1], obs[1])
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": [1, 0, 1]})


def test_observations_are_fresh_arrays():
    env = rg.ArmVectorEnv(4, "pick-and-place")
    env.reset(seed=0)
    o1, r1, *_ = env.step(np.zeros((4, 3)))
    keep = o1.copy(), r1.copy()
    o2, r2, *_ = env.step(np.ones((4, 3)))
    np.testing.assert_array_equal(o1, keep[0])
    np.testing.assert_array_equal(r1, keep[1])
    assert not np.shares_memory(o1, o2)


def test_residual_zero_action_reproduces_the_controller_bit_for_bit():
    # One env step = one control period: every state of the controller's own run.
    env = rg.ArmEnv("tracking", action_mode="residual", action_period=H, dtype=np.float64)
    scenario = env.scenario
    scenario["sim"]["duration"] = 0.01
    scenario["sim"]["log_every"] = 1
    run = rafsmc_rs.Simulation(scenario).run()
    obs, _ = env.reset(seed=0, options={"scenario": {"sim": {"duration": 0.01}}})
    rows = [obs]
    done = False
    while not done:
        obs, _, term, trunc, _ = env.step(np.zeros(3))
        rows.append(obs)
        done = term or trunc
    rows = np.array(rows)
    assert rows.shape[0] == len(run) == 501
    np.testing.assert_array_equal(rows[:, 6:9], run.qd)
    np.testing.assert_array_equal(rows[:, 9:12], run.e)
    np.testing.assert_array_equal(rows[:, 15:18], run.q_ref)
    # The same at the default action period (1 ms = 50 control periods), in a vector lane.
    venv = rg.ArmVectorEnv(2, "tracking", action_mode="residual", dtype=np.float64)
    obs, _ = venv.reset(seed=0, options={"sim.duration": 0.02})
    scenario["sim"]["duration"] = 0.02
    scenario["sim"]["log_every"] = 50
    run = rafsmc_rs.Simulation(scenario).run()
    rows = [obs[1]]
    for _ in range(20):
        rows.append(venv.step(np.zeros((2, 3)))[0][1])
    np.testing.assert_array_equal(np.array(rows)[:, 9:12], run.e)


def test_torque_mode_scales_and_clips_the_action():
    env = rg.ArmEnv("tracking", action_period=H, dtype=np.float64)
    env.reset(seed=0)
    sim = rafsmc_rs.Simulation(env.scenario)
    sim.reset()
    tau = np.array(rg.DEFAULT_TAU_MAX) * np.array([0.5, -1.0, 1.0])
    obs = env.step(np.array([0.5, -3.0, 7.0]))[0]  # clipped to [-1, 1]
    ref = sim.step(tau)
    np.testing.assert_array_equal(obs[6:9], ref["qd"])
    np.testing.assert_array_equal(obs[9:12], ref["e"])


def test_divergence_terminates_and_bad_input_is_a_clear_error():
    env = rg.ArmEnv("tracking", action_period=0.05)
    env.reset(seed=0)
    term = False
    for _ in range(20):
        obs, rew, term, trunc, _ = env.step(np.ones(3))
        assert env.observation_space.contains(obs) and np.isfinite(rew)
        if term:
            break
    assert term, "full torque for a second leaves the safety bounds"
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))
    env.reset()
    for bad, exc, needle in [
        (np.zeros(2), ValueError, "shape"),
        (np.array([0.0, np.nan, 0.0]), ValueError, "action"),
        ("left", TypeError, "action"),
    ]:
        with pytest.raises(exc, match=needle):
            env.step(bad)
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"colour": "red"})
    with pytest.raises(ValueError, match="unknown scenario field"):
        env.reset(options={"sim.colour": 1})
    with pytest.raises(ValueError, match="action_mode"):
        rg.ArmEnv(action_mode="velocity")
    venv = rg.ArmVectorEnv(2)
    venv.reset(seed=0)
    for bad, exc, needle in [
        (np.zeros((3, 3)), ValueError, r"shape \(2, 3\)"),
        (np.zeros((2, 3), dtype=object), TypeError, "numeric"),
        (np.array([[0.0, 0.0, 0.0], [0.0, np.inf, 0.0]]), ValueError, r"actions\[1\]\[1\]"),
        # A strided view goes the other way through the check; the same message.
        (np.array([[0.0] * 6, [0.0, 0.0, np.nan, 0.0, 0.0, 0.0]])[:, ::2], ValueError, r"actions\[1\]\[1\] = NaN"),
        (np.array([[0.0, 0.0, -np.inf], [0.0, 0.0, 0.0]], dtype=np.float32), ValueError, r"actions\[0\]\[2\] = -inf"),
    ]:
        with pytest.raises(exc, match=needle):
            venv.step(bad)
    for n, exc in [(0, ValueError), (-3, ValueError), (2.5, TypeError), (True, TypeError)]:
        with pytest.raises(exc, match="num_envs"):
            rg.ArmVectorEnv(n)
    with pytest.raises(ValueError, match="unknown"):
        venv.reset(options={"speed": 2})
    with pytest.raises(ValueError, match=r"shape \(2, 3\)"):
        venv.step(np.zeros(6))  # not silently reshaped
    # Nothing above advanced or broke the env; nested lists and int arrays are accepted.
    venv.step([[0.0, 0.0, 0.0], [0.1, 0.2, 0.3]])
    venv.step(np.zeros((2, 3), np.int64))
    obs, *_ = venv.step(np.zeros((2, 3)))
    assert np.isfinite(obs).all()


def test_step_array_matches_the_dict_and_fills_out():
    s = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
    a, b = rafsmc_rs.Simulation(s), rafsmc_rs.Simulation(s)
    a.reset(), b.reset()
    keys = ["q", "qd", "q_ref", "qd_ref", "qdd_ref", "e", "u", "s", "k", "lam", "d_est"]
    out = np.empty((11, 3))
    for k in range(5):
        d = a.step()
        arr = b.step_array(out=out) if k % 2 else b.step_array()
        assert arr.shape == (11, 3) and arr.dtype == np.float64
        assert (arr is out) == bool(k % 2)
        np.testing.assert_array_equal(arr, np.array([d[key] for key in keys]))
    tau = np.array([1.0, -2.0, 3.0])
    np.testing.assert_array_equal(b.step_array(tau)[6], tau)
    with pytest.raises(ValueError, match=r"\(11, 3\)"):
        b.step_array(out=np.empty((3, 11)))
    with pytest.raises(TypeError, match="float64"):
        b.step_array(out=np.empty((11, 3), np.float32))
    with pytest.raises(ValueError, match="tau"):
        b.step_array(np.array([np.nan, 0, 0]))


class FakeSB3Runner:
    """What SB3's on-policy loop does with a VecEnv: reset once, then step_async/step_wait, reading
    dones and infos["terminal_observation"] (SB3's contract, written out here)."""

    def __init__(self, venv):
        self.venv = venv

    def collect(self, n_steps):
        obs = self.venv.reset()
        episodes = 0
        for _ in range(n_steps):
            self.venv.step_async(np.zeros((self.venv.num_envs, 3), np.float32))
            new_obs, rewards, dones, infos = self.venv.step_wait()
            assert new_obs.shape == obs.shape and rewards.dtype == np.float32 and dones.dtype == np.bool_
            for i in np.flatnonzero(dones):
                assert infos[i]["terminal_observation"].shape == (22,)
                assert infos[i]["TimeLimit.truncated"] is True
                episodes += 1
            obs = new_obs
        return obs, episodes


def test_sb3_adapter_follows_the_vecenv_contract():
    venv = rg.ArmVectorEnv(2, "tracking")
    adapter = rg.SB3VecEnv(venv, options={"sim.duration": 0.003})
    assert adapter.seed(5) == [5, 6]
    obs, episodes = FakeSB3Runner(adapter).collect(7)
    assert episodes == 4  # two lanes, episodes of 3 steps, each reset at once when done
    # After 7 steps each lane is one step into its third episode.
    np.testing.assert_allclose(obs[:, 21], 0.002, rtol=1e-5)
    assert adapter.env_is_wrapped(object) == [False, False]
    assert adapter.get_attr("num_envs") == [2, 2]


def test_training_example_runs_with_random_search():
    out = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "gym_train.py"), "--budget", "4", "--duration", "0.05",
         "--method", "random-search"],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["method"] == "random-search" and report["evaluations"] == 4
    assert report["best_return"] >= report["zero_action_return"] - 1e-9


@pytest.mark.filterwarnings("ignore:.*render_mode='human'")
def test_gymnasium_keyword_arguments_through_both_entry_points():
    """What `make` / `make_vec` forward: `max_episode_steps` (TimeLimit's truncation, in the vector
    env too), `disable_env_checker`, `render_mode`, and the env's own keywords."""
    env_id, k = "rafsmc/ArmTracking-v0", 5
    # The vector entry point takes max_episode_steps: truncated at step k, autoreset at k + 1.
    venv = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=k)
    sync = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="sync", max_episode_steps=k)
    assert isinstance(venv, rg.ArmVectorEnv) and venv.max_episode_steps == k
    vo, _ = venv.reset(seed=4)
    so, _ = sync.reset(seed=4)
    np.testing.assert_array_equal(vo, so)
    acts = np.random.default_rng(1).uniform(-1, 1, size=(3 * k + 2, 2, 3)).astype(np.float32)
    flags = []
    for step, a in enumerate(acts):
        vo, vr, vte, vtr, _ = venv.step(a)
        so, sr, ste, st, _ = sync.step(a)
        # Bit for bit the single envs under Gymnasium's own TimeLimit and NEXT_STEP autoreset.
        np.testing.assert_array_equal(vo, so, err_msg=f"step {step}")
        np.testing.assert_array_equal(vr, sr)
        np.testing.assert_array_equal(vte, ste)
        np.testing.assert_array_equal(vtr, st)
        flags.append(bool(vtr[0]))
    # Steps 1..k, the autoreset step, steps 1..k again, ...: truncated at calls k, 2k + 1, 3k + 2.
    assert [i + 1 for i, f in enumerate(flags) if f] == [k, 2 * k + 1, 3 * k + 2]
    # make(): Gymnasium's TimeLimit around ArmEnv.
    env = gymnasium.make(env_id, max_episode_steps=k, disable_env_checker=True, render_mode=None)
    env.reset(seed=0)
    assert [env.step(np.zeros(3, np.float32))[3] for _ in range(k)] == [False] * (k - 1) + [True]
    # disable_env_checker and render_mode=None through the vector entry point; the env's own keywords.
    v2 = gymnasium.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", disable_env_checker=True,
                            render_mode=None, action_mode="residual", dtype=np.float64)
    assert v2.single_observation_space.dtype == np.float64 and v2.max_episode_steps is None
    for make in (lambda **kw: gymnasium.make(env_id, **kw),
                 lambda **kw: gymnasium.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", **kw)):
        with pytest.raises(ValueError, match="render_mode 'human' is not supported"):
            make(render_mode="human")
    with pytest.raises(ValueError, match="max_episode_steps must be at least 1 or None, got 0"):
        rg.ArmVectorEnv(1, max_episode_steps=0)
    with pytest.raises(TypeError, match="max_episode_steps must be an int or None, got str"):
        rg.ArmVectorEnv(1, max_episode_steps="5")
