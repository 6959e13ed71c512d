"""Train robots to sort from what their cameras see: PPO over the PettingZoo env.

Every robot is an agent with the same policy (parameter sharing): SuperSuit turns the
ParallelEnv into a vector env of its agents, Stable-Baselines3's PPO learns on the
``"percept"`` observation (backup-zone proportions, zone counts, carried colour, the
largest blobs) with the completion-delta reward.

    pip install -e ".[rl]" stable-baselines3 supersuit     # pulls in torch
    python examples/train_ppo.py --timesteps 20000 --out ppo_patchsort.zip

``--random`` runs the same pipeline with a random policy instead of PPO (no torch
needed); the test suite runs that to keep the example working.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from patchsort.env import parallel_env


def make_vec_env(robots: int, max_cycles: int, copies: int, seed: int) -> Any:
    """The robots of ``copies`` trials as one vector env (SuperSuit), for SB3."""
    import supersuit as ss

    env = parallel_env(robots=robots, obs="percept", reward="completion_delta",
                       max_cycles=max_cycles)
    env.reset(seed=seed)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    return ss.concat_vec_envs_v1(vec, copies, num_cpus=1, base_class="stable_baselines3")


def random_rollout(robots: int, steps: int, seed: int) -> float:
    """The pipeline with a random policy: the summed reward of robot 0 over ``steps``."""
    env = parallel_env(robots=robots, obs="percept", max_cycles=steps)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    total = 0.0
    while env.agents:
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        obs, rewards, _, _, _ = env.step(actions)
        total += rewards["robot_0"]
    return total


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, default=3)
    p.add_argument("--max-cycles", type=int, default=1000, help="steps per episode")
    p.add_argument("--copies", type=int, default=2, help="trials stepped together")
    p.add_argument("--timesteps", type=int, default=20_000, help="agent-steps of training")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="ppo_patchsort.zip", help="where the model is saved")
    p.add_argument("--random", action="store_true", help="a random policy, no training")
    p.add_argument("--steps", type=int, default=50, help="with --random: steps to run")
    args = p.parse_args(argv)
    if args.random:
        total = random_rollout(args.robots, args.steps, args.seed)
        print(f"random policy, {args.steps} steps: completion change {total:+.3f}")
        return 0
    from stable_baselines3 import PPO

    vec = make_vec_env(args.robots, args.max_cycles, args.copies, args.seed)
    model = PPO("MlpPolicy", vec, n_steps=256, batch_size=256, learning_rate=3e-4,
                seed=args.seed, verbose=1)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    model.save(args.out)
    print(f"trained {args.timesteps} agent-steps in {time.perf_counter() - t0:.0f} s "
          f"-> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
