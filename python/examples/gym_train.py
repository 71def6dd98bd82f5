"""Train a residual policy on rafsmc/ArmTracking-v0 with whatever RL library is installed.

Stable-Baselines3 (PPO) when it is installed, else random search over a linear residual policy
``a = W · obs`` on top of rafsmc-k-lambda: no torch needed. Prints one JSON line with the result.

    python python/examples/gym_train.py --budget 50
"""
import argparse
import json

import numpy as np

import rafsmc_rs.gym as rg


def episode_return(venv, W, duration):
    """Mean return of the linear residual policy W (3 × 22) over the vector env's lanes."""
    obs, _ = venv.reset(seed=0, options={"sim.duration": duration})
    total = np.zeros(venv.num_envs)
    live = np.ones(venv.num_envs, bool)
    while live.any():
        obs, rew, term, trunc, _ = venv.step(np.clip(obs.astype(np.float64) @ W.T, -1, 1))
        total += np.where(live, rew, 0.0)
        live &= ~(term | trunc)
    return float(total.mean())


def random_search(budget, duration, seed):
    venv = rg.ArmVectorEnv(4, "tracking", action_mode="residual")
    rng = np.random.default_rng(seed)
    zero = episode_return(venv, np.zeros((3, 22)), duration)
    best_W, best = np.zeros((3, 22)), zero
    for _ in range(budget - 1):
        W = best_W + 1e-3 * rng.standard_normal((3, 22))
        r = episode_return(venv, W, duration)
        if r > best:
            best_W, best = W, r
    return {"method": "random-search", "evaluations": budget, "zero_action_return": zero, "best_return": best}


def sb3_ppo(budget, duration, seed):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnv

    class Adapter(rg.SB3VecEnv, VecEnv):
        def __init__(self, venv, options):
            rg.SB3VecEnv.__init__(self, venv, options)
            VecEnv.__init__(self, venv.num_envs, venv.single_observation_space, venv.single_action_space)

    venv = rg.ArmVectorEnv(4, "tracking", action_mode="residual")
    model = PPO("MlpPolicy", Adapter(venv, {"sim.duration": duration}), n_steps=64, seed=seed, verbose=0)
    model.learn(total_timesteps=budget * 64 * venv.num_envs)
    zero = episode_return(venv, np.zeros((3, 22)), duration)
    obs, _ = venv.reset(seed=0, options={"sim.duration": duration})
    total, live = np.zeros(venv.num_envs), np.ones(venv.num_envs, bool)
    while live.any():
        act, _ = model.predict(obs, deterministic=True)
        obs, rew, term, trunc, _ = venv.step(act)
        total += np.where(live, rew, 0.0)
        live &= ~(term | trunc)
    return {"method": "sb3-ppo", "evaluations": budget, "zero_action_return": zero, "best_return": float(total.mean())}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--budget", type=int, default=30, help="policy evaluations (random search) or PPO rollouts")
    p.add_argument("--duration", type=float, default=0.5, help="episode length [s]")
    p.add_argument("--method", choices=["auto", "sb3-ppo", "random-search"], default="auto")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    method = a.method
    if method == "auto":
        try:
            import stable_baselines3  # noqa: F401
            method = "sb3-ppo"
        except ImportError:
            method = "random-search"
    run = sb3_ppo if method == "sb3-ppo" else random_search
    print(json.dumps(run(a.budget, a.duration, a.seed)))


if __name__ == "__main__":
    main()
